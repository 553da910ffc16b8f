"""The thesis's hyperparameter search (3.4.4): a grid over ``seq_len`` and ``acc_weight``.

Each model is trained with early stopping and scored by MPJPE and acceleration error through forward kinematics
on the validation clips; the best model for each metric is kept (thesis tables 4.7 and 4.9 found seq_len 5 with
acc_weight 0.25 for MPJPE and 0.75 for AAE).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from processing.smoothing.lstm.config import ModelConfig
from processing.training.config import TrainConfig
from processing.training.epochs import EpochReport, TrainResult
from processing.training.train import train

__all__ = ["GridResult", "DEFAULT_SEQ_LENS", "DEFAULT_ACC_WEIGHTS", "search"]

# Small enough for 2 CPU cores (6 models, a few minutes each at most), holding the thesis's two winners.
DEFAULT_SEQ_LENS = (5, 10, 20)
DEFAULT_ACC_WEIGHTS = (0.25, 0.75)


@dataclass
class GridResult:
    """Every model of the grid, and the best one for each metric."""

    results: list[TrainResult]
    best_mpjpe: TrainResult
    best_aae: TrainResult

    def table(self) -> list[dict[str, float]]:
        return [{"seq_len": r.model.seq_len, "acc_weight": r.train.acc_weight,
                 "epochs": len(r.history), "mpjpe_left_pct": r.metrics["mpjpe_left_pct"],
                 "aae_left_pct": r.metrics["aae_left_pct"]} for r in self.results]


def search(model: ModelConfig, train_cfg: TrainConfig, seq_lens: Sequence[int] = DEFAULT_SEQ_LENS,
           acc_weights: Sequence[float] = DEFAULT_ACC_WEIGHTS,
           progress: Callable[[int, int, EpochReport], None] | None = None) -> GridResult:
    """Train ``model`` for every (seq_len, acc_weight) pair, everything else as given.

    Parameters
    ----------
    model, train_cfg : the configs the grid varies (normally the thesis's)
    seq_lens, acc_weights : the grid; each must be non-empty
    progress : called as ``progress(index, n_models, epoch_report)``

    Returns
    -------
    GridResult; ties go to the earlier model of the grid.
    """
    if not seq_lens or not acc_weights:
        raise ValueError("seq_lens and acc_weights must each hold at least one value")
    combos = [(s, a) for s in seq_lens for a in acc_weights]
    results = []
    for i, (seq_len, acc_weight) in enumerate(combos):
        m = ModelConfig.from_dict({**model.to_dict(), "seq_len": seq_len})
        t = train_cfg.replace(acc_weight=acc_weight)
        report = (lambda r, i=i: progress(i, len(combos), r)) if progress else None
        results.append(train(m, t, progress=report))
    best_mpjpe = min(results, key=lambda r: r.metrics["mpjpe_mm"])
    best_aae = min(results, key=lambda r: r.metrics["aae_mm"])
    return GridResult(results, best_mpjpe, best_aae)
