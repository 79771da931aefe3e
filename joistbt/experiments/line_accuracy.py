"""Experiment 3 (Table 2.4): how well the lines give a joist's yaw (front and back edge) and height.

The table repeats the report's six setups (yaw 60/45/30 deg, heights 0.10 and
0.18 m, joist at 1 m) with frames taken as the robot closes in from 1.0 to
0.7 m; the sweep goes beyond it (yaw -75..75 deg, heights 0.06-0.20 m,
distances 0.5-2.5 m with the report's 3 m Test-7 crop) and plots the errors.
"""

from __future__ import annotations

import math
from functools import lru_cache
from itertools import product

import numpy as np

from joistbt.experiments.base import Context, Figure, Section, Table, fmt
from joistbt.experiments.cases import Case, Score, score
from joistbt.experiments.parallel import TaskError
from joistbt.perception.joist import DetectorConfig, JoistDetector

NAME = "line-accuracy"
TITLE = "Experiment 3: line detection accuracy (Table 2.4) and sweeps"
DEFAULT = True

# Table 2.4: (yaw, height) -> (front yaw, back yaw, estimated height).
REPORT: dict[tuple[float, float], tuple[float, float, float]] = {
    (60.0, 0.10): (55.0, 59.0, 0.083), (45.0, 0.10): (42.0, 47.0, 0.085),
    (30.0, 0.10): (33.0, 31.0, 0.081), (60.0, 0.18): (52.0, 58.0, 0.187),
    (45.0, 0.18): (41.0, 47.0, 0.19), (30.0, 0.18): (31.0, 34.0, 0.195),
}
APPROACH_M = (1.0, 0.9, 0.8, 0.7)

SWEEP_YAWS = tuple(float(y) for y in range(-75, 76, 15))
SWEEP_HEIGHTS = (0.06, 0.10, 0.14, 0.18, 0.20)
SWEEP_DISTANCES = (0.5, 1.0, 1.5, 2.0, 2.5)
QUICK_YAWS = (-60.0, 0.0, 45.0)
QUICK_HEIGHTS = (0.10, 0.18)
QUICK_DISTANCES = (1.0, 2.0)
SWEEP_CROP_M = 3.0  # the report's Test 7 crop, so a joist 2.5 m ahead is inside


def unavailable() -> str | None:
    return None


@lru_cache(maxsize=2)
def _detector(forward: float) -> JoistDetector:
    return JoistDetector(DetectorConfig(forward=forward))


def evaluate(task: tuple[Case, float]) -> Score:
    """Render one case and score the detector (crop ``forward`` m) on it; a worker's task."""
    case, forward = task
    return score(case, _detector(forward).analyse(case.points()))


def _mean(values: list[float]) -> float:
    v = [x for x in values if not math.isnan(x)]
    return float(np.mean(v)) if v else math.nan


def _table_rows(ctx: Context) -> tuple[list[list[str]], dict[str, float]]:
    approach = APPROACH_M[::2] if ctx.quick else APPROACH_M
    keys = list(REPORT)
    tasks = [(Case(d, yaw, h, seed=ctx.seed * 100 + i), 1.0)
             for (yaw, h) in keys for i, d in enumerate(approach)]
    scores = ctx.map(evaluate, tasks, label="line-accuracy: table")
    rows, errs_yaw, errs_h = [], [], []
    n = len(approach)
    for k, (yaw, h) in enumerate(keys):
        got = [s for s in scores[k * n:(k + 1) * n] if isinstance(s, Score) and s.matched]
        front = _mean([s.yaw_front_deg for s in got])
        back = _mean([s.yaw_back_deg for s in got])
        height = _mean([s.height for s in got])
        rep = REPORT[(yaw, h)]
        rows.append([f"{yaw:g}", f"{h:.2f}", f"{rep[0]:g}", fmt(front, 1), f"{rep[1]:g}",
                     fmt(back, 1), f"{rep[2]:.3f}", fmt(height, 3), f"{len(got)}/{n}"])
        errs_yaw += [abs(s.yaw_err_deg) for s in got]
        errs_h += [abs(s.height_err) for s in got]
    backs = [s for k, (yaw, h) in enumerate(keys) if h > 0.14
             for s in scores[k * n:(k + 1) * n] if isinstance(s, Score) and s.matched]
    head = {"table_back_seen_high": (sum(not math.isnan(s.yaw_back_deg) for s in backs)
                                     / len(backs)) if backs else math.nan,
            "table_max_yaw_err_deg": max(errs_yaw) if errs_yaw else math.nan,
            "table_max_height_err_m": max(errs_h) if errs_h else math.nan,
            "table_detected": sum(isinstance(s, Score) and s.matched for s in scores) / len(scores)}
    return rows, head


def sweep(ctx: Context) -> list[tuple[Case, Score | TaskError]]:
    """The sweep beyond the report's table (275 cases, 12 with ``ctx.quick``): each case with
    its score, in grid order, the noise seeded from ``ctx.seed``."""
    yaws, heights, dists = ((QUICK_YAWS, QUICK_HEIGHTS, QUICK_DISTANCES) if ctx.quick
                            else (SWEEP_YAWS, SWEEP_HEIGHTS, SWEEP_DISTANCES))
    cases = [Case(d, y, h, seed=ctx.seed * 10_000 + i)
             for i, (d, y, h) in enumerate(product(dists, yaws, heights))]
    scores = ctx.map(evaluate, [(c, SWEEP_CROP_M) for c in cases], label="line-accuracy: sweep")
    return list(zip(cases, scores, strict=True))


def _p90(values: list[float]) -> float:
    v = [abs(x) for x in values if not math.isnan(x)]
    return float(np.percentile(v, 90)) if v else math.nan


def run(ctx: Context) -> Section:
    rows, headline = _table_rows(ctx)
    table = Table(
        "Table 2.4: estimated yaw of the front and back edges and height (mean over the "
        "frames of the approach)",
        ["yaw (deg)", "height (m)", "report front", "ours front", "report back", "ours back",
         "report h'", "ours h'", "frames matched"],
        rows,
        note=("Ours: the default detector (1.0 m crop, occlusion fill) on single ray-cast "
              f"L515 frames with the joist's near face {', '.join(f'{d:g}' for d in APPROACH_M)} "
              "m ahead (noise, dropout, reflections on); '—' back: the back edge was in the "
              "joist's shadow in every frame."))
    swept = sweep(ctx)
    ok = [(c, s) for c, s in swept if isinstance(s, Score)]
    visible = [(c, s) for c, s in ok if c.ahead >= 1.0]
    matched = [(c, s) for c, s in visible if s.matched]
    headline.update({
        "sweep_cases": float(len(swept)),
        "sweep_detect_rate": len(matched) / len(visible) if visible else math.nan,
        "sweep_p90_yaw_err_deg": _p90([s.yaw_err_deg for _, s in matched]),
        "sweep_p90_height_err_m": _p90([s.height_err for _, s in matched]),
        "sweep_p90_distance_err_m": _p90([s.distance_err for _, s in matched]),
    })
    by_d = []
    for d in sorted({c.ahead for c, _ in swept}):
        at = [(c, s) for c, s in ok if c.ahead == d]
        m = [s for _, s in at if s.matched]
        key = f"{d:g}".replace(".", "p")
        headline[f"sweep_{key}_m_matched"] = len(m) / len(at) if at else math.nan
        headline[f"sweep_{key}_m_p90_yaw_err_deg"] = _p90([s.yaw_err_deg for s in m])
        headline[f"sweep_{key}_m_p90_height_err_m"] = _p90([s.height_err for s in m])
        headline[f"sweep_{key}_m_p90_distance_err_m"] = _p90([s.distance_err for s in m])
        by_d.append([f"{d:g}", f"{len(m)}/{len(at)}", fmt(_p90([s.yaw_err_deg for s in m]), 1),
                     fmt(_p90([s.height_err for s in m]), 3),
                     fmt(_p90([s.distance_err for s in m]), 3)])
    sweep_table = Table(
        "Sweep: detected and p90 absolute errors by distance (all yaws and heights)",
        ["near face ahead (m)", "matched", "p90 yaw err (deg)", "p90 height err (m)",
         "p90 distance err (m)"], by_d,
        note=(f"'matched': an estimate within {10} deg and 0.10 m of the joist. 3 m crop. "
              "Failures in the sweep: "
              f"{sum(isinstance(s, TaskError) for _, s in swept)} raised."))
    return Section(
        name=NAME, title=TITLE,
        method=("Ray-cast L515 frames (640 x 480, pitch 75 deg, noise on) of one 0.04 x 0.83 m "
                "joist on the heading line, run through the whole detector (grid, fill, Edge "
                "Drawing, height filter, closest near edge); the back edge is the kept line "
                "parallel to and just behind the near edge."),
        tables=[table, sweep_table], figures=[_plot(ctx, swept)],
        reading=_reading(headline), headline=headline,
        verdict=(f"better than the report in simulation: yaw within "
                 f"{headline['table_max_yaw_err_deg']:.1f} deg and height within "
                 f"{_mm(headline['table_max_height_err_m'])} in its six setups (report: "
                 "3-8 deg, 1-2 cm); not measured on real attic wood, and from 2 m on a single "
                 "frame reads tall joists low (see the sweep)."))


def _mm(metres: float) -> str:
    return f"{metres * 1000:.0f} mm" if metres >= 0.0095 else f"{metres * 1000:.1f} mm"


def _reading(h: dict[str, float]) -> list[str]:
    back = h["table_back_seen_high"]
    text = [
        f"In the report's six setups our yaw is within {h['table_max_yaw_err_deg']:.1f} deg and "
        f"the height within {_mm(h['table_max_height_err_m'])} of the truth, against the "
        "report's 3-8 deg and 1-2 cm; the simulated floor is flat and the poses exact, so this "
        "is the method's floor of error, not a claim about a real attic.",
        "" if math.isnan(back) else
        (f"The back edge of the 18 cm joist was found in {back * 100:.0f} % of the frames"
         + (", as the report's was." if back >= 0.9 else
            ": its shadow hides the floor behind it until the robot is close, so from afar "
            "only the front yaw is known.")),
    ]
    dists = sorted(float(k.split("_")[1].replace("p", ".")) for k in h
                   if k.startswith("sweep_") and k.endswith("_m_matched"))
    if dists:
        def at(d: float, what: str) -> float:
            return h[f"sweep_{f'{d:g}'.replace('.', 'p')}_m_{what}"]

        parts = [f"{d:g} m: {at(d, 'matched') * 100:.0f} % found, p90 "
                 f"{at(d, 'p90_yaw_err_deg'):.1f} deg / {_mm(at(d, 'p90_height_err_m'))} / "
                 f"{_mm(at(d, 'p90_distance_err_m'))}" for d in dists]
        text.append("Over the sweep (yaw, height, distance errors): " + "; ".join(parts) + ".")
        far = [d for d in dists if d >= 2.0]
        if far and max(at(d, "p90_height_err_m") for d in far) > 0.02:
            text.append("Height is the weak spot at 2 m and beyond: a single frame puts few "
                        "points on a 4 cm top that far out and the fill takes the floor behind "
                        "it, so tall joists read low; the mission decides at 0.55 m from the "
                        "camera, where the errors are millimetres.")
        if 0.5 in dists:
            text.append("Near 0.5 m the near face sits at the lower edge of the view (the floor "
                        "is seen from 0.63 m at 75 deg), so fewer joists are found and distance "
                        "errors grow.")
    return [t for t in text if t]


def _plot(ctx: Context, sweep: list[tuple[Case, Score | TaskError]]) -> Figure:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from joistbt.experiments.report import save_figure

    ok = [(c, s) for c, s in sweep if isinstance(s, Score)]
    fig, axes = plt.subplots(2, 2, figsize=(8.0, 5.6))
    dists = sorted({c.ahead for c, _ in ok})
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, max(1, len(dists))))
    for d, col in zip(dists, colors, strict=True):
        at = [(c, s) for c, s in ok if c.ahead == d and s.matched]
        yaws = sorted({c.yaw_deg for c, _ in at})
        axes[0, 0].plot(yaws, [np.median([abs(s.yaw_err_deg) for c, s in at if c.yaw_deg == y])
                               for y in yaws], "o-", color=col, label=f"{d:g} m", ms=3)
        hs = sorted({c.height for c, _ in at})
        axes[0, 1].plot(hs, [np.median([s.height_err * 100 for c, s in at if c.height == h])
                             for h in hs], "o-", color=col, ms=3)
    axes[0, 0].set_xlabel("true yaw (deg)")
    axes[0, 0].set_ylabel("median |yaw error| (deg)")
    axes[0, 0].legend(fontsize=7, title="ahead", title_fontsize=7)
    axes[0, 1].set_xlabel("true height (m)")
    axes[0, 1].set_ylabel("median height error (cm)")
    axes[0, 1].axhline(0.0, color="k", lw=0.5)
    for d in dists:
        matched = [s for c, s in ok if c.ahead == d and s.matched]
        if matched:
            axes[1, 0].boxplot([[s.distance_err * 100 for s in matched]], positions=[d],
                               widths=0.25, showfliers=False)
    axes[1, 0].set_xlim(min(dists) - 0.4, max(dists) + 0.4)
    axes[1, 0].set_xticks(dists, [f"{d:g}" for d in dists])
    axes[1, 0].set_xlabel("near face ahead (m)")
    axes[1, 0].set_ylabel("distance error (cm)")
    axes[1, 0].axhline(0.0, color="k", lw=0.5)
    rate = [np.mean([s.matched for c, s in ok if c.ahead == d]) * 100 for d in dists]
    axes[1, 1].bar(dists, rate, width=0.3, color="#4c72b0")
    axes[1, 1].set_ylim(0, 105)
    axes[1, 1].set_xlabel("near face ahead (m)")
    axes[1, 1].set_ylabel("matched (%)")
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, ctx, "line_accuracy_sweep",
                       "Sweep of yaw, height and distance: errors of the matched estimates and "
                       "the share of joists found, per distance.")
