"""The report's chapter-2 experiments, regenerated in simulation (``joistbt experiments``).

One module per experiment; each exposes ``NAME``, ``TITLE``, ``DEFAULT`` (in the
default set), ``unavailable() -> str | None`` (why it cannot run here, if so) and
``run(ctx: Context) -> Section``. This package only finds and runs them.
"""

from __future__ import annotations

import importlib
import sys
import time
import traceback
from collections.abc import Sequence
from types import ModuleType

from joistbt.errors import JoistbtError, did_you_mean
from joistbt.experiments.base import Context, Figure, Section, Table

__all__ = ["EXPERIMENTS", "Context", "Figure", "Section", "Table", "default_names", "load",
           "run_experiment", "run_experiments"]

# Page order: the report's order (Tables 2.2-2.6), then what it only claimed, then beyond it.
EXPERIMENTS: dict[str, str] = {
    "camera-view": "camera_view",
    "shadow": "shadow",
    "line-accuracy": "line_accuracy",
    "integrated": "integrated",
    "detectors": "detectors",
    "robustness": "robustness",
    "attics": "attic_study",
}


def load(name: str) -> ModuleType:
    """The module of experiment ``name``; an unknown name says which exist."""
    if name not in EXPERIMENTS:
        raise JoistbtError(f"unknown experiment '{name}'{did_you_mean(name, EXPERIMENTS)} "
                           f"(known: {', '.join(EXPERIMENTS)})")
    return importlib.import_module(f"{__name__}.{EXPERIMENTS[name]}")


def default_names() -> list[str]:
    """The experiments ``joistbt experiments`` runs when none is named."""
    return [n for n in EXPERIMENTS if getattr(load(n), "DEFAULT", True)]


def run_experiment(name: str, ctx: Context) -> Section:
    """Run one experiment; if it cannot run or fails, the section says why instead."""
    module = load(name)
    reason = module.unavailable()
    if reason:
        return Section(name=name, title=module.TITLE, method="", skipped=reason)
    start = time.monotonic()
    try:
        section = module.run(ctx)
    except Exception as exc:  # one broken experiment must not lose the others' results
        where = traceback.extract_tb(exc.__traceback__)[-1]
        print(f"joistbt experiments: {name} failed: {type(exc).__name__}: {exc} "
              f"({where.filename}:{where.lineno})", file=sys.stderr)
        return Section(name=name, title=module.TITLE, method="",
                       skipped=f"failed with {type(exc).__name__}: {exc}")
    section.seconds = time.monotonic() - start
    return section


def run_experiments(names: Sequence[str], ctx: Context) -> list[Section]:
    """Run the named experiments in page order."""
    for n in names:
        load(n)  # unknown names fail before any work starts
    ordered = [n for n in EXPERIMENTS if n in set(names)]
    return [run_experiment(n, ctx) for n in ordered]
