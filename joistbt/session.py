"""Alias of ``joistbt.runtime.session``, for code written against the earlier import path."""

from joistbt.runtime.session import (
    DEFAULT_BACKEND,
    DEFAULT_MISSION,
    DEFAULT_WORLD,
    DETECTOR_PARAMETERS,
    ResultNotWritten,
    RunResult,
    RunSettings,
    detector_config,
    run_mission,
)

__all__ = ["DEFAULT_BACKEND", "DEFAULT_MISSION", "DEFAULT_WORLD", "DETECTOR_PARAMETERS",
           "ResultNotWritten", "RunResult", "RunSettings", "detector_config", "run_mission"]
