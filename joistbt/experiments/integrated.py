"""Experiment 4 (Tables 2.5 and 2.6): the seven integrated tests and the Test-7 distance series.

Each of the report's seven setups (built-in worlds ``paper-test-1`` .. ``-7``)
runs the report's mission in the physics simulation; the table gives what
the robot did against what it should do and what the report saw. Test 7
(3 m crop) gives the series of estimated against true distance as the robot
closes in, with the odometry compensation (the estimate moved from its
capture pose to the present) and without it (the distance at capture), once
at the world's 0.35 s perception delay and once at the report's 1.85 s.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from joistbt.experiments import missions
from joistbt.experiments.base import Context, Section, Table, fmt
from joistbt.experiments.parallel import TaskError, run_tasks

NAME = "integrated"
TITLE = "Experiment 4: the integrated tests (Table 2.5) and the Test-7 distance series (Table 2.6)"
DEFAULT = True

REPORT_LATENCY_S = 1.85  # cloud 0.2 + grid map 1.5-2 + lines 0.15 s (the report's section 2.4)
# Table 2.5 and what the report's robot did and estimated in each test (its section 2.5.4).
SETUPS: dict[int, tuple[str, str, str]] = {
    1: ("1 m, 0 deg, 10 cm", "climb", "climbed; detected at 0.65 m"),
    2: ("1.5 m, 0 deg, 10 cm", "climb", "climbed; detected at 0.95, 0.56, 0.35 m"),
    3: ("1 m, 0 deg, 18 cm", "sidestep", "sidestepped; detected at 0.68 m, height 0.15 m"),
    4: ("1 m, 45 deg, 10 cm", "climb", "climbed; 0.5 m, yaw 41.5 deg"),
    5: ("1 m, 60 deg, 10 cm", "climb", "climbed; 0.59 m / 41.5 deg, then 0.53 m / 58.9 deg"),
    6: ("1 m, 75 deg, 10 cm", "climb", "climbed; 0.66 m / 73.9 deg, then 0.46 m / 72.5 deg"),
    7: ("2.7 m, 0 deg, 18 cm", "sidestep", "moved left after 1.8 m; six distance readings"),
}
# Table 2.6: (estimated, ground truth) distance (m).
REPORT_SERIES = ((2.46, 2.3), (2.17, 2.02), (1.81, 1.83), (1.54, 1.61), (1.33, 1.27), (0.97, 0.94))
EXPECTED_OUTCOME = {"climb": "climbed", "sidestep": "sidestepped"}
TEST7_DETECTOR = {"forward": 3.0}  # the report's Test 7 crop


def unavailable() -> str | None:
    return missions.unavailable()


def _tasks(ctx: Context) -> list[dict[str, Any]]:
    from joistbt.world import load_world

    tests = (1, 7) if ctx.quick else tuple(SETUPS)
    tasks: list[dict[str, Any]] = []
    for n in tests:
        tasks.append({"label": f"test-{n}", "world": f"paper-test-{n}", "seed": ctx.seed,
                      "detector": TEST7_DETECTOR if n == 7 else {}})
    if not ctx.quick:
        slow = dataclasses.replace(load_world("paper-test-7"), latency_s=REPORT_LATENCY_S,
                                   name=f"paper-test-7 (latency {REPORT_LATENCY_S} s)")
        tasks.append({"label": "test-7-slow", "world": slow, "seed": ctx.seed,
                      "detector": TEST7_DETECTOR})
    return tasks


def judge(result: dict[str, Any], expected: str) -> tuple[bool, str]:
    """Whether a run did what the setup asks, and if not, why (ground truth decides)."""
    want = EXPECTED_OUTCOME[expected]
    if result.get("fell"):
        return False, "fell"
    if result.get("status") != "SUCCESS":
        return False, f"{result.get('status')}: {result.get('reason') or 'no reason given'}"
    if result.get("outcome") != want:
        return False, f"{result.get('outcome')} instead of {want}"
    joists = result.get("joists") or []
    crossed = bool(joists) and all(j["crossed"] for j in joists)
    if want == "climbed" and not crossed:
        return False, "said climbed but the simulator has it short of the far face"
    if want == "sidestepped" and crossed:
        return False, "crossed a joist it should not climb"
    if any(j["touched_by_body"] for j in joists):
        return True, "body touched the joist"
    return True, ""


def _first(est: list[dict[str, Any]]) -> str:
    return f"{est[0]['distance']:.2f} m" if est else "—"


def _near(est: list[dict[str, Any]], key: str, within: float = 1.0) -> float:
    """Median of ``key`` over the estimates within ``within`` m (the decision region)."""
    vals = [e[key] for e in est if e.get(key) is not None and e["distance"] <= within]
    return float(np.median(vals)) if vals else math.nan


def series(result: dict[str, Any]) -> list[tuple[float, float, float]]:
    """(true, compensated, at-capture) distance per estimate that has a ground truth."""
    out = []
    for e in result.get("estimates") or []:
        truth = e.get("truth") or {}
        if "distance" in truth and e.get("distance") is not None:
            out.append((truth["distance"], e["distance"], e["distance_at_capture"]))
    return out


def run(ctx: Context) -> Section:
    tasks = _tasks(ctx)
    results = run_tasks(missions.run_world, tasks, workers=ctx.workers,
                        label="integrated: missions", progress=ctx.progress)
    by_label = dict(zip([t["label"] for t in tasks], results, strict=True))
    rows, passed, ran = [], 0, 0
    for n, (setup, expected, report) in SETUPS.items():
        r = by_label.get(f"test-{n}")
        if r is None:
            continue
        ran += 1
        if isinstance(r, TaskError):
            rows.append([str(n), setup, expected, report, "error", "—", "—", "—", "—", "—",
                         f"no ({r})"])
            continue
        ok, why = judge(r, expected)
        passed += ok
        est = r.get("estimates") or []
        crossed = all(j["crossed"] for j in r.get("joists") or []) if r.get("joists") else False
        rows.append([str(n), setup, expected, report, f"{r['outcome']}", _first(est),
                     fmt(_near(est, "yaw_deg"), 1), fmt(_near(est, "height"), 3),
                     "yes" if crossed else "no",
                     f"{r['sim_time_s']:.0f} / {r['wall_time_s']:.0f}",
                     "yes" + (f" ({why})" if why else "") if ok else f"no ({why})"])
    t25 = Table(
        "Table 2.5: the seven tests, the report's robot and ours",
        ["test", "setup (distance, yaw, height)", "should", "report", "ours: outcome",
         "first estimate", "yaw near (deg)", "height near (m)", "crossed (truth)",
         "sim / wall (s)", "as expected"], rows,
        note=("Ours: perpendicular distances from base_footprint to the near face's line (the "
              "report's from the camera, 0.25 m further ahead; for an oriented joist this is the "
              "distance ahead times cos(yaw)); 'near': median over the estimates within 1 m; "
              "'crossed': the simulator's ground truth (body centre and all six feet beyond "
              "the far face). The mission's own results page with more detail: "
              "[results.md](results.md)."))
    headline: dict[str, float] = {"tests_run": float(ran), "tests_passed": float(passed)}
    tables = [t25]
    figs = []
    series_sets = {}
    for label, name in (("test-7", "0.35 s delay"), ("test-7-slow", f"{REPORT_LATENCY_S} s delay")):
        r = by_label.get(label)
        if r is not None and not isinstance(r, TaskError):
            series_sets[name] = series(r)
    if series_sets:
        tables.append(_table26(series_sets, headline))
        figs.append(_plot(ctx, series_sets))
    return Section(
        name=NAME, title=TITLE,
        method=("The report's mission (trees/cross_joist.yaml) in the PyBullet simulation: "
                "physics-driven gait and climb, simulated L515 at 5 Hz with noise and "
                "reflections, 0.35 s perception delay, odometry with 2 % scale error and "
                "1 deg/m heading drift (the worlds' settings). Test 7 uses the 3 m crop."
                + (" Quick set: tests 1 and 7 only." if ctx.quick else "")),
        tables=tables, figures=figs, reading=_reading(headline, ran, passed, rows),
        headline=headline, verdict=_verdict(headline, ran, passed))


def _table26(sets: dict[str, list[tuple[float, float, float]]],
             headline: dict[str, float]) -> Table:
    first = next(iter(sets.values()))
    rows = []
    for est_r, true_r in REPORT_SERIES:
        if not first:
            break
        t, comp, cap = min(first, key=lambda s: abs(s[0] - true_r))
        rows.append([f"{est_r:.2f}", f"{true_r:.2f}", f"{est_r - true_r:+.2f}", f"{t:.2f}",
                     f"{comp:.2f}", f"{comp - t:+.3f}", f"{cap:.2f}", f"{cap - t:+.3f}"])
    note = []
    for name, s in sets.items():
        if not s:
            continue
        ec = np.array([c - t for t, c, _ in s])
        eu = np.array([u - t for t, _, u in s])
        note.append(f"{name}: {len(s)} estimates, error with compensation mean {ec.mean():+.3f} "
                    f"m, max |{np.abs(ec).max():.3f}| m; without, mean {eu.mean():+.3f} m, max "
                    f"|{np.abs(eu).max():.3f}| m")
        key = "slow" if "1.85" in name else "fast"
        headline[f"t7_{key}_max_abs_err_comp_m"] = float(np.abs(ec).max())
        headline[f"t7_{key}_mean_err_uncomp_m"] = float(eu.mean())
        headline[f"t7_{key}_mean_err_comp_m"] = float(ec.mean())
        far = [u - t for t, _, u in s if t > 1.9]
        if far:
            headline[f"t7_{key}_far_mean_err_uncomp_m"] = float(np.mean(far))
    return Table(
        "Table 2.6: estimated against true distance as the robot approaches the Test-7 joist",
        ["report est.", "report truth", "report error", "ours truth", "ours est. (compensated)",
         "error", "ours est. (at capture, not compensated)", "error"], rows,
        note=("Ours: at the world's 0.35 s delay, the estimate whose true distance is nearest "
              "each of the report's six. Over the whole approach: " + "; ".join(note) + "."))


def _verdict(h: dict[str, float], ran: int, passed: int) -> str:
    text = (f"{passed} of {ran} of the report's tests did what they should in the physics "
            "simulation (the report: 7 of 7 on the real robot)")
    if "t7_fast_max_abs_err_comp_m" in h:
        text += (f"; Test 7's distance error is within "
                 f"{h['t7_fast_max_abs_err_comp_m'] * 100:.0f} cm (report: -7..+16 cm)")
    return text + "."


def _reading(h: dict[str, float], ran: int, passed: int, rows: list[list[str]]) -> list[str]:
    text = [f"{passed} of {ran} tests did what the setup asks, judged by the simulator's ground "
            "truth rather than by the robot's belief."]
    failed = [r for r in rows if r[-1].startswith("no")]
    if failed:
        text.append("Not as expected: " + "; ".join(f"test {r[0]}: {r[-1][4:-1]}"
                                                    for r in failed) + ".")
    if "t7_fast_max_abs_err_comp_m" in h:
        text.append(
            f"Test 7's distance error stays within {h['t7_fast_max_abs_err_comp_m'] * 100:.1f} "
            "cm over the approach against the report's -7..+16 cm: the simulated odometry and "
            "the exact camera pose take away most of what the report blamed (sync delay, sparse "
            "far clouds, logging delay).")
    if "t7_slow_mean_err_uncomp_m" in h:
        text.append(
            f"At the report's {REPORT_LATENCY_S} s delay the uncompensated distance runs "
            f"{h['t7_slow_mean_err_uncomp_m'] * 100:+.1f} cm on average (the robot has walked "
            "on since capture), the compensated one "
            f"{h['t7_slow_mean_err_comp_m'] * 100:+.1f} cm: the J - O compensation is what makes "
            "a slow grid map usable.")
    if "t7_slow_far_mean_err_uncomp_m" in h:
        text.append(
            f"Beyond 1.9 m the uncompensated error at that delay is "
            f"{h['t7_slow_far_mean_err_uncomp_m'] * 100:+.1f} cm, the size of the report's first "
            "two readings (+16 and +15 cm); those may be readings the compensation missed.")
    return text


def _plot(ctx: Context, sets: dict[str, list[tuple[float, float, float]]]):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from joistbt.experiments.report import save_figure

    fig, axes = plt.subplots(1, len(sets), figsize=(4.2 * len(sets), 3.4), squeeze=False)
    for ax, (name, s) in zip(axes[0], sets.items(), strict=True):
        if s:
            t = np.array([x[0] for x in s])
            ax.plot(t, [x[1] - x[0] for x in s], ".", ms=4, label="compensated")
            ax.plot(t, [x[2] - x[0] for x in s], "x", ms=4, label="at capture")
        ax.plot([r[1] for r in REPORT_SERIES], [r[0] - r[1] for r in REPORT_SERIES], "s",
                color="#d62728", ms=5, label="report (Table 2.6)")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.invert_xaxis()
        ax.set_xlabel("true distance to the near face (m)")
        ax.set_ylabel("estimate - truth (m)")
        ax.set_title(f"Test 7, {name}", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, ctx, "test7_series", "Test 7: distance error as the robot closes "
                       "in, with and without the odometry compensation, beside the report's "
                       "six readings.")
