"""Parameter analysis (thesis 3.3.1) and the better mean-error search; see :mod:`processing.tuning.run`."""

from processing.tuning.run import FORMAT, STRATEGIES, WEIGHTS, load_result, tune, tuned_params, weight_key

__all__ = ["FORMAT", "STRATEGIES", "WEIGHTS", "load_result", "tune", "tuned_params", "weight_key"]
