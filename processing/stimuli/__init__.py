"""Perceptual-study stimuli: survey config -> skinned glTF characters -> a bundle the server publishes.

>>> from processing.stimuli import load_config, build_bundle
>>> plan = load_config("survey_configs/demo.yaml")  # doctest: +SKIP
>>> build_bundle(plan, "build/demo", progress=True)  # doctest: +SKIP
"""

from processing.stimuli.bundle import BuildResult, build_bundle, stimulus_id
from processing.stimuli.config import ConfigError, ConfigErrors, SurveyPlan, load_config, parse_config

__all__ = [
    "BuildResult", "ConfigError", "ConfigErrors", "SurveyPlan", "build_bundle", "load_config", "parse_config",
    "stimulus_id",
]
