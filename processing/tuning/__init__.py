"""Parameter analysis (thesis 3.3.1) and the better mean-error search; see :mod:`processing.tuning.run`, and
:mod:`processing.tuning.results` for reading what a search found."""

from processing.tuning.results import FORMAT, STRATEGIES, WEIGHTS, load_result, tuned_params, weight_key
from processing.tuning.run import tune

__all__ = ["FORMAT", "STRATEGIES", "WEIGHTS", "load_result", "tune", "tuned_params", "weight_key"]
