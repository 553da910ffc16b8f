"""Survey configs with every kind of mistake: one ConfigError naming the file (and the key), never a traceback.

Hypothesis mutates a valid config (tests/stimuli/small.yaml) structurally (keys dropped, added, values of every
wrong type) and textually (bytes inserted, deleted, replaced), and feeds adversarial YAML (alias bombs, deep
nesting, huge integers, python tags). The builder's own table of specific mistakes is in test_stimuli_config.py.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from processing.stimuli.config import ConfigError, SurveyPlan, parse_config

REPO = Path(__file__).resolve().parents[2]
VALID = (REPO / "tests" / "stimuli" / "small.yaml").read_bytes()
BASE = yaml.safe_load(VALID)
FILE = "mistake.yaml"
# No hypothesis deadline: an example without 'variants' gets the thesis's six, and the first loads the LSTM model
# (seconds); pytest-timeout's limit below still fails a hang.
FUZZ = settings(max_examples=80, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
FREE_FORM = ("params", "by_priority")  # mappings whose keys are parameter names, not schema fields


pytestmark = pytest.mark.timeout(300)  # a parse that hangs fails its test (pytest-timeout, SIGALRM)


def outcome(raw: bytes) -> SurveyPlan | ConfigError:
    """parse_config's plan, or its ConfigError (which must name the file); any other exception fails the test."""
    try:
        return parse_config(raw, file=FILE, base_dir=REPO / "tests" / "stimuli")
    except ConfigError as exc:
        assert str(exc).startswith(f"{FILE}: "), str(exc)
        assert "Traceback" not in str(exc) and len(str(exc)) < 2000
        return exc


def test_the_base_config_is_valid():
    assert isinstance(outcome(VALID), SurveyPlan)


def _paths(node: object, prefix: tuple = ()) -> list[tuple]:
    """Every key path in a YAML document: ('sections', 0, 'sets', 1, 'clip'), ..."""
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for key, value in node.items():
            out += _paths(value, (*prefix, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            out += _paths(value, (*prefix, i))
    return out


PATHS = _paths(BASE)
WRONG_VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**30), 10**30),
    st.sampled_from([math.nan, math.inf, -math.inf, -1.0, 0.0, 1e308]),
    st.text(max_size=20),
    st.lists(st.integers(0, 5), max_size=3),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
    st.sampled_from(["deepmimic/wlak", "../../etc/passwd", "", " ", "A" * 300, "latin_square", "final"]),
)


def _parent(doc: dict, path: tuple) -> tuple[object, object]:
    node = doc
    for part in path[:-1]:
        node = node[part]
    return node, path[-1]


@FUZZ
@given(path=st.sampled_from(PATHS), value=WRONG_VALUES)
def test_any_value_replaced_by_a_wrong_one(path, value):
    doc = copy.deepcopy(BASE)
    parent, key = _parent(doc, path)
    parent[key] = value
    outcome(yaml.safe_dump(doc, allow_unicode=True).encode())


# Keys without a default, by their path with list indices left out.
REQUIRED = {
    ("survey_id",),
    ("title",),
    ("seed",),
    ("texts",),
    ("completion",),
    ("sections",),
    ("completion", "code"),
    *[("texts", k) for k in ("welcome", "consent", "instructions", "completion")],
    *[("sections", k) for k in ("id", "title", "criterion")],
    ("sections", "sets", "clip"),
    ("feedback", "id"),
    ("feedback", "text"),
    ("attention_check", "section"),
    ("attention_check", "clip"),
    ("training", "clip"),
}


@FUZZ
@given(path=st.sampled_from(PATHS))
def test_any_key_removed(path):
    doc = copy.deepcopy(BASE)
    parent, key = _parent(doc, path)
    del parent[key]
    result = outcome(yaml.safe_dump(doc).encode())
    if isinstance(path[-1], str) and tuple(p for p in path if not isinstance(p, int)) in REQUIRED:
        assert isinstance(result, ConfigError)
        assert "required key is missing" in str(result) or "sets" in str(result), str(result)


def _node(doc: object, path: tuple) -> object:
    for part in path:
        doc = doc[part]  # type: ignore[index]
    return doc


MAPPINGS = [p for p in [(), *PATHS] if isinstance(_node(BASE, p), dict)]


@FUZZ
@given(path=st.sampled_from(MAPPINGS), name=st.text(alphabet="abcdefghijklmnopqrstuvwxyz_", min_size=3, max_size=12))
def test_an_unknown_key_is_named(path, name):
    doc = copy.deepcopy(BASE)
    node = _node(doc, path)
    if name in node:
        return
    node[name] = 1
    result = outcome(yaml.safe_dump(doc).encode())
    assert isinstance(result, ConfigError)
    if not any(p in FREE_FORM or p == "noise" for p in path):  # parameter names get their own message
        assert name in str(result) and "unknown key" in str(result), str(result)


@FUZZ
@given(
    edits=st.lists(
        st.tuples(
            st.floats(0, 0.999), st.sampled_from(["insert", "delete", "replace"]), st.binary(min_size=1, max_size=3)
        ),
        min_size=1,
        max_size=5,
    )
)
def test_random_text_edits(edits):
    raw = bytearray(VALID)
    for where, kind, data in edits:
        i = int(where * len(raw))
        if kind == "insert":
            raw[i:i] = data
        elif kind == "delete":
            del raw[i : i + len(data)]
        else:
            raw[i : i + len(data)] = data
    outcome(bytes(raw))


def _alias_bomb(levels: int) -> bytes:
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, levels)]
    return ("\n".join(lines) + "\nsurvey_id: *a" + str(levels - 1) + "\n").encode()


@pytest.mark.parametrize(
    ("raw", "expected"),
    [
        (b"", "must be a YAML mapping"),
        (b"~", "must be a YAML mapping"),
        (b"- a\n- b", "must be a YAML mapping"),
        (b"\xff\xfe\x00s", "not UTF-8"),
        (b"\xef\xbb\xbf" + VALID, None),  # a UTF-8 byte-order mark is fine
        (VALID.replace(b"\n", b"\r\n"), None),  # Windows line ends are fine
        (b"a: [", "invalid YAML"),
        (b"a:\n\tb: 1", "invalid YAML"),
        (b"!!python/object/apply:os.system ['touch /tmp/jl-yaml-ran']", "invalid YAML"),
        (b"a: !!python/name:os.system", "invalid YAML"),
        (b"a: *nowhere", "invalid YAML"),
        (_alias_bomb(9), "survey_id"),  # 9**9 leaves if expanded: must not be walked
        (b"a: " + b"[" * 50_000 + b"]" * 50_000, "invalid YAML"),
        (b"a: " + b"{x: " * 50_000 + b"1" + b"}" * 50_000, "invalid YAML"),
        (VALID.replace(b"seed: 12345", b"seed: " + b"9" * 5000), "invalid YAML"),
        (VALID.replace(b"seed: 12345", b"seed: 123\nseed: 456"), "given twice"),
        (VALID.replace(b"survey_id: small", b"survey_id: Small Survey"), "survey_id"),
        (VALID.replace(b"seed: 12345", b"seed: -1"), "seed"),
        (VALID.replace(b"seed: 12345", b"seed: 1.5"), "seed"),
        (VALID.replace(b"seed: 12345", b"seed: .nan"), "seed"),
    ],
    ids=[
        "empty",
        "null",
        "list",
        "utf16",
        "bom",
        "crlf",
        "unclosed",
        "tab",
        "python-apply",
        "python-name",
        "alias",
        "alias-bomb",
        "deep-list",
        "deep-map",
        "huge-int",
        "duplicate-key",
        "bad-id",
        "neg-seed",
        "float-seed",
        "nan-seed",
    ],
)
def test_adversarial_yaml(raw, expected):
    result = outcome(raw)
    if expected is None:
        assert isinstance(result, SurveyPlan)
    else:
        assert isinstance(result, ConfigError) and expected in str(result), str(result)
    assert not Path("/tmp/jl-yaml-ran").exists()
