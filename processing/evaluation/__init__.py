"""Evaluation of smoothing methods on noisy clips (``jitterlab evaluate``): cases, variants, tables, report."""

from processing.evaluation.cases import DEFAULT_TILE_SECONDS, Case, Score, make_cases, pooled, prepare_clip
from processing.evaluation.run import (
    Row,
    evaluate,
    score_all,
    table_csv,
    table_markdown,
    table_text,
    with_paired,
)
from processing.evaluation.variants import (
    PRIORITY_WEIGHTS,
    Variant,
    checkpoints,
    fitting_clips,
    from_tune,
    parse_variant,
    suite,
)

__all__ = [
    "DEFAULT_TILE_SECONDS", "PRIORITY_WEIGHTS", "Case", "Row", "Score", "Variant", "checkpoints", "evaluate",
    "fitting_clips",
    "from_tune", "make_cases", "parse_variant", "pooled", "prepare_clip", "score_all", "suite", "table_csv",
    "table_markdown", "table_text", "with_paired",
]
