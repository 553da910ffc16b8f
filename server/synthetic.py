"""Seeded synthetic bundles and participants, for the tests and the report example (never for real studies).

The bundle follows docs/contracts.md section 3 exactly, by default with the thesis's design: a jitter section and a
naturalness section, each with MPJPE- and AAE-priority sets of six variants. The .glb bytes are placeholders:
the server never parses them. Participants rank by a Thurstonian model: each variant has a latent quality per
criterion, each judgement adds Gaussian noise, and the ranking sorts by the noisy quality.
"""

from __future__ import annotations

import hashlib
import json
import random
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

VARIANTS = ("ground_truth", "noisy", "bspline", "savgol", "des", "lstm")
LABELS = ["A", "B", "C", "D", "E", "F"]


def _sid(seed: int, *parts: object) -> str:
    return hashlib.sha256(":".join(map(str, (seed, *parts))).encode()).hexdigest()[:16]


THESIS_SECTIONS = (("jitter", "Jitter"), ("naturalness", "Natural movement"))


# What every synthetic manifest says the same way.
_FIXED: dict[str, Any] = {
    "texts": {"welcome": "Welcome", "consent": "Consent", "instructions": "Instructions", "completion": "Thank you"},
    "feedback": [{"id": "difficulty", "text": "How hard was it?", "kind": "scale", "min": 1, "max": 5},
                 {"id": "comments", "text": "Anything else?", "kind": "text"}],
    "completion": {"code": "C0DE1234", "redirect_url": "https://app.prolific.com/submissions/complete?cc=C0DE1234"},
}


def make_bundle(survey_id: str = "synthetic", sets_per_panel: int = 2, seed: int = 0,
                counterbalance: Mapping[str, str] | None = None, training: bool = True,
                attention_check: bool = False, variants: Sequence[str] = VARIANTS,
                sections: Sequence[tuple[str, str]] = THESIS_SECTIONS,
                priorities: Sequence[str | None] = ("mpjpe", "aae"),
                study: Mapping[str, Any] | None = None) -> tuple[dict, dict, dict[str, bytes]]:
    """Return ``(manifest, key, {stimulus_id: glb_bytes})``: by default the thesis's two-section, two-priority
    survey of six variants; ``variants`` (2..8 names), ``sections`` (``(section_id, title)`` pairs) and
    ``priorities`` (``None``: sets without one) give other designs.

    ``attention_check`` adds a set "jitter-check" to the first section whose last variant's slot holds a
    deliberately "broken" stimulus, as the builder's attention checks do. ``study`` is the manifest's study
    block (default: Prolific ids not required, so that tests may start participants without them).
    """
    if sets_per_panel < 1:
        raise ValueError(f"sets_per_panel must be at least 1, got {sets_per_panel}")
    if not 2 <= len(variants) <= 8 or len(set(variants)) != len(variants):
        raise ValueError(f"variants must be 2 to 8 distinct names, got {list(variants)}")
    if not sections or not priorities:
        raise ValueError("sections and priorities must each name at least one")
    variants = tuple(variants)
    rng = random.Random(seed)
    blobs: dict[str, bytes] = {}
    key_sets: dict[str, dict] = {}
    key_stimuli: dict[str, dict] = {}
    section_docs: list[dict] = []

    def stimuli_for(section_id: str, set_id: str, variants: tuple[str, ...] = variants) -> list[dict]:
        out = []
        for v_index, variant in enumerate(variants):
            sid = _sid(seed, survey_id, section_id, set_id, variant)
            data = b"glTF" + hashlib.sha256(sid.encode()).digest() * 4
            blobs[sid] = data
            base = {"ground_truth": 0.0, "noisy": 40.0}.get(variant, 20.0 + 3 * v_index)
            key_stimuli[sid] = {
                "set_id": set_id, "variant": variant, "method": variant,
                "params": {"window_length": 21, "polyorder": 4} if variant == "savgol" else {},
                "is_ground_truth": variant == "ground_truth", "is_noisy": variant == "noisy",
                "is_attention_check": variant == "broken",
                "metrics": {"mpjpe_mm": round(base + rng.uniform(0, 2), 3),
                            "accel_mm_per_frame2": round(base / 4 + rng.uniform(0, 1), 3)}}
            out.append({"stimulus_id": sid, "file": f"stimuli/{sid}.glb", "bytes": len(data),
                        "sha256": hashlib.sha256(data).hexdigest()})
        return sorted(out, key=lambda s: s["stimulus_id"])

    for section_id, title in sections:
        sets = []
        for priority in priorities:
            for k in range(sets_per_panel):
                set_id = f"{section_id}-{priority}-{k + 1}" if priority else f"{section_id}-{k + 1}"
                clip = ("deepmimic/walk", "deepmimic/run", "deepmimic/jump")[k % 3]
                key_sets[set_id] = {"section_id": section_id, "clip": clip, "priority": priority,
                                    "noise": {"model": "final", "seed": k, "params": {}}, "frames": 150,
                                    "fps": 30.0, "attention_check": False}
                sets.append({"set_id": set_id, "frames": 150, "fps": 30.0, "duration_s": 5.0,
                             "stimuli": stimuli_for(section_id, set_id)})
        if attention_check and section_id == sections[0][0]:
            key_sets["jitter-check"] = {"section_id": section_id, "clip": "deepmimic/walk", "priority": priorities[0],
                                        "noise": {"model": "final", "seed": 0, "params": {}}, "frames": 150,
                                        "fps": 30.0, "attention_check": True}
            sets.append({"set_id": "jitter-check", "frames": 150, "fps": 30.0, "duration_s": 5.0,
                         "stimuli": stimuli_for(section_id, "jitter-check", variants[:-1] + ("broken",))})
        section_docs.append({"section_id": section_id, "title": title,
                         "criterion": f"Rank the characters by {title.lower()}, best first.", "sets": sets})
    manifest: dict[str, Any] = {
        "format": "jitterlab-bundle/1", "survey_id": survey_id, "title": "Synthetic survey", **_FIXED,
        "counterbalance": dict(counterbalance or {"sections": "latin_square", "sets": "random"}),
        "labels": [chr(ord("A") + i) for i in range(len(variants))], "training": None,
        "sections": section_docs,
        "study": dict(study if study is not None else {"require_prolific": False})}
    if training:
        manifest["training"] = {"set_id": "training", "stimuli": stimuli_for("training", "training")}
        key_sets["training"] = {"section_id": "training", "clip": "deepmimic/walk", "priority": priorities[0],
                                "noise": {"model": "final", "seed": 99, "params": {}}, "frames": 150,
                                "fps": 30.0, "attention_check": False}
    key = {"format": "jitterlab-key/1", "survey_id": survey_id, "config_sha256": "0" * 64, "seed": seed,
           "sets": key_sets, "stimuli": key_stimuli}
    return manifest, key, blobs


def write_bundle(directory: str | Path, manifest: dict, key: dict, blobs: Mapping[str, bytes]) -> Path:
    """Write the documented layout: manifest.json, key.json, stimuli/<id>.glb."""
    root = Path(directory)
    (root / "stimuli").mkdir(parents=True, exist_ok=True)
    (root / "manifest.json").write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    (root / "key.json").write_text(json.dumps(key, indent=2, sort_keys=True) + "\n")
    for sid, data in blobs.items():
        (root / "stimuli" / f"{sid}.glb").write_bytes(data)
    return root


# Latent quality per (criterion, variant): higher is ranked better. Roughly the thesis's finding that the
# smoothed variants beat the noisy one and the ground truth beats everything.
THESIS_LIKE = {"jitter": {"ground_truth": 3.0, "noisy": 0.0, "bspline": 1.6, "savgol": 2.0, "des": 1.0,
                          "lstm": 1.4, "broken": -3.0},
               "naturalness": {"ground_truth": 2.5, "noisy": 0.3, "bspline": 1.5, "savgol": 1.7, "des": 1.1,
                               "lstm": 1.2, "broken": -3.0}}


def thurstone_ranker(quality: Mapping[str, Mapping[str, float]], noise_sd: float = 1.0
                     ) -> Callable[[random.Random, str, list[tuple[str, str]]], list[str]]:
    """A ranker: ``(rng, criterion, [(label, variant)]) -> labels best first`` from latent qualities."""
    if noise_sd < 0:
        raise ValueError(f"noise_sd must be non-negative, got {noise_sd}")

    def rank(rng: random.Random, criterion: str, shown: list[tuple[str, str]]) -> list[str]:
        scored = [(quality[criterion][variant] + rng.gauss(0.0, noise_sd), label) for label, variant in shown]
        return [label for _, label in sorted(scored, reverse=True)]

    return rank


def run_participants(client, survey_id: str, key: dict, n: int, ranker, seed: int = 0,
                     complete: bool = True, by_set: Mapping[str, Callable] | None = None,
                     playback: Callable[[random.Random, int, str], dict | None] | None = None,
                     prolific_pids: Sequence[str] | None = None) -> list[dict]:
    """Drive ``n`` participants through the real API with a Flask test client; return their creation bodies.

    ``by_set`` maps set ids to the ranker used for that set instead of ``ranker`` (a set nobody can judge);
    ``playback(rng, participant_index, set_id)`` gives the ranking's playback record (fps, hidden, frames);
    ``prolific_pids`` the participants' Prolific ids (default P0000, P0001, ...).
    """
    rng = random.Random(seed)
    created = []
    for i in range(n):
        pid = prolific_pids[i] if prolific_pids is not None else f"P{i:04d}"
        resp = client.post(f"/api/v1/surveys/{survey_id}/participants", json={"prolific_pid": pid})
        if resp.status_code != 201:
            raise RuntimeError(f"creating participant {i} failed: {resp.status_code} {resp.get_data(True)}")
        body = resp.get_json()
        headers = {"Authorization": f"Bearer {body['token']}"}
        for section in body["assignment"]["sections"]:
            for st in section["sets"]:
                shown = [(s["label"], key["stimuli"][s["url"].rsplit("/", 1)[1][:16]]["variant"])
                         for s in st["stimuli"]]
                ranking = (by_set or {}).get(st["set_id"], ranker)(rng, section["section_id"], shown)
                answer = {"ranking": ranking, "seconds_on_set": round(rng.uniform(15, 60), 1),
                          "loops_watched": rng.randint(1, 4)}
                record = playback(rng, i, st["set_id"]) if playback else None
                if record is not None:
                    answer["playback"] = record
                r = client.put(f"/api/v1/participants/{body['participant_id']}/rankings/{st['set_id']}",
                               json=answer, headers=headers)
                if r.status_code != 200:
                    raise RuntimeError(f"ranking failed: {r.status_code} {r.get_data(True)}")
        if complete:
            r = client.post(f"/api/v1/participants/{body['participant_id']}/complete", headers=headers)
            if r.status_code != 200:
                raise RuntimeError(f"completion failed: {r.status_code} {r.get_data(True)}")
        created.append(body)
    return created
