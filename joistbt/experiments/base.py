"""What an experiment gets (``Context``) and what it gives back (``Section``: tables, figures,
headline numbers and a short reading), so the report writer and the tests need know nothing
of how each experiment works."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from joistbt.experiments.parallel import run_tasks

IMG_SUBDIR = Path("img") / "results"  # beside the page, results.md


@dataclass(frozen=True)
class Context:
    """Where to write, how big a study to run, and where it runs: ``workers`` local
    processes, or the Ray cluster at ``ray_address`` when one is given."""

    out_dir: Path
    quick: bool = False
    workers: int = 1
    ray_address: str | None = None
    seed: int = 0
    progress: bool = True
    worlds: int | None = None  # size of the robustness study; None = its default
    run_cache: Path | None = None  # finished mission runs to reuse (experiments.run_cache)

    @property
    def img_dir(self) -> Path:
        return self.out_dir / IMG_SUBDIR

    def map(self, fn: Callable[[Any], Any], tasks: Sequence[Any], label: str) -> list[Any]:
        """``[fn(t) for t in tasks]`` where this context says (``run_tasks``): every
        experiment's sweep goes through here, so ``--ray-address`` reaches all of them."""
        return run_tasks(fn, tasks, workers=self.workers, label=label,
                         ray_address=self.ray_address, progress=self.progress)

    def figure_path(self, name: str) -> Path:
        """Where the figure ``name`` (without extension) is written; the folder is created."""
        self.img_dir.mkdir(parents=True, exist_ok=True)
        return self.img_dir / f"{name}.png"


@dataclass
class Table:
    """A table for the page; cells are already formatted strings."""

    title: str
    columns: list[str]
    rows: list[list[str]] = field(default_factory=list)
    note: str = ""


@dataclass(frozen=True)
class Figure:
    """A PNG written under ``Context.img_dir``; ``path`` is relative to the page."""

    path: str
    caption: str


@dataclass
class Section:
    """One experiment's results.

    ``headline`` holds the few numbers the ``--quick`` tests assert (SI units,
    degrees only where the key ends in ``_deg``); ``reading`` is the honest
    paragraph the page prints under the tables.
    """

    name: str
    title: str
    method: str
    tables: list[Table] = field(default_factory=list)
    figures: list[Figure] = field(default_factory=list)
    reading: list[str] = field(default_factory=list)
    headline: dict[str, float] = field(default_factory=dict)
    seconds: float = 0.0
    skipped: str = ""
    verdict: str = ""  # one line for the page's summary: where we beat the report, where not


def fmt(value: float | None, digits: int = 2, unit: str = "") -> str:
    """A table cell: fixed digits, an em dash for a missing or NaN value."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "—"
    return f"{value:.{digits}f}{unit}"
