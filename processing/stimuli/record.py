"""The study record: what a bundle was built from and which analysis was planned, fixed before any answer.

``jitterlab build`` writes it as ``record.json`` next to the manifest and copies it into ``key.json`` as
``"record"``, so that the server keeps it with the key at publish and the report can compare the analysis it
ran with the one planned here. Nothing in it depends on the time or the machine: two builds of one config
write the same bytes.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from processing.stimuli.digests import code_version, file_digest, write_json
from processing.stimuli.plan import SetPlan, SurveyPlan

__all__ = ["RECORD_FORMAT", "PLANNED_TESTS", "study_record", "write_record"]

RECORD_FORMAT = "jitterlab-record/1"
# The analysis the report runs (server/report/stats.py); the record names it so that a later change shows.
PLANNED_TESTS = {
    "unit": "participant: ranks averaged over the participant's sets of a panel (criterion x priority)",
    "omnibus": "friedman",
    "posthoc": "wilcoxon_signed_rank",
    "correction": "holm",
    "attention_check_sets": "excluded from the statistics",
}


# What the stimuli were made from, with licence and attribution (docs/data-licences.md has the full text).
DATA_SOURCES = {
    "deepmimic": {"name": "DeepMimic humanoid motion clips, as shipped in pybullet_data (the PyPI package pybullet)",
                  "licence": "MIT (DeepMimic, Peng et al. 2018); pybullet_data under the zlib licence of bullet3",
                  "attribution": "X. B. Peng, P. Abbeel, S. Levine, M. van de Panne: DeepMimic, ACM TOG 37(4), "
                                 "2018; github.com/xbpeng/DeepMimic, github.com/bulletphysics/bullet3"},
    "file": {"name": "a motion file the study's config names (the researcher's own data)",
             "licence": "as granted by the file's owner (the study record keeps its sha256)", "attribution": ""},
}


def _data_source(clip: str | None) -> str:
    return "deepmimic" if clip is not None and clip.startswith("deepmimic/") else "file"


def _noise(s: SetPlan) -> dict[str, Any]:
    from processing.noise import NoiseParams

    # Every parameter the noise model reads, defaults included: the record must not depend on today's defaults.
    full = dataclasses.asdict(NoiseParams(**s.noise_params))
    return {"model": s.noise_model, "seed": s.noise_seed, "given": dict(s.noise_params), "params": full}


def study_record(plan: SurveyPlan, code_sha256: str, clip_sha256: dict[str, str]) -> dict[str, Any]:
    """The record of a build of ``plan``.

    Parameters
    ----------
    plan : SurveyPlan
        The resolved config.
    code_sha256 : str
        Hash of the ``processing`` package's sources (the builder's cache key uses the same).
    clip_sha256 : dict
        Clip source -> sha256 of its file.

    Returns
    -------
    dict
        ``format``, ``survey_id``, ``config`` (file name and sha256), ``jitterlab`` (version, code hash),
        ``seeds`` (every seed the build used), ``sets`` (per set: clip, frames, noise with every parameter,
        variants with their resolved parameters) and ``analysis`` (the config's ``analysis`` block, the
        criteria of its sections and the tests the report runs).
    """
    from processing.resources import version

    cfg = plan.config
    presets = _presets(plan)
    sets = []
    seeds: dict[str, Any] = {"survey": cfg.seed, "noise": {}, "attention_check": {}, "methods": {}}
    for s in plan.all_sets():
        noise = {**_noise(s), "preset": presets.get(s.set_id)}
        seeds["noise"][s.set_id] = s.noise_seed
        variants = []
        for v in s.variants:
            variants.append({"name": v.name, "method": v.method, "kind": v.kind, "params": v.shown_params})
            if v.kind == "broken":
                seeds["attention_check"][s.set_id] = v.params["seed"]
            elif "seed" in v.params:
                seeds["methods"][f"{s.set_id}/{v.name}"] = v.params["seed"]
        sets.append({"set_id": s.set_id, "section_id": s.section_id, "clip": s.clip,
                     "data_source": _data_source(s.clip),
                     "clip_sha256": clip_sha256.get(s.source), "cut": list(s.cut), "frames": s.n_frames,
                     "fps": s.fps, "priority": s.priority, "attention_check": s.attention_check,
                     "noise": noise, "variants": variants})
    criteria = [{"section_id": sec.id, "criterion_id": getattr(sec, "criterion_id", None) or sec.id,
                 "criterion": sec.criterion} for sec in cfg.sections]
    return {
        "format": RECORD_FORMAT,
        "survey_id": cfg.survey_id,
        "config": {"file": Path(plan.file).name, "sha256": plan.config_sha256},
        "jitterlab": {"version": version(), "code_sha256": code_sha256},
        "seeds": seeds,
        "counterbalance": cfg.counterbalance.model_dump(),
        "priority_rule": cfg.priority_rule,
        "sets": sets,
        "data_sources": {k: DATA_SOURCES[k] for k in sorted({_data_source(s.clip) for s in plan.all_sets()})},
        "analysis": {**cfg.analysis.model_dump(), "criteria": criteria, "tests": dict(PLANNED_TESTS)},
    }


def _presets(plan: SurveyPlan) -> dict[str, str | None]:
    """set_id -> the noise preset its config named (the plan holds only the expanded parameters)."""
    cfg = plan.config
    specs: list = []
    by_section = {sec.id: sec for sec in cfg.sections}
    for section_id, sets in plan.sections:
        source = by_section[section_id]
        while source.sets_from is not None:  # a copy of a copy: the sets are the first section's
            source = by_section[source.sets_from]
        section_specs = list(source.sets or [])
        for k, s in enumerate(sets):
            spec = section_specs[k] if k < len(section_specs) else cfg.attention_check
            specs.append((s.set_id, spec))
    if plan.training is not None:
        specs.append((plan.training.set_id, cfg.training))
    return {set_id: (spec.noise.preset if spec is not None else None) for set_id, spec in specs}


def write_record(plan: SurveyPlan, out: Path) -> dict[str, Any]:
    """Write ``out/record.json`` for ``plan`` and return the record (the builder puts it into the key too)."""
    clips = {s.source: file_digest(s.source) for s in plan.all_sets()}
    record = study_record(plan, code_version(), clips)
    write_json(Path(out) / "record.json", record)
    return record
