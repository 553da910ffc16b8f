"""Read and check a stimulus bundle (docs/contracts.md section 3) and import it into the database.

The server never imports ``processing``: a bundle is only its manifest, its key and opaque .glb bytes.
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sqlalchemy import delete, func, select
from sqlalchemy.orm import Session

from server import study
from server.models import Participant, Stimulus, Survey

MANIFEST_FORMAT = "jitterlab-bundle/1"
KEY_FORMAT = "jitterlab-key/1"
STIMULUS_ID = re.compile(r"^[0-9a-f]{16}$")
SURVEY_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$")
COUNTERBALANCE = ("fixed", "random", "latin_square")


class BundleError(ValueError):
    """A bundle that cannot be published; the message names the file and the field."""


@dataclass(frozen=True)
class Bundle:
    path: Path
    manifest: dict
    key: dict
    manifest_bytes: bytes
    key_bytes: bytes
    stimuli: dict[str, tuple[str, bytes]]  # stimulus_id -> (set_id, .glb bytes)

    @property
    def survey_id(self) -> str:
        return self.manifest["survey_id"]

    @property
    def sha256(self) -> str:
        """One digest for the whole bundle; the stimuli enter through their sha256 in the manifest."""
        h = hashlib.sha256()
        h.update(self.manifest_bytes)
        h.update(b"\0")
        h.update(self.key_bytes)
        return h.hexdigest()


def _load_json(path: Path) -> tuple[dict, bytes]:
    if not path.is_file():
        raise BundleError(f"{path}: file not found")
    raw = path.read_bytes()
    try:
        doc = json.loads(raw)
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise BundleError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(doc, dict):
        raise BundleError(f"{path}: the top level must be an object")
    return doc, raw


def _require(cond: bool, where: str, message: str) -> None:
    if not cond:
        raise BundleError(f"{where}: {message}")


def _check_stimuli(stimuli: Any, where: str, set_id: str, n_labels: int | None,
                   seen: dict[str, str]) -> list[dict]:
    _require(isinstance(stimuli, list) and bool(stimuli), where, "'stimuli' must be a non-empty list")
    if n_labels is not None:
        _require(len(stimuli) == n_labels, where, f"has {len(stimuli)} stimuli but there are {n_labels} labels")
    for i, stim in enumerate(stimuli):
        w = f"{where}.stimuli[{i}]"
        _require(isinstance(stim, dict), w, "must be an object")
        sid = stim.get("stimulus_id")
        _require(isinstance(sid, str) and bool(STIMULUS_ID.match(sid)), w, "'stimulus_id' must be 16 hex digits")
        _require(sid not in seen, w, f"stimulus id {sid} is used twice")
        _require(stim.get("file") == f"stimuli/{sid}.glb", w, f"'file' must be 'stimuli/{sid}.glb'")
        _require(isinstance(stim.get("sha256"), str), w, "'sha256' is missing")
        seen[sid] = set_id
    return stimuli


def _check_manifest(m: dict, where: str) -> dict[str, str]:
    """Validate the manifest's structure; return stimulus_id -> set_id."""
    _require(m.get("format") == MANIFEST_FORMAT, where, f"'format' must be {MANIFEST_FORMAT!r}")
    sid = m.get("survey_id")
    _require(isinstance(sid, str) and bool(SURVEY_ID.match(sid)), where,
             "'survey_id' must be 1-64 letters, digits, '_', '.', '-'")
    _require(isinstance(m.get("title"), str), where, "'title' must be a string")
    labels: Any = m.get("labels")
    _require(isinstance(labels, list) and len(labels) >= 2 and all(isinstance(x, str) for x in labels)
             and len(set(labels)) == len(labels), where, "'labels' must be a list of distinct strings")
    cb = m.get("counterbalance") or {}
    for part in ("sections", "sets"):
        _require(cb.get(part, "fixed") in COUNTERBALANCE, where,
                 f"'counterbalance.{part}' must be one of {', '.join(COUNTERBALANCE)}")
    feedback = m.get("feedback") or []
    _require(isinstance(feedback, list), where, "'feedback' must be a list")
    for i, q in enumerate(feedback):
        _require(isinstance(q, dict) and isinstance(q.get("id"), str) and q.get("kind") in ("text", "scale"),
                 f"{where}.feedback[{i}]", "needs an 'id' and a 'kind' of 'text' or 'scale'")
        if q["kind"] == "scale":
            _require(isinstance(q.get("min"), int) and isinstance(q.get("max"), int) and q["min"] < q["max"],
                     f"{where}.feedback[{i}]", "a scale needs integer 'min' < 'max'")
    seen: dict[str, str] = {}
    set_ids: set[str] = set()
    sections: Any = m.get("sections")
    _require(isinstance(sections, list) and bool(sections), where, "'sections' must be a non-empty list")
    for i, sec in enumerate(sections):
        w = f"{where}.sections[{i}]"
        _require(isinstance(sec, dict) and isinstance(sec.get("section_id"), str), w, "needs a 'section_id'")
        sets: Any = sec.get("sets")
        _require(isinstance(sets, list) and bool(sets), w, "'sets' must be a non-empty list")
        for j, st in enumerate(sets):
            ws = f"{w}.sets[{j}]"
            _require(isinstance(st, dict) and isinstance(st.get("set_id"), str), ws, "needs a 'set_id'")
            _require(st["set_id"] not in set_ids, ws, f"set id {st['set_id']!r} is used twice")
            set_ids.add(st["set_id"])
            _check_stimuli(st.get("stimuli"), ws, st["set_id"], len(labels), seen)
    training = m.get("training")
    if training is not None:
        _require(isinstance(training, dict) and isinstance(training.get("set_id"), str), f"{where}.training",
                 "must be null or an object with a 'set_id'")
        _require(training["set_id"] not in set_ids, f"{where}.training", "its set id is also a survey set")
        _check_stimuli(training.get("stimuli"), f"{where}.training", training["set_id"], len(labels), seen)
    _check_study(m.get("study"), where)
    return seen


def _check_study(block: Any, where: str) -> None:
    if block is None:
        return
    w = f"{where}: study"
    _require(isinstance(block, dict), w, "must be an object")
    cap = block.get("max_participants")
    _require(cap is None or (isinstance(cap, int) and not isinstance(cap, bool) and cap >= 1), w,
             "'max_participants' must be null or an integer >= 1")
    for flag in ("require_prolific", "allow_speed", "lab_mode"):
        _require(block.get(flag) is None or isinstance(block.get(flag), bool), w, f"'{flag}' must be true or false")
    limits = block.get("limits") or {}
    _require(isinstance(limits, dict) and set(limits) <= {"starts", "screenouts"}, w,
             "'limits' may set only 'starts' and 'screenouts'")
    for name, value in limits.items():
        _require(value is None or _valid_limit(value), f"{w}.limits.{name}",
                 f"{value!r} is not a rate limit such as '30 per minute;300 per hour'")
    try:
        study.settings({"study": block})
    except ValueError as exc:
        raise BundleError(str(exc).replace("manifest.json", where, 1)) from None


def _valid_limit(value: Any) -> bool:
    from limits import parse_many

    try:
        return isinstance(value, str) and bool(parse_many(value))
    except ValueError:
        return False


def _check_key(key: dict, manifest: dict, stimuli: dict[str, str], where: str) -> None:
    _require(key.get("format") == KEY_FORMAT, where, f"'format' must be {KEY_FORMAT!r}")
    _require(key.get("survey_id") == manifest["survey_id"], where,
             f"'survey_id' {key.get('survey_id')!r} differs from the manifest's {manifest['survey_id']!r}")
    ksets: Any = key.get("sets")
    kstim: Any = key.get("stimuli")
    _require(isinstance(ksets, dict) and isinstance(kstim, dict), where, "'sets' and 'stimuli' must be objects")
    for sec in manifest["sections"]:
        for st in sec["sets"]:
            _require(st["set_id"] in ksets, where, f"set {st['set_id']!r} of the manifest is missing")
    for sid in stimuli:
        entry = kstim.get(sid)
        _require(isinstance(entry, dict), where, f"stimulus {sid} of the manifest is missing")
        _require(isinstance(entry.get("variant"), str), f"{where}.stimuli.{sid}", "needs a 'variant'")


def read_bundle(path: str | Path) -> Bundle:
    """Read ``path`` (a bundle directory), check every documented field and every stimulus file's digest.

    Raises
    ------
    BundleError
        Naming the file and the field that is wrong.
    """
    root = Path(path)
    if not root.is_dir():
        raise BundleError(f"{root}: not a bundle directory (expected manifest.json, key.json, stimuli/)")
    manifest, manifest_bytes = _load_json(root / "manifest.json")
    key, key_bytes = _load_json(root / "key.json")
    stim_sets = _check_manifest(manifest, str(root / "manifest.json"))
    _check_key(key, manifest, stim_sets, str(root / "key.json"))
    if (root / "record.json").is_file():  # the study record: kept with the key, which the database stores
        record, _ = _load_json(root / "record.json")
        _require(record == key.get("record"), str(root / "record.json"),
                 "differs from the key's 'record' (the bundle was changed after its build)")
    declared = {s["stimulus_id"]: s for sec in manifest["sections"] for st in sec["sets"] for s in st["stimuli"]}
    if manifest.get("training"):
        declared.update({s["stimulus_id"]: s for s in manifest["training"]["stimuli"]})
    stimuli: dict[str, tuple[str, bytes]] = {}
    for sid, stim in declared.items():
        file = root / stim["file"]
        if not file.is_file():
            raise BundleError(f"{file}: stimulus file not found")
        data = file.read_bytes()
        if hashlib.sha256(data).hexdigest() != stim["sha256"]:
            raise BundleError(f"{file}: sha256 differs from the manifest (the bundle is corrupt or was edited)")
        stimuli[sid] = (stim_sets[sid], data)
    return Bundle(root, manifest, key, manifest_bytes, key_bytes, stimuli)


def publish(session: Session, bundle: Bundle, replace: bool = False) -> str:
    """Import ``bundle``; return ``"created"``, ``"unchanged"`` or ``"replaced"``.

    Publishing the same bundle twice changes nothing. A different bundle under a published survey id is refused
    unless ``replace``, and even then only while nobody has started the survey (their answers refer to it).
    """
    existing = session.get(Survey, bundle.survey_id)
    if existing is not None and existing.bundle_sha256 == bundle.sha256:
        return "unchanged"
    if existing is not None:
        if not replace:
            raise BundleError(f"survey {bundle.survey_id!r} is already published from a different bundle; "
                              "pass --replace to replace it")
        started = session.scalar(select(func.count()).select_from(Participant)
                                 .where(Participant.survey_id == bundle.survey_id))
        if started:
            raise BundleError(f"survey {bundle.survey_id!r} has {started} participants; publish the changed "
                              "bundle under a new survey_id instead of replacing it")
        session.execute(delete(Stimulus).where(Stimulus.survey_id == bundle.survey_id))
        session.delete(existing)
        session.flush()
    clash = session.scalars(select(Stimulus.stimulus_id).where(Stimulus.stimulus_id.in_(bundle.stimuli))).first()
    if clash:
        raise BundleError(f"stimulus id {clash} is already used by another published survey")
    caps = study.settings(bundle.manifest)
    session.add(Survey(survey_id=bundle.survey_id, title=bundle.manifest["title"],
                       manifest_json=bundle.manifest_bytes.decode(), key_json=bundle.key_bytes.decode(),
                       bundle_sha256=bundle.sha256, n_participants=0, state="open",
                       max_participants=caps.max_participants, closes_at=caps.closes_at, deletions=0))
    session.flush()
    for sid, (set_id, data) in sorted(bundle.stimuli.items()):
        session.add(Stimulus(stimulus_id=sid, survey_id=bundle.survey_id, set_id=set_id,
                             sha256=hashlib.sha256(data).hexdigest(), data=data))
    return "created" if existing is None else "replaced"
