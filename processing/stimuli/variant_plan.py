"""The variants of a set, resolved: methods with their concrete parameters, files checked against the clip.

:class:`VariantResolver` handles the ``variants`` lists for the config resolver (:mod:`processing.stimuli.config`),
which hands it how to report a mistake (``fail``), the config's folder and how to load a clip.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from processing import resources
from processing.motion import Motion
from processing.stimuli.plan import VariantPlan
from processing.stimuli.schema import SPECIAL_METHODS, VariantSpec
from processing.stimuli.yamlfile import ConfigError

__all__ = ["VariantResolver", "check_unique"]

Fail = Callable[[str, str], ConfigError]
LoadClip = Callable[[str, str], tuple[str, Motion]]


def check_unique(values: list[str], path: str, what: str, fail: Fail) -> None:
    """A ConfigError (from ``fail``) at the second of two equal ``values``."""
    for i, v in enumerate(values):
        if v in values[:i]:
            raise fail(f"{path}[{i}]", f"{what} {v!r} is used twice (also {path}[{values.index(v)}])")


class VariantResolver:
    """Checks and resolves variant lists; ``fail(path, problem)`` makes the ConfigError to raise, ``clip(name,
    path)`` loads a clip (``(source, motion)``) as the config resolver does, relative paths from ``base_dir``."""

    def __init__(self, fail: Fail, base_dir: Path, clip: LoadClip) -> None:
        self.fail, self.base_dir, self._clip = fail, base_dir, clip
        self._tune_results: dict[str, dict] = {}
        # variants (by list path and name) whose method could not be loaded: said once, where the list is
        self.failed: set[tuple[str, str]] = set()

    def source(self, v: VariantSpec, path: str, clip: str, motion: Motion, cut: tuple[str, int, int],
               n_frames: int) -> VariantPlan:
        from processing.stimuli.sources import source_frames

        assert v.source is not None  # the caller checks
        file, output = self._clip(v.source, f"{path}.source")
        try:
            start, stop = source_frames(v.source, output, clip, motion, cut, n_frames, v.frames)
        except ValueError as exc:
            raise self.fail(f"{path}.source", str(exc)) from None
        return VariantPlan(v.name, "precomputed", {"file": v.source, "frames": [start, stop]}, "source", source=file)

    def check_list(self, variants: list[VariantSpec], path: str,
                   note: Callable[[ConfigError], None] | None = None) -> None:
        """Names unique, methods known or loadable; with ``note`` (build --check), a variant whose method does
        not load is noted and the next one checked."""
        from processing.smoothing import get, names

        if not variants:
            raise self.fail(path, "at least one variant is needed")
        check_unique([v.name for v in variants], path, "variant name", self.fail)
        known = set(names()) | set(SPECIAL_METHODS)
        for i, v in enumerate(variants):
            if v.name == "broken" or v.method_name == "broken":
                raise self.fail(f"{path}[{i}]", "'broken' is reserved for the attention check's variant")
            if v.source is not None:
                continue  # a file: checked against each set's clip
            key = "method" if v.method else "name"
            if v.method_name not in SPECIAL_METHODS and (v.method_name not in known or ":" in v.method_name):
                try:
                    get(v.method_name)  # a plugin: loaded now, so that a broken one fails here, not mid-build
                except ValueError as exc:
                    problem = str(exc) if ":" in v.method_name or v.method_name in known else (
                        f"unknown method {v.method_name!r} (known: {', '.join(sorted(known))})")
                    self.failed.add((path, v.name))
                    if note is None:
                        raise self.fail(f"{path}[{i}].{key}", problem) from None
                    note(self.fail(f"{path}[{i}].{key}", problem))
                    continue
            if v.method_name in SPECIAL_METHODS and (v.params or v.by_priority or v.tune):
                raise self.fail(f"{path}[{i}]", f"{v.method_name} takes no params, by_priority or tune")

    def variant(self, v: VariantSpec, path: str, priority: str | None, n_frames: int, fps: float) -> VariantPlan:
        from processing.smoothing import get, resolve
        from processing.smoothing.apply import switch

        if v.method_name in SPECIAL_METHODS:
            return VariantPlan(v.name, v.method_name, {}, v.method_name)
        if priority is None and (v.by_priority or (v.tune is not None and isinstance(v.tune.weight, dict))):
            key = "by_priority" if v.by_priority else "tune.weight"
            raise self.fail(f"{path}.{key}", "the set has no priority (priority_rule: none and no priority: "
                            "given): give params, or one tune weight, or the set's priority")
        params: dict[str, Any] = {}
        if v.tune is not None:
            by_priority = {} if isinstance(v.tune.weight, float) else {str(k): w for k, w in v.tune.weight.items()}
            weight = v.tune.weight if isinstance(v.tune.weight, float) else by_priority.get(priority or "")
            if weight is None:
                raise self.fail(f"{path}.tune.weight", f"no weight for priority {priority!r}")
            from processing.tuning.results import load_result, tuned_params

            try:
                file = resources.resolve(v.tune.file, self.base_dir)
                result = self._tune_results.get(v.tune.file) or load_result(file)
                self._tune_results[v.tune.file] = result
                params.update(tuned_params(result, v.method_name, weight, v.tune.strategy))
            except ValueError as exc:
                raise self.fail(f"{path}.tune", str(exc)) from None
        params.update(v.params)
        params.update({str(k): p for k, p in v.by_priority.items()}.get(priority or "", {}))
        fill = params.pop("fill_holds", False)  # smooth()'s own switch, not the method's
        try:
            resolved = resolve(v.method_name, params, n_frames=n_frames, fps=fps)
            if switch("fill_holds", fill):
                resolved["fill_holds"] = True
        except ValueError as exc:
            raise self.fail(path, str(exc)) from None
        written: dict[str, str] = {}
        for spec in get(v.method_name).params:
            # Checked now, not halfway through a build.
            value = resolved[spec.name]
            if spec.unit == "path" and value != "auto":
                found = resources.resolve(value, self.base_dir)
                if not found.is_file():
                    raise self.fail(path, f"{v.method_name}: {spec.name} {value!r} is not a file (a path is taken "
                                    f"relative to the config's folder, {self.base_dir}; shipped models: "
                                    f"{', '.join(n for n in resources.packaged_names() if n.endswith('.onnx'))})")
                written[spec.name] = str(value)
                resolved[spec.name] = str(value) if resources.is_packaged(value) else str(found.resolve())
        return VariantPlan(v.name, v.method_name, resolved, "method", written=written)

    def no_duplicates(self, variants: list[VariantPlan], path: str) -> None:
        seen: list[tuple[str, str]] = []
        for i, v in enumerate(variants):
            key = (v.method, repr(sorted(v.params.items())))
            if key in seen:
                j = seen.index(key)
                raise self.fail(f"{path}[{i}]", f"variant {v.name!r} is a duplicate of {variants[j].name!r} "
                                f"({path}[{j}]): same method {v.method!r} with the same parameters")
            seen.append(key)
