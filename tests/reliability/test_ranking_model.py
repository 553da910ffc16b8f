"""The ranking API against a model of what it must keep (hypothesis stateful testing).

Random sequences of answers, repeated answers, revisions, early and late completions, each checked against a
plain dictionary: a revision before completion replaces the answer, an identical repeat stores nothing new, any
change after completion is refused with 409 and changes nothing, and the stored state always equals the model.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, rule, run_state_machine_as_test

from server import create_app
from server.bundle import publish, read_bundle
from server.db import get_engine, get_session
from tests.reliability.bundles import make_bundle

LABELS = ["A", "B", "C", "D", "E", "F"]


@pytest.fixture(scope="module")
def model_app(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("model")
    app = create_app(
        {"TESTING": True, "DATABASE_URL": f"sqlite:///{tmp / 'db.sqlite3'}", "SECRET_KEY": "m", "WEB_DIST": str(tmp)}
    )
    with app.app_context():
        session = get_session()
        publish(session, read_bundle(make_bundle(tmp / "bundle", "model", sets_per_panel=1)))
        session.commit()
    yield app
    get_engine(app).dispose()


def test_rankings_follow_the_model(model_app):
    client = model_app.test_client()

    class Rankings(RuleBasedStateMachine):
        @initialize()
        def start(self) -> None:
            body = client.post("/api/v1/surveys/model/participants", json={}).get_json()
            self.pid = body["participant_id"]
            self.auth = {"Authorization": f"Bearer {body['token']}"}
            self.sets = [s["set_id"] for sec in body["assignment"]["sections"] for s in sec["sets"]]
            self.answers: dict[str, list[str]] = {}
            self.completed = False

        @rule(index=st.integers(0, 3), ranking=st.permutations(LABELS), again=st.booleans())
        def put(self, index: int, ranking: list[str], again: bool) -> None:
            set_id = self.sets[index % len(self.sets)]
            for _ in range(2 if again else 1):
                resp = client.put(
                    f"/api/v1/participants/{self.pid}/rankings/{set_id}", json={"ranking": ranking}, headers=self.auth
                )
                same = self.answers.get(set_id) == ranking
                if self.completed and not same:
                    assert resp.status_code == 409 and resp.get_json()["error"]["code"] == "already_completed"
                    continue
                assert resp.status_code == 200, resp.get_data(as_text=True)
                assert resp.get_json()["stored"] is (not same)
                self.answers[set_id] = list(ranking)

        @rule()
        def complete(self) -> None:
            resp = client.post(f"/api/v1/participants/{self.pid}/complete", headers=self.auth)
            missing = [s for s in self.sets if s not in self.answers]
            if missing:
                assert resp.status_code == 409 and resp.get_json()["missing_sets"] == missing
            else:
                assert resp.status_code == 200 and resp.get_json()["completion_code"]
                self.completed = True

        @invariant()
        def stored_state_is_the_model(self) -> None:
            if not hasattr(self, "pid"):
                return
            state = client.get(f"/api/v1/participants/{self.pid}", headers=self.auth).get_json()
            assert state["answered"] == self.answers
            assert state["completed"] is self.completed

    run_state_machine_as_test(
        Rankings,
        settings=settings(
            max_examples=30,
            stateful_step_count=25,
            deadline=None,
            derandomize=True,
            database=None,
            suppress_health_check=list(HealthCheck),
        ),
    )
