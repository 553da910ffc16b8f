"""The participant API fuzzed from its own OpenAPI document with schemathesis: no 5xx, no stack trace, ever.

Every operation gets valid (positive) and invalid (negative) inputs, both with arbitrary ids and with the ids and
token of a real participant (so the fuzzer reaches the code behind authentication). The app runs in-process over
WSGI on a fresh SQLite database; the number of inputs tried is printed.
"""

from __future__ import annotations

import collections
import os
import re

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.errors import Unsatisfiable
from schemathesis import GenerationMode

from server import create_app
from server.bundle import publish, read_bundle
from server.db import get_engine, get_session

# Per operation x mode x (real ids or not); pinned ones run once. 40 gives about 800 requests; a deeper run:
# JITTERLAB_FUZZ_EXAMPLES=300 pytest tests/reliability/test_api_fuzz.py -s
EXAMPLES = int(os.environ.get("JITTERLAB_FUZZ_EXAMPLES", "40"))
TRACE = re.compile(r"Traceback|File \"/|line \d+, in |sqlalchemy\.|psycopg|sqlite3\.")


@pytest.fixture(scope="module")
def fuzz_app(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fuzz")
    from server import synthetic

    manifest, key, blobs = synthetic.make_bundle(survey_id="fuzz", sets_per_panel=1)
    bundle = synthetic.write_bundle(tmp / "bundle", manifest, key, blobs)
    app = create_app(
        {"DATABASE_URL": f"sqlite:///{tmp / 'fuzz.sqlite3'}", "SECRET_KEY": "fuzz-secret", "WEB_DIST": str(tmp),
         "RATELIMIT_ENABLED": False}
    )
    with app.app_context():
        session = get_session()
        publish(session, read_bundle(bundle))
        session.commit()
    yield app, manifest
    get_engine(app).dispose()


def _real_participant(app, manifest) -> dict:  # type: ignore[no-untyped-def]
    client = app.test_client()
    body = client.post(f"/api/v1/surveys/{manifest['survey_id']}/participants", json={}).get_json()
    set_ids = [s["set_id"] for sec in body["assignment"]["sections"] for s in sec["sets"]]
    stimulus = body["assignment"]["sections"][0]["sets"][0]["stimuli"][0]["url"].rsplit("/", 1)[1].split("?")[0]
    return {
        "participant_id": body["participant_id"],
        "token": body["token"],
        "set_id": set_ids[0],
        "survey_id": manifest["survey_id"],
        "stimulus_file": stimulus,
    }


def test_fuzzed_api_never_answers_5xx_or_a_stack_trace(fuzz_app, capsys):
    app, manifest = fuzz_app
    schema = schemathesis.openapi.from_wsgi("/api/v1/openapi.json", app)
    statuses: collections.Counter = collections.Counter()
    failures: list[str] = []
    tried = 0
    no_negative: list[str] = []
    for result in schema.get_all_operations():
        operation = result.ok()
        names = {p.name for p in operation.path_parameters}
        for mode in (GenerationMode.POSITIVE, GenerationMode.NEGATIVE):
            for real in (False, True) if names else (False,):
                kwargs = {}
                if real:
                    # each participant is fresh, so a completed one does not hide the other paths
                    ids = _real_participant(app, manifest)
                    kwargs = {
                        "path_parameters": {n: ids[n] for n in names if n in ids},
                        "headers": {"Authorization": f"Bearer {ids['token']}"},
                    }
                strategy = operation.as_strategy(generation_mode=mode, **kwargs)

                @settings(
                    max_examples=EXAMPLES,
                    deadline=None,
                    derandomize=True,
                    database=None,
                    suppress_health_check=list(HealthCheck),
                )
                @given(case=strategy, _=st.just(None))
                def exercise(case, _):  # type: ignore[no-untyped-def]
                    nonlocal tried
                    response = case.call()
                    tried += 1
                    statuses[response.status_code] += 1
                    text = response.content.decode("utf-8", errors="replace")
                    where = f"{case.method} {case.formatted_path} ({mode.value}): {response.status_code}"  # noqa: B023
                    if response.status_code >= 500:
                        failures.append(f"{where} {text[:300]}")
                    if TRACE.search(text):
                        failures.append(f"{where} leaks internals: {text[:300]}")
                    if response.status_code >= 400 and response.headers.get("Content-Type", "").startswith(
                        "application/json"
                    ):
                        error = response.json().get("error", {})
                        if not (error.get("status") == response.status_code and error.get("message")):
                            failures.append(f"{where} error body not in the contract's shape: {text[:200]}")

                try:
                    exercise()
                except Unsatisfiable:
                    # nothing left to make invalid: no inputs (the OpenAPI document), or all of them pinned
                    if mode is not GenerationMode.NEGATIVE:
                        raise
                    no_negative.append(f"{operation.method.upper()} {operation.path} (real ids: {real})")
    with capsys.disabled():
        print(
            f"\nAPI fuzz: {tried} inputs tried; statuses {dict(sorted(statuses.items()))}; "
            f"{len(failures)} failures; no invalid input possible for {no_negative}"
        )
    assert tried >= 10 * EXAMPLES  # 20 combinations take free inputs; a few may run out of distinct ones
    assert failures == [], "\n".join(failures[:20])
