"""Quality signals per participant (a bot that never loads a stimulus, answers faster than one loop, a failed
attention check, a Prolific id that comes back), resuming instead of duplicating, idempotent starts, and
counterbalancing that abandoned starts cannot skew. Real requests, SQLite and PostgreSQL."""

from __future__ import annotations

import collections
import csv
import datetime as dt
import io

from server_helpers import start
from sqlalchemy import func, select, update

from server.assignment import set_ids_in_order
from server.db import get_session
from server.models import Participant, StimulusFetch


def _sets(body):
    return [st for sec in body["assignment"]["sections"] for st in sec["sets"]]


def _answer_all(client, body, headers, fetch=False, ranking=None):  # type: ignore[no-untyped-def]
    for st in _sets(body):
        if fetch:
            for s in st["stimuli"]:
                assert client.get(s["url"]).status_code == 200
        resp = client.put(f"/api/v1/participants/{body['participant_id']}/rankings/{st['set_id']}",
                          json={"ranking": ranking(st) if ranking else list("ABCDEF")}, headers=headers)
        assert resp.status_code == 200, resp.get_json()


def _quality(admin_client) -> dict[str, dict]:
    text = admin_client.get("/admin/surveys/synthetic/participants.csv").get_data(as_text=True)
    return {r["participant_id"]: r for r in csv.DictReader(io.StringIO(text))}


def test_bot_fast_and_careful_participants(app, admin_client, client, published):
    bot, bot_h = start(client, prolific_pid="bot", session_id="s-bot")
    _answer_all(client, bot, bot_h)  # nine rankings in screen order, no stimulus loaded
    hasty, hasty_h = start(client, prolific_pid="hasty", session_id="s-hasty")
    _answer_all(client, hasty, hasty_h, fetch=True)  # loads the files, answers at once
    careful, careful_h = start(client, prolific_pid="careful", session_id="s-careful")
    for st in _sets(careful):
        for s in st["stimuli"]:
            assert "?p=" + careful["participant_id"] in s["url"]
            client.get(s["url"])
    with app.app_context():  # the careful one watched: their files came 10 s before the answers
        session = get_session()
        pk = session.scalar(select(Participant.id).where(Participant.participant_id == careful["participant_id"]))
        session.execute(update(StimulusFetch).where(StimulusFetch.participant_pk == pk)
                        .values(first_at=dt.datetime.now(dt.UTC) - dt.timedelta(seconds=10)))
        session.commit()
    _answer_all(client, careful, careful_h)
    q = _quality(admin_client)
    assert q[bot["participant_id"]]["quality_flags"] == "stimuli_not_fetched"
    assert q[bot["participant_id"]]["sets_not_fetched"] == "8"
    assert q[hasty["participant_id"]]["quality_flags"] == "ranked_before_one_loop"
    assert q[hasty["participant_id"]]["sets_before_one_loop"] == "8"
    assert q[careful["participant_id"]]["quality_flags"] == ""
    counts = admin_client.get("/admin/api/surveys/synthetic/counts").get_json()["flagged"]
    assert counts == {"ranked_before_one_loop": 1, "stimuli_not_fetched": 1, "attention_check_failed": 0,
                      "prolific_id_restarted": 0, "duplicate_prolific_id": 0, "no_prolific_id": 0}
    assert "stimuli not fetched <strong>1</strong>" in admin_client.get("/admin/surveys/synthetic").get_data(
        as_text=True)


def test_failed_attention_check_is_flagged(app, admin_client, client, make_bundle):
    from server.bundle import publish, read_bundle

    path, _, key = make_bundle(attention_check=True)
    with app.app_context():
        publish(get_session(), read_bundle(path))
        get_session().commit()

    def broken_label(st):  # type: ignore[no-untyped-def]
        return next(s["label"] for s in st["stimuli"] if key["stimuli"][s["url"].split("/")[-1][:16]].get(
            "is_attention_check"))

    def worst_last(st):  # type: ignore[no-untyped-def]
        if st["set_id"] != "jitter-check":
            return list("ABCDEF")
        return [x for x in "ABCDEF" if x != broken_label(st)] + [broken_label(st)]

    def worst_first(st):  # type: ignore[no-untyped-def]
        return list(reversed(worst_last(st))) if st["set_id"] == "jitter-check" else list("ABCDEF")

    good, gh = start(client)
    _answer_all(client, good, gh, ranking=worst_last)
    bad, bh = start(client)
    _answer_all(client, bad, bh, ranking=worst_first)
    q = _quality(admin_client)
    assert (q[good["participant_id"]]["attention_checks"], q[good["participant_id"]]["attention_failed"]) == ("1",
                                                                                                             "0")
    assert "attention_check_failed" not in q[good["participant_id"]]["quality_flags"]
    assert "attention_check_failed" in q[bad["participant_id"]]["quality_flags"].split(";")


def test_the_same_prolific_id_resumes_the_first_participant(app, admin_client, client, published):
    first, first_h = start(client, prolific_pid="PROLIFIC1", session_id="SESSION1")
    order = set_ids_in_order(first["assignment"])
    for set_id in order[:2]:
        client.put(f"/api/v1/participants/{first['participant_id']}/rankings/{set_id}",
                   json={"ranking": list("ABCDEF")}, headers=first_h)
    # The browser lost its state: the same study link again.
    again = client.post("/api/v1/surveys/synthetic/participants",
                        json={"prolific_pid": "PROLIFIC1", "session_id": "SESSION1"})
    assert again.status_code == 200
    body = again.get_json()
    assert body["resumed"] is True and body["participant_id"] == first["participant_id"]
    assert body["assignment"] == first["assignment"]
    new_h = {"Authorization": f"Bearer {body['token']}"}
    state = client.get(f"/api/v1/participants/{first['participant_id']}", headers=new_h).get_json()
    assert sorted(state["answered"]) == sorted(order[:2])
    assert client.get(f"/api/v1/participants/{first['participant_id']}", headers=first_h).status_code == 403
    other, _ = start(client, prolific_pid="PROLIFIC2")
    assert other["participant_id"] != first["participant_id"]
    with app.app_context():
        assert get_session().scalar(select(func.count()).select_from(Participant)) == 2
    assert "prolific_id_restarted" in _quality(admin_client)[first["participant_id"]]["quality_flags"]


def test_a_retried_start_with_a_client_key_returns_the_same_participant(app, admin_client, client, published):
    url = "/api/v1/surveys/synthetic/participants"
    made = client.post(url, json={"client_key": "k3y-0f-this-start"})
    retry = client.post(url, json={"client_key": "k3y-0f-this-start"})
    assert (made.status_code, retry.status_code) == (201, 200)
    assert made.get_json()["resumed"] is False and retry.get_json()["resumed"] is True
    assert retry.get_json()["participant_id"] == made.get_json()["participant_id"]
    assert client.post(url, json={"client_key": "another-start-key"}).get_json()["participant_id"] != \
        made.get_json()["participant_id"]
    for bad in ("short", "no spaces allowed", "x" * 65):
        assert client.post(url, json={"client_key": bad}).status_code == 400
    # a retry, no restart (the flag says only that this start came without a Prolific id)
    assert _quality(admin_client)[made.get_json()["participant_id"]]["quality_flags"] == "no_prolific_id"


def test_concurrent_retries_of_one_start_make_one_participant(app, client, published):
    import threading

    barrier, codes = threading.Barrier(6), []

    def post() -> None:
        barrier.wait()
        codes.append(app.test_client().post("/api/v1/surveys/synthetic/participants",
                                            json={"client_key": "same-key-1234"}).status_code)

    threads = [threading.Thread(target=post) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(60)
    assert sorted(codes) == [200] * 5 + [201]
    with app.app_context():
        assert get_session().scalar(select(func.count()).select_from(Participant)) == 1


def test_abandoned_starts_cannot_unbalance_the_latin_square(client, published):
    """Sections in a Williams design (2 orders). Before, every POST advanced the counter, so one abandoned start
    before each real participant gave all of them the same order; now rows are balanced over those who answer."""
    firsts = collections.Counter()
    for _ in range(10):
        start(client)  # abandoned: never answers
        body, headers = start(client)
        first_set = set_ids_in_order(body["assignment"])[0]
        client.put(f"/api/v1/participants/{body['participant_id']}/rankings/{first_set}",
                   json={"ranking": list("ABCDEF")}, headers=headers)
        firsts[body["assignment"]["sections"][0]["section_id"]] += 1
    assert firsts == {"jitter": 5, "naturalness": 5}
