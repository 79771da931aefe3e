"""Experiment 5 (the report's claim): Edge Drawing against Hough, LSD and FastLineDetector.

The report says Hough and LSD "did not work as well as ED-line" and shows no
numbers. Here each detector replaces Edge Drawing inside the same
``JoistDetector`` (same grid, same fill, same 8-bit image, same duplicate
merge, height filter and closest-edge rule), on the same random grid maps,
so only the line finder differs. Each is given settings sensible for a 1 cm
height image; they are listed on the page.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from joistbt.experiments.base import Context, Figure, Section, Table, fmt
from joistbt.experiments.cases import Case, Score, score
from joistbt.experiments.parallel import TaskError
from joistbt.perception.elevation import grid_from_points
from joistbt.perception.finders import FastLines, HoughLines, LsdLines
from joistbt.perception.joist import DetectorConfig, JoistDetector

NAME = "detectors"
TITLE = "Experiment 5: Edge Drawing against Hough, LSD and FastLineDetector"
DEFAULT = True

# the table's name of each finder -> its name in LINE_FINDERS and the settings it runs with
DETECTORS: dict[str, tuple[str, str]] = {
    "Edge Drawing": ("edge_drawing",
                     "joistbt's defaults (gradient 20, anchor 0, sigma 1, min line 10 px, fit "
                     "error 1)"),
    "HoughLinesP": ("hough", HoughLines.settings),
    "LSD": ("lsd", LsdLines.settings),
    "FastLineDetector": ("fast_line_detector", FastLines.settings),
}


@dataclass(frozen=True)
class Trial:
    """One detector on one grid map: its score and times (s)."""

    detector: str
    score: Score
    line_time: float
    total_time: float


class _Timed:
    """Wraps a line finder to time its ``detect`` calls."""

    def __init__(self, inner: object) -> None:
        self.inner = inner
        self.seconds = 0.0

    @property
    def guard_trips(self) -> int:
        return self.inner.guard_trips  # type: ignore[attr-defined]

    def detect(self, image: np.ndarray) -> np.ndarray:
        t = time.perf_counter()
        out = self.inner.detect(image)  # type: ignore[attr-defined]
        self.seconds += time.perf_counter() - t
        return out


@lru_cache(maxsize=8)
def _detector(name: str, forward: float) -> JoistDetector:
    det = JoistDetector(DetectorConfig(forward=forward, line_finder=DETECTORS[name][0]))
    det.edges = _Timed(det.edges)
    return det


def evaluate(task: tuple[Case, float]) -> list[Trial]:
    """One case, one grid map, every detector on it; a worker's task."""
    cv2.setNumThreads(1)
    case, forward = task
    points = case.points()
    trials = []
    for name in DETECTORS:
        det = _detector(name, forward)
        grid = grid_from_points(points, det.spec)
        timed: _Timed = det.edges  # type: ignore[assignment]
        timed.seconds = 0.0
        t = time.perf_counter()
        result = det.analyse_grid(grid)
        total = time.perf_counter() - t
        trials.append(Trial(name, score(case, result), timed.seconds, total))
    return trials


def cases(n: int, seed: int, near: bool) -> list[Case]:
    """Random joists crossing the path: near (0.8-1.3 m, the default 1 m crop) or far
    (1.5-2.5 m, the 3 m crop), yaw -60..60 deg, heights 0.08-0.20, widths 0.04-0.06 m."""
    rng = np.random.default_rng([seed, 5, int(near)])
    lo, hi = (0.8, 1.3) if near else (1.5, 2.5)
    return [Case(ahead=float(rng.uniform(lo, hi)), yaw_deg=float(rng.uniform(-60.0, 60.0)),
                 height=float(rng.uniform(0.08, 0.20)), width=float(rng.uniform(0.04, 0.06)),
                 lateral=float(rng.uniform(-0.15, 0.15)), seed=int(rng.integers(1 << 30)))
            for _ in range(n)]


def unavailable() -> str | None:
    missing = [n for n, f in (("cv2.ximgproc.createEdgeDrawing",
                               getattr(getattr(cv2, "ximgproc", None), "createEdgeDrawing", None)),
                              ("cv2.ximgproc.createFastLineDetector",
                               getattr(getattr(cv2, "ximgproc", None), "createFastLineDetector",
                                       None)),
                              ("cv2.createLineSegmentDetector",
                               getattr(cv2, "createLineSegmentDetector", None))) if f is None]
    return f"this OpenCV lacks {', '.join(missing)}" if missing else None


def _p(values: list[float], q: float) -> float:
    v = [abs(x) for x in values if not math.isnan(x)]
    return float(np.percentile(v, q)) if v else math.nan


def _summarise(trials: list[Trial]) -> dict[str, float]:
    n = len(trials)
    m = [t.score for t in trials if t.score.matched]
    return {
        "n": float(n),
        "matched": len(m) / n if n else math.nan,
        "wrong": sum(t.score.detected and not t.score.matched for t in trials) / n if n else 0.0,
        "yaw_p50_deg": _p([s.yaw_err_deg for s in m], 50),
        "yaw_p90_deg": _p([s.yaw_err_deg for s in m], 90),
        "distance_p90_m": _p([s.distance_err for s in m], 90),
        "height_p90_m": _p([s.height_err for s in m], 90),
        "line_ms": float(np.median([t.line_time for t in trials])) * 1000.0 if n else math.nan,
        "total_ms": float(np.median([t.total_time for t in trials])) * 1000.0 if n else math.nan,
    }


def run(ctx: Context) -> Section:
    n = 10 if ctx.quick else 60
    sets = {"near (0.8-1.3 m, 1 m crop)": [(c, 1.0) for c in cases(n, ctx.seed, True)],
            "far (1.5-2.5 m, 3 m crop)": [(c, 3.0) for c in cases(n, ctx.seed, False)]}
    tables, headline, summaries = [], {}, {}
    errors = 0
    for label, tasks in sets.items():
        results = ctx.map(evaluate, tasks, label=f"detectors: {label.split(' ')[0]}")
        errors += sum(isinstance(r, TaskError) for r in results)
        ok = [r for r in results if not isinstance(r, TaskError)]
        rows = []
        for name in DETECTORS:
            s = _summarise([t for r in ok for t in r if t.detector == name])
            summaries[(label, name)] = s
            rows.append([name, fmt(s["matched"] * 100, 0, " %"), fmt(s["wrong"] * 100, 0, " %"),
                         fmt(s["yaw_p50_deg"], 2), fmt(s["yaw_p90_deg"], 2),
                         fmt(s["distance_p90_m"] * 100, 1), fmt(s["height_p90_m"] * 100, 1),
                         fmt(s["line_ms"], 2), fmt(s["total_ms"], 1)])
            key = name.lower().replace(" ", "_")
            which = label.split(" ")[0]
            headline[f"{which}_{key}_matched"] = s["matched"]
            headline[f"{which}_{key}_yaw_p90_deg"] = s["yaw_p90_deg"]
        tables.append(Table(
            f"Detectors on the same {len(ok)} grid maps, {label}",
            ["line finder", "joist found", "wrong line", "yaw err p50 (deg)",
             "yaw err p90 (deg)", "distance err p90 (cm)", "height err p90 (cm)",
             "line finding (ms, median)", "whole detector (ms, median)"], rows))
    tables.append(Table("Settings", ["line finder", "settings"],
                        [[name, settings] for name, (_, settings) in DETECTORS.items()],
                        note=f"{errors} scene(s) raised." if errors else ""))
    return Section(
        name=NAME, title=TITLE,
        method=("Random joists (yaw -60..60 deg, 0.08-0.20 m high, 0.04-0.06 m wide, up to "
                "0.15 m off the heading line) ray-cast through the L515 model with noise; one "
                "grid map per scene, and every line finder run on it inside the same "
                "detector. 'Joist found': an estimate within 10 deg and 0.10 m of the truth; "
                "'wrong line': an estimate that is not the joist. Times: medians per map in one "
                "worker process, all four detectors timed on the same maps side by side."),
        tables=tables, figures=[_plot(ctx, summaries, list(sets))],
        reading=_reading(summaries, list(sets)), headline=headline,
        verdict=_verdict(summaries, list(sets)))


def _reading(summaries: dict[tuple[str, str], dict[str, float]], sets: list[str]) -> list[str]:
    out = []
    for label in sets:
        best = max(DETECTORS, key=lambda n: (summaries[(label, n)]["matched"],
                                             -summaries[(label, n)]["yaw_p90_deg"]))
        ed = summaries[(label, "Edge Drawing")]
        parts = ", ".join(f"{n} {summaries[(label, n)]['matched'] * 100:.0f} %"
                          for n in DETECTORS)
        out.append(f"{label.capitalize()}: joists found by {parts}; the best here is {best}"
                   + ("." if best == "Edge Drawing" else
                      f" (Edge Drawing {ed['matched'] * 100:.0f} %)."))
    ed_all = [summaries[(lab, "Edge Drawing")] for lab in sets]
    rest = [summaries[(lab, n)] for lab in sets for n in DETECTORS if n != "Edge Drawing"]
    ed_best = all(e["matched"] >= max(r["matched"] for r in rest
                                      if r is not None) - 1e-9 for e in ed_all)
    out.append("So the report's claim that Edge Drawing does best "
               + ("holds on these maps" if ed_best else "does not hold everywhere on these maps")
               + ", given the same fill, image and height filter; the differences in yaw and "
               "distance among the detectors that find the joist are small, because the edge is "
               "placed by the cross-profile, not by the line finder's own end points.")
    return out


def _verdict(summaries: dict[tuple[str, str], dict[str, float]], sets: list[str]) -> str:
    parts = []
    for label in sets:
        found = {n: summaries[(label, n)]["matched"] for n in DETECTORS}
        top = max(found.values())
        best = [n for n, v in found.items() if v == top]
        where = label.split(" (")[0]
        if len(best) == len(found):
            parts.append(f"{where}: all four find {top * 100:.0f} %")
            continue
        text = f"{where}: {', '.join(best)} {top * 100:.0f} %"
        if "Edge Drawing" not in best:
            text += f", Edge Drawing {found['Edge Drawing'] * 100:.0f} %"
        parts.append(text)
    ed_best = all(summaries[(lab, "Edge Drawing")]["matched"]
                  >= max(summaries[(lab, n)]["matched"] for n in DETECTORS) for lab in sets)
    return ("the report's claim that Edge Drawing does best "
            + ("holds" if ed_best else "is not confirmed") + " on our grid maps (joists found: "
            + "; ".join(parts) + ").")


def _plot(ctx: Context, summaries: dict[tuple[str, str], dict[str, float]],
          sets: list[str]) -> Figure:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from joistbt.experiments.report import save_figure

    names = list(DETECTORS)
    x = np.arange(len(names))
    fig, axes = plt.subplots(1, 3, figsize=(9.0, 3.0))
    for k, label in enumerate(sets):
        off = (k - 0.5) * 0.38
        short = label.split(" (")[0]
        axes[0].bar(x + off, [summaries[(label, n)]["matched"] * 100 for n in names], 0.36,
                    label=short)
        axes[1].bar(x + off, [summaries[(label, n)]["yaw_p90_deg"] for n in names], 0.36)
        axes[2].bar(x + off, [summaries[(label, n)]["line_ms"] for n in names], 0.36)
    for ax, title in zip(axes, ("joist found (%)", "yaw error p90 (deg)",
                                "line finding (ms)"), strict=True):
        ax.set_xticks(x, [n.replace(" ", "\n") for n in names], fontsize=7)
        ax.set_title(title, fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].set_ylim(0, 105)
    axes[0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    return save_figure(fig, ctx, "detectors", "Line finders inside the same detector on the same "
                       "grid maps: share of joists found, yaw error and time.")
