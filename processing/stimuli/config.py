"""Loading a survey config: YAML -> schema -> a checked :class:`SurveyPlan` that the builder follows.

Every mistake is one :class:`ConfigError` whose message names the file, the key path and what was expected, e.g.
``demo.yaml: sections[1].sets[2].clip: unknown clip 'deepmimic/wlak' (known: deepmimic/backflip, ...)``;
``all_errors=True`` (``jitterlab build --check``) gathers every mistake into one :class:`ConfigErrors`.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path
from typing import Any, cast

from processing.motion import Motion
from processing.stimuli.plan import SetPlan, SurveyPlan, VariantPlan
from processing.stimuli.schema import SetSpec, SurveyConfig
from processing.stimuli.variant_plan import VariantResolver, check_unique
from processing.stimuli.yamlfile import ConfigError, ConfigErrors, read_yaml, unique, validate

__all__ = ["ConfigError", "ConfigErrors", "MAX_VARIANTS", "MIN_VARIANTS", "SetPlan", "SurveyPlan", "VariantPlan",
           "load_config", "parse_config"]

# Characters on one page: the viewer lays out 2 to 8.
MIN_VARIANTS, MAX_VARIANTS = 2, 8


def load_config(path: str | Path, *, all_errors: bool = False) -> SurveyPlan:
    """Read, validate and resolve the survey config at ``path``; raises :class:`ConfigError` (the first mistake)
    or, with ``all_errors``, :class:`ConfigErrors` (every one found)."""
    file = str(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise ConfigError(file, "", f"cannot be read ({exc.strerror or exc})") from None
    return parse_config(raw, file=file, base_dir=Path(path).resolve().parent, all_errors=all_errors)


def parse_config(raw: bytes, *, file: str = "config.yaml", base_dir: Path | None = None,
                 all_errors: bool = False) -> SurveyPlan:
    """Validate and resolve config bytes; relative clip paths are taken from ``base_dir`` (default: cwd).

    With ``all_errors``, every mistake found is raised at once as :class:`ConfigErrors` (the shape checks all
    together; then, when the shape is right, each set's data checks, one set not stopping the next).
    """
    config = validate(read_yaml(raw, file), file, all_errors=all_errors)
    resolver = _Resolver(config, file, base_dir or Path.cwd(), collect=all_errors)
    plan = resolver.plan(hashlib.sha256(raw).hexdigest())
    if resolver.errors:
        raise ConfigErrors(unique(resolver.errors))
    return plan


class _Resolver:
    """Checks that need the data, in config order, and builds the plan."""

    def __init__(self, config: SurveyConfig, file: str, base_dir: Path, collect: bool = False) -> None:
        self.config, self.file, self.base_dir = config, file, base_dir
        from processing.smoothing.plugins import add_folder

        add_folder(base_dir)  # "mymethods:smooth" finds mymethods.py beside the config
        self._clips: dict[str, tuple[str, Motion]] = {}
        self.variants = VariantResolver(self.fail, base_dir, self._clip)
        # collect: a mistake is noted and the next check runs (each set on its own), for build --check
        self.collect = collect
        self.errors: list[ConfigError] = []

    def fail(self, path: str, problem: str) -> ConfigError:
        return ConfigError(self.file, path, problem)

    def attempt(self, check: Callable[..., Any], *args: Any) -> Any:
        """``check(*args)``; when collecting, a ConfigError is noted and None returned."""
        if not self.collect:
            return check(*args)
        try:
            return check(*args)
        except ConfigError as exc:
            self.errors.append(exc)
            return None

    def plan(self, sha: str) -> SurveyPlan:
        cfg = self.config
        self.attempt(self._unique, [q.id for q in cfg.feedback], "feedback", "question id")
        section_ids = [s.id for s in cfg.sections]
        self.attempt(self._unique, section_ids, "sections", "section id")
        self.attempt(self.variants.check_list, cfg.variants, "variants", self.errors.append if self.collect else None)
        # (section id, [(path, spec, set id)], the section copied by sets_from or None)
        specs: list[tuple[str, list[tuple[str, SetSpec, str]], str | None]] = []
        for i, section in enumerate(cfg.sections):
            path = f"sections[{i}]"
            if section.sets_from is not None:
                sources = [s for s in specs if s[0] == section.sets_from]
                if not sources:
                    earlier = ", ".join(s[0] for s in specs) or "none"
                    error = self.fail(f"{path}.sets_from", f"unknown section {section.sets_from!r} (sections "
                                      f"before this one: {earlier})")
                    if not self.collect:
                        raise error
                    self.errors.append(error)
                sets = [(p, spec) for p, spec, _ in sources[0][1]] if sources else []
            else:
                sets = [(f"{path}.sets[{k}]", spec) for k, spec in enumerate(section.sets or [])]
            # A copied set gets its own id: set ids are unique across the survey.
            ids = [(p, spec, spec.id if section.sets is not None and spec.id else f"{section.id}-{k + 1}")
                   for k, (p, spec) in enumerate(sets)]
            specs.append((section.id, ids, section.sets_from))
        check = cfg.attention_check
        if check is not None and check.section not in section_ids:
            self.attempt(self._raise, "attention_check.section",
                         f"unknown section {check.section!r} (sections: {', '.join(section_ids)})")
        priorities = self.attempt(self._priorities, specs) or {}
        sections = []
        set_ids: dict[str, str] = {}

        def one_set(spec: SetSpec, where: str, set_id: str, section_id: str | None,
                    priority: str | None) -> SetPlan | None:
            self._claim(set_ids, set_id, where)
            return self._set(spec, where, set_id, section_id, priority)

        for (section_id, section_sets, _), section in zip(specs, cfg.sections, strict=True):
            plans = []
            for k, (path, spec, set_id) in enumerate(section_sets):
                where = path if section.sets is not None else f"sections[{section_ids.index(section_id)}]"
                plans.append(self.attempt(one_set, spec, where, set_id, section_id, priorities.get((section_id, k))))
            if check is not None and check.section == section_id:
                check_id = check.id or f"{section_id}-{len(section_sets) + 1}"
                plans.append(self.attempt(one_set, check, "attention_check", check_id, section_id,
                                          check.priority or "mpjpe"))
            sections.append((section_id, tuple(p for p in plans if p is not None)))
        training = None
        if cfg.training is not None:
            training = self.attempt(one_set, cfg.training, "training", cfg.training.id or "training", None,
                                    cfg.training.priority or "mpjpe")
        if self.errors:
            return SurveyPlan(cfg, self.file, sha, tuple(sections), training)  # not used: the caller raises
        counts = {len(p.variants) for _, ps in sections for p in ps} | ({len(training.variants)} if training else set())
        if len(counts) > 1:
            raise self.fail("variants", f"every set must show the same number of variants, found {sorted(counts)}")
        shown = next(iter(counts))
        if not MIN_VARIANTS <= shown <= MAX_VARIANTS:
            raise self.fail("variants", f"a set shows {MIN_VARIANTS} to {MAX_VARIANTS} variants (the viewer lays "
                            f"out that many), these sets show {shown}")
        return SurveyPlan(cfg, self.file, sha, tuple(sections), training)

    # -- pieces ------------------------------------------------------------------------------------------------
    def _raise(self, path: str, problem: str) -> None:
        raise self.fail(path, problem)

    def _unique(self, values: list[str], path: str, what: str) -> None:
        check_unique(values, path, what, self.fail)

    def _claim(self, seen: dict[str, str], set_id: str, path: str) -> None:
        if set_id in seen:
            raise self.fail(path, f"set id {set_id!r} is used twice (also {seen[set_id]}); set ids are unique "
                            "across the whole survey")
        seen[set_id] = path

    def _priorities(self, specs: list) -> dict[tuple[str, int], str | None]:
        """Each set's priority; with priority_rule swap, a clip's priority alternates between sections."""
        out: dict[tuple[str, int], str | None] = {}
        shown: dict[str, list[tuple[str, str | None, str]]] = {}  # clip -> [(section, priority, path)]
        swap = self.config.priority_rule == "swap"
        for section_id, sets, source in specs:
            for k, (path, spec, _) in enumerate(sets):
                before = [s for s in shown.get(spec.clip_key, []) if s[0] != section_id]
                if source is not None:  # a sets_from copy: the rule decides
                    theirs = out[(source, k)]
                    own = ("aae" if theirs == "mpjpe" else "mpjpe") if swap else theirs
                elif spec.priority is None:
                    if not swap:
                        own = None  # a design without priorities
                    elif not before:
                        raise self.fail(f"{path}.priority", "required key is missing (mpjpe or aae); "
                                        "priority_rule: none allows a design without priorities")
                    else:
                        own = "aae" if before[-1][1] == "mpjpe" else "mpjpe"
                else:
                    own = spec.priority
                    if swap and before and before[-1][1] == own:
                        raise self.fail(f"{path}.priority",
                                        f"{own!r} breaks priority_rule swap: clip {spec.clip_key!r} already has "
                                        f"priority {own!r} in {before[-1][2]}; use the other one or "
                                        "priority_rule: none")
                out[(section_id, k)] = own
                shown.setdefault(spec.clip_key, []).append((section_id, own, path))
        return out

    def _clip(self, clip: str, path: str, options: dict[str, Any] | None = None) -> tuple[str, Motion]:
        key = f"{clip}\x1f{sorted((options or {}).items())}"
        if key not in self._clips:
            from processing.datasets import EMBEDDED_PREFIX, embedded_clips, load
            from processing.errors import MotionError

            if clip.startswith(EMBEDDED_PREFIX):
                if clip not in embedded_clips():
                    raise self.fail(path, f"unknown clip {clip!r} (known: {', '.join(embedded_clips())})")
                source = clip
            else:
                source = str((self.base_dir / clip).resolve())
            try:
                self._clips[key] = (source, load(source, **(options or {})))
            except MotionError as exc:
                raise self.fail(path, f"cannot load clip {clip!r}: {exc.problem}") from None
        return self._clips[key]

    def _load_options(self, spec: SetSpec, path: str) -> dict[str, Any]:
        """``processing.load``'s options from the set's ``bvh:`` or ``amc:`` block (the ASF path made absolute,
        relative to the config), each refused on a clip of another format."""
        for key, kind, block in (("bvh", "a BVH", spec.bvh), ("amc", "an AMC", spec.amc)):
            if block is not None and not spec.clip_key.lower().endswith(f".{key}"):
                raise self.fail(f"{path}.{key}", f"belongs to {kind} clip; {spec.clip_key!r} is not a .{key} file")
        if spec.bvh is not None:
            return spec.bvh.model_dump()
        if spec.amc is None:
            return {}
        options = spec.amc.model_dump(exclude_none=True)
        if "asf" in options:
            asf = (self.base_dir / options["asf"]).resolve()
            if not asf.is_file():
                raise self.fail(f"{path}.amc.asf", f"no such skeleton file: {asf}")
            options["asf"] = str(asf)
        return options

    def _set(self, spec: SetSpec, path: str, set_id: str, section_id: str | None,
             priority: str | None) -> SetPlan | None:
        """The set's plan; None when collecting and one of its checks failed (the mistakes are noted)."""
        has_truth = spec.clip is not None
        clip_path = f"{path}.clip" if has_truth else f"{path}.noisy.source"
        options = self._load_options(spec, path)
        source, motion = self._clip(spec.clip_key, clip_path, options)
        cut = self._cut(spec, motion, path)
        n_frames = cut[2] - cut[1] if cut[0] == "slice" else cut[1]
        noted = len(self.errors)  # when collecting: the checks below each run, and the set is dropped after
        self.attempt(self._check_noise, spec, path)
        noisy = None
        if spec.noisy is not None:
            noisy = self.attempt(self._noisy, spec, path, motion, cut) if has_truth else {
                "file": spec.noisy.source, "source": source, "offset": 0, "fps": motion.fps, "resampled": None}
            if not has_truth and spec.noisy.offset:
                raise self.fail(f"{path}.noisy.offset", "aligns the file with a clip; this set has none (give the "
                                "file's own frames with frames or duration_s)")
        variant_path = f"{path}.variants" if spec.variants is not None else "variants"
        specs = spec.variants if spec.variants is not None else self.config.variants
        if spec.variants is not None:
            self.variants.check_list(spec.variants, variant_path, self.errors.append if self.collect else None)
        resolver = self.variants
        unloaded = [(variant_path, v.name) in resolver.failed for v in specs]  # said once, at the variant list
        resolved: list[VariantPlan | None] = [
            None if skip else self.attempt(resolver.variant, v, f"{variant_path}[{i}]", priority, n_frames, motion.fps)
            if v.source is None else self.attempt(resolver.source, v, f"{variant_path}[{i}]", spec.clip_key, motion,
                                                  cut, n_frames)
            for i, (v, skip) in enumerate(zip(specs, unloaded, strict=True))]
        if len(self.errors) > noted:
            return None
        where = [i for i, v in enumerate(resolved) if v is not None]  # each kept variant's index in the list
        variants = [v for v in resolved if v is not None]
        if not has_truth:
            for i, v in enumerate(variants):
                if v.kind == "ground_truth":
                    raise self.fail(f"{variant_path}[{i}]", f"set {set_id} has real noise and no clip, so no ground "
                                    "truth to show: give the set its own variants without ground_truth")
            if getattr(spec, "broken", None) is not None:
                raise self.fail(path, "an attention check shakes the ground truth: it needs a clip")
        self.variants.no_duplicates(variants, variant_path)
        check = getattr(spec, "broken", None)
        if check is not None and not any(unloaded):
            names = [v.name for v in variants]
            target = check.replaces or names[-1]
            if target not in names:
                raise self.fail(f"{path}.broken.replaces", f"no variant {target!r} (variants: {', '.join(names)})")
            params = {"sd_deg": check.sd_deg, "seed": check.seed}
            variants[names.index(target)] = VariantPlan("broken", "broken", params, "broken")
        plan = SetPlan(
            set_id=set_id, section_id=section_id, clip=spec.clip, source=source, cut=cut, n_frames=n_frames,
            fps=motion.fps, noise_model=spec.noise.model, noise_seed=spec.noise.seed,
            noise_params=self._noise_params(spec, motion, cut, path), priority=priority, variants=tuple(variants),
            attention_check=check is not None, noisy=noisy, has_truth=has_truth, load_options=options,
        )
        if self.collect and has_truth:  # build --check: every method on this set's clip, as the build runs it
            from processing.stimuli.variants import trial

            for i, problem in trial(plan, motion):
                self.errors.append(self.fail(f"{variant_path}[{where[i]}]", f"set {set_id}: {problem}"))
        return None if any(unloaded) else plan

    def _noisy(self, spec: SetSpec, path: str, motion: Motion, cut: tuple[str, int, int]) -> dict[str, Any]:
        from processing.stimuli.sources import align_noisy, cut_frames

        assert spec.noisy is not None and spec.clip is not None  # the caller checks
        file, noisy = self._clip(spec.noisy.source, f"{path}.noisy.source")
        shown = cut_frames(cut, motion.n_frames)
        if shown is None:
            raise self.fail(f"{path}.noisy", "real noise covers the clip's own frames: a set with it cannot tile the "
                            "clip beyond its length (use frames or a shorter duration_s)")
        try:
            _, how = align_noisy(spec.noisy.source, noisy, spec.clip, motion, spec.noisy.offset, *shown)
        except ValueError as exc:
            raise self.fail(f"{path}.noisy", str(exc)) from None
        return {"file": spec.noisy.source, "source": file, "offset": spec.noisy.offset, "fps": noisy.fps,
                "resampled": how}

    def _cut(self, spec: SetSpec, motion: Motion, path: str) -> tuple[str, int, int]:
        t, fps, clip = motion.n_frames, motion.fps, spec.clip
        length = f"{t} frames, {(t - 1) / fps:.2f} s at {fps:g} fps"
        if spec.frames is not None:
            start, stop = spec.frames
            if stop > t:
                raise self.fail(f"{path}.frames", f"[{start}, {stop}) is outside clip {clip!r} ({length})")
            return ("slice", start, stop)
        if spec.cycles is not None:
            if not motion.loop:
                raise self.fail(f"{path}.cycles", f"clip {clip!r} does not loop; use duration_s or frames")
            return ("tile", spec.cycles * (t - 1) + 1, 0)
        # The schema gives exactly one of frames, cycles and duration_s: here it is duration_s.
        n = int(round(cast(float, spec.duration_s) * fps)) + 1  # keyframes 0 .. duration_s inclusive
        if n <= t:
            return ("slice", 0, n)
        if not motion.loop:
            raise self.fail(f"{path}.duration_s", f"clip {clip!r} does not loop and is shorter ({length}) than "
                            f"{spec.duration_s:g} s")
        return ("tile", n, 0)

    def _noise_params(self, spec: SetSpec, motion: Motion, cut: tuple[str, int, int], path: str) -> dict[str, Any]:
        """The set's noise parameters; a preset's strengths calibrated on the set's frames, then its params."""
        if spec.noise.preset is None:
            return dict(spec.noise.params)
        from processing.noise_presets import preset_params
        from processing.stimuli.sources import cut_motion

        try:
            calibrated = preset_params(spec.noise.preset, spec.noise.model, cut_motion(cut, motion))
        except ValueError as exc:
            raise self.fail(f"{path}.noise.preset", str(exc)) from None
        return {**calibrated, **spec.noise.params}

    def _check_noise(self, spec: SetSpec, path: str) -> None:
        from processing.noise import NoiseParams

        unknown = sorted(set(spec.noise.params) - set(NoiseParams.__dataclass_fields__))
        if unknown:
            raise self.fail(f"{path}.noise.params", f"unknown noise parameter(s) {', '.join(unknown)} (known: "
                            f"{', '.join(sorted(NoiseParams.__dataclass_fields__))})")
        try:
            NoiseParams(**dict[str, Any](spec.noise.params)).validate()
        except (TypeError, ValueError) as exc:
            raise self.fail(f"{path}.noise.params", str(exc)) from None

