"""The stimulus bundle (docs/contracts.md section 3): ``manifest.json``, ``key.json`` and ``stimuli/*.glb``.

Every (section, set, variant) gets its own opaque id and file, even where two variants give identical motion;
each file carries its id, so no two files (and no two hashes in the manifest) are equal. Files are
deterministic, so two builds of one config are byte-identical; each .glb with its metrics is cached under
``DIR/.cache`` by a hash of everything it is made from (clip file, frames, noise, method and parameters,
checkpoint file, and the code of ``processing``).
"""

from __future__ import annotations

import hashlib
import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from processing.stimuli.bounds import add_bounds
from processing.stimuli.digests import code_version, file_digest, write_json
from processing.stimuli.gltf import stamp
from processing.stimuli.plan import SetPlan, SurveyPlan, VariantPlan
from processing.stimuli.record import write_record

if TYPE_CHECKING:
    from processing.motion import Motion
    from processing.stimuli.character import CharacterMesh

__all__ = ["BuildResult", "build_bundle", "stimulus_id"]

MANIFEST_FORMAT = "jitterlab-bundle/1"
KEY_FORMAT = "jitterlab-key/1"


@dataclass(frozen=True)
class BuildResult:
    out: Path
    n_stimuli: int
    n_cached: int
    bytes_total: int


def stimulus_id(seed: int, survey_id: str, section_id: str | None, set_id: str, variant: str) -> str:
    """16 hex digits from the survey's seed and (section, set, variant): stable across builds, opaque."""
    text = "\x1f".join(["jitterlab-stimulus/1", str(seed), survey_id, section_id or "", set_id, variant])
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def build_bundle(plan: SurveyPlan, out: str | Path, *, progress: bool = False, cache: bool = True) -> BuildResult:
    """Build every stimulus of ``plan`` into the folder ``out`` and write the manifest and the key.

    Stale ``.glb`` files in ``out/stimuli`` from an earlier build are removed; the manifest and key are deleted
    first and written last, so a build that fails leaves no manifest.
    """
    from tqdm import tqdm

    from processing.datasets import load

    out = Path(out)
    stimuli_dir = out / "stimuli"
    stimuli_dir.mkdir(parents=True, exist_ok=True)
    # An old manifest would describe files this build is about to overwrite: a build that fails halfway must
    # leave no manifest at all rather than one whose hashes no longer match.
    for name in ("manifest.json", "key.json", "record.json"):
        (out / name).unlink(missing_ok=True)
    cache_dir = out / ".cache"
    if cache:
        cache_dir.mkdir(exist_ok=True)
    cfg = plan.config
    sets = plan.all_sets()
    key_sets: dict[str, Any] = {}
    key_stimuli: dict[str, Any] = {}
    listed: dict[str, list[dict[str, Any]]] = {}
    n_cached = 0
    bar = tqdm(total=sum(len(s.variants) for s in sets), desc=f"build {cfg.survey_id}", unit="stimulus",
               file=sys.stderr, disable=not progress)
    with bar:
        for s in sets:
            builder = _SetBuilder(s, load(s.source, **s.load_options))
            key_sets[s.set_id] = _set_key(s)
            entries = []
            for v in s.variants:
                sid = stimulus_id(cfg.seed, cfg.survey_id, s.section_id, s.set_id, v.name)
                if sid in key_stimuli:
                    raise ValueError(f"stimulus id {sid} is not unique (set {s.set_id}, variant {v.name})")
                data, metrics, hit = builder.stimulus(v, cache_dir if cache else None)
                data = stamp(data, sid)
                n_cached += hit
                (stimuli_dir / f"{sid}.glb").write_bytes(data)
                entries.append({"stimulus_id": sid, "file": f"stimuli/{sid}.glb", "bytes": len(data),
                                "sha256": hashlib.sha256(data).hexdigest()})
                key_stimuli[sid] = {
                    "set_id": s.set_id, "variant": v.name, "method": v.method, "params": v.shown_params,
                    "is_ground_truth": v.kind == "ground_truth", "is_noisy": v.kind == "noisy",
                    "is_attention_check": v.kind == "broken", "metrics": metrics,
                }
                plugin = _plugin(v)
                if plugin is not None:  # a method from another package: which one, which version
                    key_stimuli[sid]["plugin"] = plugin
                if v.source is not None:  # a method's output computed elsewhere: which file exactly
                    key_stimuli[sid]["source_sha256"] = file_digest(v.source)
                bar.update(1)
            listed[s.set_id] = sorted(entries, key=lambda e: e["stimulus_id"])
    wanted = {f"{sid}.glb" for sid in key_stimuli}
    for stale in stimuli_dir.glob("*.glb"):
        if stale.name not in wanted:
            stale.unlink()
    if cache:
        # The cache holds what this config needs, so that it does not grow with every edit of the config.
        used = {_cache_key(s, v) for s in sets for v in s.variants}
        for entry in cache_dir.iterdir():
            if entry.suffix in (".glb", ".json") and entry.stem not in used:
                entry.unlink()
    manifest = add_bounds(_manifest(plan, listed), out)  # where each set's characters ever are
    key = {"format": KEY_FORMAT, "survey_id": cfg.survey_id, "config_sha256": plan.config_sha256,
           "seed": cfg.seed, "sets": key_sets, "stimuli": key_stimuli}
    key["record"] = write_record(plan, out)  # record.json; in the key too, which the server keeps at publish
    write_json(out / "key.json", key)
    write_json(out / "manifest.json", manifest)
    total = sum(e["bytes"] for es in listed.values() for e in es)
    return BuildResult(out, len(key_stimuli), n_cached, total)


class _SetBuilder:
    """Makes the motions of one set lazily: a fully cached set never loads noise or methods."""

    def __init__(self, plan: SetPlan, clip: Any) -> None:
        self.plan, self.clip = plan, clip
        self._truth: Motion | None = None
        self._noisy: Motion | None = None
        self._mesh: CharacterMesh | None = None

    def mesh(self):
        if self._mesh is None:
            from processing.stimuli.character import build_character

            self._mesh = build_character(self.clip.skeleton)
        return self._mesh

    def truth(self):
        if not self.plan.has_truth:
            return None
        if self._truth is None:
            from processing.stimuli.variants import ground_truth

            self._truth = ground_truth(self.plan, self.clip, self.mesh())
        return self._truth

    def noisy(self):
        if self._noisy is None:
            from processing.stimuli.variants import noisy, real_noisy

            self._noisy = (noisy(self.plan, self.truth()) if self.plan.noisy is None
                           else real_noisy(self.plan, self.clip, self.mesh()))
        return self._noisy

    def stimulus(self, v: VariantPlan, cache_dir: Path | None) -> tuple[bytes, dict[str, float] | None, bool]:
        key = _cache_key(self.plan, v)
        if cache_dir is not None:
            glb, meta = cache_dir / f"{key}.glb", cache_dir / f"{key}.json"
            if glb.is_file() and meta.is_file():
                data = glb.read_bytes()
                record = json.loads(meta.read_text())
                if record.get("sha256") == hashlib.sha256(data).hexdigest():
                    return data, record["metrics"], True
        data, metrics = self._make(v)
        if cache_dir is not None:
            glb.write_bytes(data)
            write_json(meta, {"sha256": hashlib.sha256(data).hexdigest(), "metrics": metrics})
        return data, metrics, False

    def _make(self, v: VariantPlan) -> tuple[bytes, dict[str, float] | None]:
        from processing import metrics
        from processing.stimuli.gltf import motion_to_glb, stored
        from processing.stimuli.variants import variant_motion

        truth = self.truth()
        if v.kind == "source":
            from processing.stimuli.variants import from_file

            motion = from_file(v, self.plan, self.clip, self.mesh())
        else:
            motion = variant_motion(v, truth, self.noisy() if v.kind not in ("ground_truth", "broken") else truth)
        if truth is None:  # real noise without ground truth: nothing to measure against
            return motion_to_glb(motion, self.mesh()), None
        # Measured as the files hold them (quantised): what the participant sees, to well under a tenth of a mm.
        shown, reference = stored(motion), stored(truth)
        scores = {"mpjpe_mm": _fixed(metrics.mpjpe(shown, reference)),
                  "accel_mm_per_frame2": _fixed(metrics.acceleration_error(shown, reference))}
        return motion_to_glb(motion, self.mesh()), scores


def _fixed(x: float) -> float:
    # Six decimals: far below what matters, and the same text on every run.
    return float(f"{x:.6f}")


def _read_with(s: SetPlan) -> dict[str, Any]:
    """The clip's read options as the key records them: ``{"bvh": ...}`` or ``{"amc": ...}``, an ASF by its file
    name and digest (not its absolute path, which differs between machines)."""
    opts = dict(s.load_options)
    if not s.source.lower().endswith(".amc"):
        return {"bvh": opts}
    if "asf" in opts:
        asf = opts.pop("asf")
        opts["asf"], opts["asf_sha256"] = Path(asf).name, file_digest(asf)
    return {"amc": opts}


def _set_key(s: SetPlan) -> dict[str, Any]:
    key = {"section_id": s.section_id, "clip": s.clip, "priority": s.priority,
           "noise": {"model": s.noise_model, "seed": s.noise_seed, "params": s.noise_params},
           "frames": s.n_frames, "fps": s.fps, "attention_check": s.attention_check}
    if s.noisy is not None:  # a real estimator's output instead of a noise model
        info = s.noisy
        key["noise"] = {"source": info["file"], "sha256": file_digest(info["source"]), "offset": info["offset"],
                        "fps": info["fps"], "resampled": info["resampled"]}
    if s.load_options:
        key.update(_read_with(s))  # how the clip was read
    if not s.has_truth:
        key["ground_truth"] = False
        key["metrics"] = "none: real noise without a clip has no ground truth, so no variant is measured"
    return key


def _manifest(plan: SurveyPlan, listed: dict[str, list[dict[str, Any]]]) -> dict[str, Any]:
    cfg = plan.config
    n_labels = len(plan.all_sets()[0].variants)
    by_id = {s.set_id: s for s in plan.all_sets()}

    def set_entry(set_id: str) -> dict[str, Any]:
        s = by_id[set_id]
        return {"set_id": set_id, "frames": s.n_frames, "fps": s.fps,
                "duration_s": _fixed((s.n_frames - 1) / s.fps), "stimuli": listed[set_id]}

    sections_by_id = {sec.id: sec for sec in cfg.sections}
    # Only a config that has a study block says one: the server's defaults are the block's (docs/contracts.md).
    study = {"study": cfg.study.manifest(bool(cfg.completion.code))} if "study" in cfg.model_fields_set else {}
    return {**study,
        "format": MANIFEST_FORMAT,
        "survey_id": cfg.survey_id,
        "title": cfg.title,
        "texts": cfg.texts.model_dump(),
        "feedback": [q.model_dump(exclude_none=True) for q in cfg.feedback],
        "completion": {"code": cfg.completion.code, "redirect_url": cfg.completion.redirect_url},
        "counterbalance": cfg.counterbalance.model_dump(),
        "analysis": cfg.analysis.model_dump(),
        "labels": [chr(ord("A") + i) for i in range(n_labels)],
        "training": ({"set_id": plan.training.set_id, "stimuli": listed[plan.training.set_id]}
                     if plan.training else None),
        "sections": [
            {"section_id": sid, "title": sections_by_id[sid].title, "criterion": sections_by_id[sid].criterion,
             # what the report groups sections by, from the config (default: the section's id), never guessed
             "criterion_id": sections_by_id[sid].criterion_id or sid,
             "sets": [set_entry(s.set_id) for s in sets]}
            for sid, sets in plan.sections
        ],
    }


def _cache_key(s: SetPlan, v: VariantPlan) -> str:
    parts: dict[str, Any] = {
        "code": code_version(), "clip": file_digest(s.source), "cut": list(s.cut), "kind": v.kind,
        "method": v.method, "params": v.shown_params,
    }
    if v.kind != "ground_truth":
        parts["noise"] = [s.noise_model, s.noise_seed, s.noise_params]
    if s.noisy is not None:
        parts["noisy"] = [s.noisy["file"], file_digest(s.noisy["source"]), s.noisy["offset"], s.has_truth]
    if v.source is not None:
        parts["source"] = file_digest(v.source)
    if s.load_options:
        parts["load"] = _read_with(s)
    if isinstance(v.params.get("checkpoint"), str) and v.params["checkpoint"] != "auto":
        from processing.resources import resolve

        parts["checkpoint"] = file_digest(str(resolve(v.params["checkpoint"])))  # the file the method opens
    plugin = _plugin(v)
    if plugin is not None:  # the plugin's code is not in code_version(): its version and file hash are
        parts["plugin"] = plugin
    text = json.dumps(parts, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:32]


def _plugin(v: VariantPlan) -> dict[str, Any] | None:
    if v.kind != "method":
        return None
    from processing.smoothing.plugins import provenance

    # Loading the config resolved every method's parameters, so a plugin it names is loaded by now.
    return provenance(v.method)
