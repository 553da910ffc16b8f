"""`jitterlab evaluate`: smoothing methods on noisy clips, in the thesis's table form (text, CSV, JSON, Markdown)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
from pathlib import Path
from typing import Any

from jitterlab.commands._smoothing_args import add_case_arguments, case_config, noise_params, resolve_cases

HELP = ("Evaluate smoothing methods on noisy clips: MPJPE and AAE per frame and as % of the noise, printed and "
        "written as CSV, JSON and Markdown; --results-md writes docs/results.md.")
DEFAULT_TUNE = "tune.json"  # the shipped tune result (processing/models/tune.json)
DEFAULT_SEEDS = [0, 1, 2, 3, 4]
RESULTS_SEEDS = 20  # --results-md with the default seeds uses 0 .. 19
DEFAULT_BENCH = "bench/bench_smoothing.json"
DEFAULT_SCALE = "bench/bench_scale.json"
# The benchmark figures the results document quotes: files of the checkout `make results` runs in.
REAL_MOCAP_ENV = "JITTERLAB_BANDAI"
REAL_MOCAP_TEST = "Bandai-Namco-Research-Motiondataset-1"  # the held-out test set: evaluated, never fitted on
REAL_MOCAP_SEEDS = list(range(10))
REAL_MOCAP_CONDITIONS = ("final", "preset 3dpw-spin")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_case_arguments(parser, clips="test", seeds=DEFAULT_SEEDS)
    parser.add_argument("--part", choices=["train", "validation", "test", "all"], default="test",
                        help="with --clips DIR (a dataset): which part of its split to evaluate (test)")
    parser.add_argument("--methods", nargs="+", default=None, metavar="SPEC",
                        help="variants to compare, e.g. savgol, 'savgol:window_length=0.5s,polyorder=3' or "
                             "'savgol:tune=0.75' (parameters from the tune result; default: the thesis's methods "
                             "and parameters, the tuned ones and the LSTM)")
    parser.add_argument("--tune", default=None, metavar="FILE",
                        help=f"tune result for the tuned rows (default: {DEFAULT_TUNE} if it exists)")
    parser.add_argument("--no-tune", action="store_true", help="no tuned rows")
    parser.add_argument("--models-dir", default=None, metavar="DIR",
                        help="where LSTM checkpoints (*.pt) are (default: the models jitterlab ships)")
    parser.add_argument("--no-lstm", action="store_true", help="no LSTM rows")
    parser.add_argument("--out", default="build/evaluate", metavar="DIR",
                        help="folder for evaluate.csv, evaluate.json and evaluate.md (default: build/evaluate)")
    parser.add_argument("--results-md", default=None, metavar="FILE",
                        help="also write the results document (docs/results.md): this evaluation with seeds "
                             f"0..{RESULTS_SEEDS - 1} (unless --seeds says otherwise) and every noise condition of "
                             "processing/evaluation/conditions.py")
    parser.add_argument("--bench-json", default=DEFAULT_BENCH, metavar="FILE",
                        help=f"benchmark figures for the results document's closing note ({DEFAULT_BENCH})")
    parser.add_argument("--real-mocap", default=os.environ.get(REAL_MOCAP_ENV), metavar="DIR",
                        help=f"with --results-md: the Bandai Namco dataset folder (default ${REAL_MOCAP_ENV}); its "
                             f"dataset-1 gives the results document's section 'real motion capture'")
    parser.add_argument("--scale-json", default=DEFAULT_SCALE, metavar="FILE",
                        help=f"bench/bench_scale.py's figures for the results document's speed section "
                             f"({DEFAULT_SCALE}, if it exists)")


def run(args: argparse.Namespace) -> int:
    from processing import evaluation as ev
    from processing.evaluation.engine import Engine, Progress
    from processing.evaluation.report import results_markdown
    from processing.evaluation.stream import CaseSet, NoiseSpec

    if args.results_md and args.methods:
        raise ValueError("--results-md writes the standard comparison; leave out --methods")
    if args.results_md and args.seeds == DEFAULT_SEEDS:
        args.seeds = list(range(RESULTS_SEEDS))
    clips, dataset = resolve_cases(args, args.clips, args.part)
    tune, tables_spec = _variants(args)
    unique = {v.key: v for vs in tables_spec.values() for v in vs}
    clips, short = _fitting(clips, list(unique.values()), args.tile_seconds)
    params = noise_params(args.noise_param)
    cases = CaseSet(tuple(clips), tuple(args.seeds), NoiseSpec.of(args.noise, params, args.tile_seconds))
    skipped: dict[str, str] = {}
    kept: list = []
    progress = Progress("evaluate", len(cases), enabled=not args.no_progress)
    try:
        with Engine(args.workers, args.scheduler) as engine:
            rows = ev.evaluate(cases, list(unique.values()), skipped=skipped, engine=engine, progress=progress,
                               keep=kept)
            undistorted = None
            extra: dict = {}
            real: dict = {"env": REAL_MOCAP_ENV, "dataset": REAL_MOCAP_TEST}
            if args.results_md:
                undistorted = _undistorted(args, cases, params, engine, progress)
                extra = _conditions(args, cases, tables_spec["mpjpe"], engine, progress)
                real = _real_mocap(args, tables_spec["mpjpe"], engine, progress)
    finally:
        progress.close()
    skipped, other_skeleton = _applicable(skipped)
    for label, reason in skipped.items():
        print(f"jitterlab evaluate: warning: {label} left out: {reason}", file=sys.stderr)
    tables = {name: ev.with_paired([rows[("noisy",)]] + [_relabelled(rows[v.key], v) for v in vs if v.key in rows])
              for name, vs in tables_spec.items()}

    config = case_config(args, clips, dataset)
    config["tune"] = None if tune is None else (args.tune or DEFAULT_TUNE)
    config["left_out"] = skipped
    config["left_out_clips"] = short
    config["other_skeleton"] = other_skeleton
    protocol = _protocol(args, cases)
    config["protocol"] = protocol
    for name, table in tables.items():
        print(f"\n{_title(name)}: {protocol}\n{ev.table_text(table)}")
    _write_tables(Path(args.out), config, tables, extra if args.results_md else None)

    if args.results_md:
        bench = _read_bench(Path(args.bench_json), {"ratio", "vectorised_fps", "loop_fps", "pipeline_fps"})
        scale = _read_bench(Path(args.scale_json), {"loop_sample", "sample_fitpack", "sample_spline", "scaling"})
        got = kept[0]
        n_seeds = len(cases.seeds)
        clip_info = [{"clip": c, "frames": int(got.frames[k * n_seeds]), "fps": float(got.fps[k * n_seeds])}
                     for k, c in enumerate(cases.clips)]
        path = Path(args.results_md)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(results_markdown(tables, config, tune, bench, clip_info, undistorted, extra,
                                         scale, real), encoding="utf-8")
        print(f"wrote {path}")
    return 0


def _fitting(clips: list[str], variants: list[Any], tile_seconds: float) -> tuple[list[str], dict[str, str]]:
    """The clips every variant can run on (a clip too short for a window is left out of every row, said here)."""
    from processing.evaluation import fitting_clips

    kept, short = fitting_clips(clips, variants, tile_seconds)
    for clip, reason in short.items():
        print(f"jitterlab evaluate: warning: clip {clip} left out (every row covers the same cases): {reason}",
              file=sys.stderr)
    if not kept:
        raise ValueError(f"no clip is long enough for every method ({len(short)} left out)")
    return kept, short


def _variants(args: argparse.Namespace) -> tuple[dict[str, Any] | None, dict[str, list[Any]]]:
    """The tune result (None with --no-tune) and the variants of each table: --methods, or the standard suite."""
    from processing import evaluation as ev
    from processing import resources
    from processing.tuning import load_result

    tune = None
    if not args.no_tune:
        tune = load_result(args.tune if args.tune is not None else resources.packaged(DEFAULT_TUNE))
    if args.methods:
        return tune, {"methods": [ev.from_tune(ev.parse_variant(s), tune) for s in args.methods]}
    shipped = [resources.packaged(n) for n in resources.packaged_names() if n.endswith(".pt")]
    ckpts = [] if args.no_lstm else ev.checkpoints(args.models_dir) if args.models_dir else shipped
    return tune, ev.suite(tune, ckpts)


def _write_tables(out: Path, config: dict[str, Any], tables: dict[str, Any], extra: dict[str, Any] | None) -> None:
    """evaluate.json (with the further conditions' rows when given), evaluate.csv and evaluate.md in ``out``."""
    from processing import evaluation as ev

    out.mkdir(parents=True, exist_ok=True)
    protocol = config["protocol"]
    doc: dict[str, Any] = {"format": "jitterlab-evaluate/1", "config": config,
                           "tables": {name: [r.to_dict() for r in table] for name, table in tables.items()}}
    if extra is not None:
        doc["conditions"] = {name: {"model": c["model"], "params": c["params"],
                                    "rows": [r.to_dict() for r in c["rows"]]} for name, c in extra.items()}
    (out / "evaluate.json").write_text(json.dumps(doc, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    (out / "evaluate.csv").write_text(ev.table_csv(tables), encoding="utf-8")
    md = "\n\n".join(f"## {_title(name)}\n\n{protocol}.\n\n{ev.table_markdown(t)}" for name, t in tables.items())
    (out / "evaluate.md").write_text(md + "\n", encoding="utf-8")
    print(f"\nwrote {out / 'evaluate.csv'}, {out / 'evaluate.json'}, {out / 'evaluate.md'}")


def _applicable(skipped: dict[str, str]) -> tuple[dict[str, str], list[str]]:
    """Failures to report, and the checkpoints of another skeleton (models/ holds one per skeleton), which do
    not apply to these clips and are no failure."""
    other = sorted(k for k, v in skipped.items() if "checkpoint was trained for skeleton" in v)
    return {k: v for k, v in skipped.items() if k not in other}, other


def _undistorted(args, cases, params, engine, progress):
    """The noise's pooled errors on the same cases without limb distortion (final model only), or None."""
    from processing import evaluation as ev
    from processing.evaluation.stream import CaseSet, NoiseSpec

    if args.noise != "final" or "distort_sd" in params:
        return None
    plain = CaseSet(cases.clips, cases.seeds, NoiseSpec.of(args.noise, {**params, "distort_sd": 0.0},
                                                          args.tile_seconds))
    progress.reset("noise without distortion", len(plain))
    got = ev.score_all(plain, [], engine, progress)
    return ev.pooled([ev.Score(float(m), float(a), int(t)) for (m, a), t in zip(got.noise, got.frames, strict=True)])


def _conditions(args, cases, variants, engine, progress) -> dict:
    """Every noise condition but the main one: the MPJPE-priority methods on the same clips and seeds."""
    from processing import evaluation as ev
    from processing.evaluation.conditions import conditions
    from processing.evaluation.stream import CaseSet, NoiseSpec

    main = (args.noise, noise_params(args.noise_param))
    out = {}
    for name, (model, params) in conditions().items():
        if (model, params) == main:
            continue
        cs = CaseSet(cases.clips, cases.seeds, NoiseSpec.of(model, params, args.tile_seconds))
        progress.reset(f"condition {name}", len(cs))
        skipped: dict[str, str] = {}
        rows = ev.evaluate(cs, variants, skipped=skipped, engine=engine, progress=progress)
        table = [rows[("noisy",)]] + [_relabelled(rows[v.key], v) for v in variants if v.key in rows]
        out[name] = {"model": model, "params": params, "rows": ev.with_paired(table),
                     "left_out": _applicable(skipped)[0]}
    return out


def _real_mocap(args, variants, engine, progress) -> dict:
    """The MPJPE-priority methods on every clip of Bandai Namco dataset-1 under ``--real-mocap``, raw (no tiling),
    seeds 0-9, in :data:`REAL_MOCAP_CONDITIONS`; without the folder, what the document needs to say how to get it."""
    from processing import evaluation as ev
    from processing.evaluation.conditions import conditions
    from processing.evaluation.stream import CaseSet, NoiseSpec

    out: dict = {"env": REAL_MOCAP_ENV, "dataset": REAL_MOCAP_TEST}
    if not args.real_mocap:
        return out
    root = Path(args.real_mocap)
    clips = sorted(str(f) for f in root.rglob("*.bvh") if REAL_MOCAP_TEST in f.parts)
    if not clips:
        raise ValueError(f"--real-mocap {root}: no BVH files under a folder {REAL_MOCAP_TEST}")
    clips, short = _fitting(clips, list(variants), 0.0)
    out.update(source=str(root), clips=len(clips), seeds=REAL_MOCAP_SEEDS, tables={}, left_out_clips=short)
    for name in REAL_MOCAP_CONDITIONS:
        model, params = conditions()[name]
        cs = CaseSet(tuple(clips), tuple(REAL_MOCAP_SEEDS), NoiseSpec.of(model, params, 0.0))
        progress.reset(f"real motion capture, {name}", len(cs))
        skipped: dict[str, str] = {}
        rows = ev.evaluate(cs, variants, skipped=skipped, engine=engine, progress=progress)
        table = [rows[("noisy",)]] + [_relabelled(rows[v.key], v) for v in variants if v.key in rows]
        out["tables"][name] = {"model": model, "params": params, "rows": ev.with_paired(table),
                               "left_out": _applicable(skipped)[0]}
    return out


def _relabelled(row, variant):
    # Two tables may show the same computed row under their own label (e.g. the thesis's AAE parameters).
    return dataclasses.replace(row, label=variant.label, group=variant.group)


def _protocol(args, cases) -> str:
    """The evaluation protocol in words, for every table's caption: noise, clips x seeds, raw or tiled."""
    shape = (f"{args.noise} noise, {len(cases.clips)} clips x {len(cases.seeds)} seeds, 95 % CI with noise seeds "
             "as draws and clips as strata")
    if args.tile_seconds == 0:
        return f"{shape}; protocol: raw (no clip tiled)"
    return (f"{shape}; protocol: tiled (looping clips shorter than {args.tile_seconds:g} s repeated to it with "
            "Motion.tile; clips that do not loop, such as every BVH and AMC file, raw)")


def _title(name: str) -> str:
    return {"mpjpe": "MPJPE priority (thesis tables 4.7/4.8)", "aae": "AAE priority (thesis tables 4.9/4.10)",
            "methods": "Methods"}.get(name, name)


def _read_bench(path: Path, needed: set[str]) -> dict | None:
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: unreadable benchmark result ({exc})") from None
    if not isinstance(data, dict) or not needed <= set(data):
        raise ValueError(f"{path}: benchmark result lacks {', '.join(sorted(needed - set(data or {})))}")
    return data
