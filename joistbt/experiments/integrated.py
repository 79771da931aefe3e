"""Experiment 4 (Tables 2.5 and 2.6): the seven integrated tests, each also with faults, and
the Test-7 distance series.

Each of the report's seven setups (built-in worlds ``paper-test-1`` .. ``-7``)
runs the report's mission in the physics simulation, once as the world file
has it and once with faults (dropped frames, a 2 s perception delay,
a camera mount error and a gyro offset the robot does not know); the table gives
what the robot did against what it should do and what the report saw, judged by
the simulator's ground truth. Test 7 (3 m crop) gives the series of estimated
against true distance as the robot closes in, with the motion compensation (the
estimate moved from its capture pose to the present by the robot's own motion
estimate) and without it (the distance at capture), once at the world's 0.35 s
perception delay and once at the report's 1.85 s.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from joistbt.experiments import missions
from joistbt.experiments.base import Context, Figure, Section, Table, fmt
from joistbt.experiments.missions import CLIMB_LIMIT_M
from joistbt.experiments.paper_tests import FAULTS_WORDS, TESTS, PaperTest, faulty_world
from joistbt.experiments.parallel import TaskError
from joistbt.experiments.run_summary import error_words, first_words, summarize, truth_words
from joistbt.world import MG, World, load_world

NAME = "integrated"
TITLE = ("Experiment 4: the integrated tests (Table 2.5), with and without faults, and the "
         "Test-7 distance series (Table 2.6)")
DEFAULT = True

REPORT_LATENCY_S = 1.85  # cloud 0.2 + grid map 1.5-2 + lines 0.15 s (the report's section 2.4)
# Table 2.6: (estimated, ground truth) distance (m).
REPORT_SERIES = ((2.46, 2.3), (2.17, 2.02), (1.81, 1.83), (1.54, 1.61), (1.33, 1.27), (0.97, 0.94))
EXPECTED_OUTCOME = {"climb": "climbed", "sidestep": "sidestepped"}
# The same runs before honest sensing, when each frame carried the true camera pose and the
# simulator handed out odometry from the true motion (+2 % scale error, 1 deg/m drift), and
# `crossed` looked at the final position only: `joistbt experiments --workers 2` at commit
# f5091ec. label -> (status / outcome, shin contacts, sim s).
PRIVILEGED = {
    "test-1": ("SUCCESS / climbed", 0, 92.5), "test-1-faults": ("SUCCESS / climbed", 0, 88.9),
    "test-2": ("SUCCESS / climbed", 0, 98.7), "test-2-faults": ("SUCCESS / climbed", 0, 101.5),
    "test-3": ("SUCCESS / sidestepped", 0, 22.9),
    "test-3-faults": ("SUCCESS / sidestepped", 0, 28.2),
    "test-4": ("SUCCESS / climbed", 0, 107.6), "test-4-faults": ("SUCCESS / climbed", 0, 103.1),
    "test-5": ("SUCCESS / climbed", 0, 110.6), "test-5-faults": ("SUCCESS / climbed", 0, 119.0),
    "test-6": ("SUCCESS / climbed", 0, 111.6), "test-6-faults": ("SUCCESS / climbed", 0, 113.0),
    "test-7": ("SUCCESS / sidestepped", 0, 40.9),
    "test-7-faults": ("SUCCESS / sidestepped", 0, 45.5),
}
QUICK_TESTS = (1, 7)  # a climb and the sidestep with the distance series
QUICK_FAULT_TESTS = (7,)  # the fault path, on the cheapest run
SLOW_LABEL = "test-7-slow"
# The Test-7 runs of Table 2.6: (run label, headline key, name on the page).
SERIES_RUNS = (("test-7", "fast", "0.35 s delay"),
               (SLOW_LABEL, "slow", f"{REPORT_LATENCY_S} s delay"))


def unavailable() -> str | None:
    return missions.unavailable()


def _label(test: PaperTest, faults: bool) -> str:
    return f"test-{test.number}" + ("-faults" if faults else "")


def _runs(ctx: Context) -> list[tuple[str, PaperTest, bool, World]]:
    """(label, test, with faults, world) of every run, in table order (plain, then faults)."""
    plain = [t for t in TESTS if not ctx.quick or t.number in QUICK_TESTS]
    out = []
    for t in plain:
        out.append((_label(t, False), t, False, load_world(t.world)))
        if not ctx.quick or t.number in QUICK_FAULT_TESTS:
            out.append((_label(t, True), t, True, faulty_world(t.world)))
    return out


def _tasks(ctx: Context, runs: list[tuple[str, PaperTest, bool, World]]) -> list[dict[str, Any]]:
    tasks = [{"label": label, "world": world, "seed": ctx.seed, "detector": test.detector,
              "run_cache": ctx.run_cache} for label, test, _, world in runs]
    if not ctx.quick:
        t7 = TESTS[-1]
        slow = dataclasses.replace(load_world(t7.world), latency_s=REPORT_LATENCY_S,
                                   name=f"{t7.world} (latency {REPORT_LATENCY_S} s)")
        tasks.append({"label": SLOW_LABEL, "world": slow, "seed": ctx.seed,
                      "detector": t7.detector, "run_cache": ctx.run_cache})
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


def series(result: dict[str, Any]) -> list[tuple[float, float, float]]:
    """(true, compensated, at-capture) distance per estimate that has a ground truth."""
    out = []
    for e in result.get("estimates") or []:
        truth = e.get("truth") or {}
        if "distance" in truth and e.get("distance") is not None:
            out.append((truth["distance"], e["distance"], e["distance_at_capture"]))
    return out


COLUMNS = ["test", "setup (distance, yaw, height)", "should", "the report's robot",
           "ours: status / outcome", "ground truth", "first estimate (distance, yaw, height)",
           "error, mean abs (distance / yaw / height)", "shin contacts", "sim s", "wall s",
           "as expected"]


def _row(test: PaperTest, faults: bool, r: dict[str, Any] | TaskError) -> tuple[list[str], bool]:
    """The table row of one run and whether it did what the setup asks."""
    head = [f"{test.number}" + (", faults" if faults else ""), test.setup, test.should,
            "—" if faults else test.report]
    if isinstance(r, TaskError):
        return [*head, "error", "—", "—", "—", "—", "—", "—", f"no ({r})"], False
    ok, why = judge(r, test.should)
    s = summarize(r)
    verdict = ("yes" + (f" ({why})" if why else "")) if ok else f"no ({why})"
    return [*head, f"{r['status']} / {r['outcome']}", truth_words(r), first_words(s),
            error_words(s), str(s.shin_contacts), fmt(r["sim_time_s"], 1),
            fmt(r["wall_time_s"], 1), verdict], ok


def _error_headline(results: list[dict[str, Any]], headline: dict[str, float]) -> None:
    """The worst run's mean absolute yaw, height and distance errors (the --quick asserts)."""
    sums = [summarize(r) for r in results]
    for key, attr in (("max_yaw_mae_deg", "yaw_mae_deg"), ("max_height_mae_m", "height_mae"),
                      ("max_distance_mae_m", "distance_mae")):
        vals = [getattr(s, attr) for s in sums if not math.isnan(getattr(s, attr))]
        headline[key] = max(vals) if vals else math.nan
    headline["shin_contacts"] = float(sum(s.shin_contacts for s in sums))


def _honest_table(runs: list[tuple[str, PaperTest, bool, World]],
                  by_label: dict[str, Any]) -> Table:
    """Each run before honest sensing (PRIVILEGED) against this run, with the estimator's
    worst error against ground truth."""
    rows = []
    for label, test, faults, _ in runs:
        before = PRIVILEGED.get(label)
        r = by_label[label]
        name = f"{test.number}" + (", faults" if faults else "")
        b = ([before[0], str(before[1]), fmt(before[2], 1)] if before else ["—", "—", "—"])
        if isinstance(r, TaskError):
            rows.append([name, test.should, *b, "error", "—", "—", "—"])
            continue
        est = r.get("estimator") or {}
        worst = (f"{fmt(100 * est['worst_position_m'], 1)} cm / "
                 f"{fmt(est['worst_heading_deg'], 1)} deg"
                 if est.get("worst_position_m") is not None else "—")
        rows.append([name, test.should, *b, f"{r['status']} / {r['outcome']}",
                     str(summarize(r).shin_contacts), fmt(r["sim_time_s"], 1), worst])
    return Table(
        "Before and after honest sensing: the same runs with privileged and with honest sensing",
        ["test", "should", "privileged: status / outcome", "shin contacts", "sim s",
         "honest: status / outcome", "shin contacts", "sim s",
         "estimator's worst error (position / heading)"], rows,
        note=("Privileged: each depth frame carried the true camera pose and the simulator "
              "handed out odometry from the true motion with 2 % scale error and 1 deg/m "
              "drift; 'crossed' looked at the final position only (`joistbt experiments "
              "--workers 2` at commit f5091ec). Honest: the robot knows only its sensors "
              "(joint positions and loads, the camera IMU, depth frames), its pose is the "
              "state estimator's, and 'crossed' follows the body's path over the joist."))


def run(ctx: Context) -> Section:
    runs = _runs(ctx)
    tasks = _tasks(ctx, runs)
    results = ctx.map(missions.run_world, tasks, label="integrated: missions")
    by_label = dict(zip([t["label"] for t in tasks], results, strict=True))
    rows: list[list[str]] = []
    count = {False: [0, 0], True: [0, 0]}  # faults -> [run, passed]
    for label, test, faults, _ in runs:
        row, ok = _row(test, faults, by_label[label])
        rows.append(row)
        count[faults][0] += 1
        count[faults][1] += ok
    headline: dict[str, float] = {
        "tests_run": float(count[False][0] + count[True][0]),
        "tests_passed": float(count[False][1] + count[True][1]),
        "plain_run": float(count[False][0]), "plain_passed": float(count[False][1]),
        "faults_run": float(count[True][0]), "faults_passed": float(count[True][1])}
    _error_headline([by_label[label] for label, *_ in runs
                     if not isinstance(by_label[label], TaskError)], headline)
    t25 = Table(
        "Table 2.5: the seven tests, the report's robot and ours (each also with faults)",
        COLUMNS, rows,
        note=("Ours: distances from base_footprint to the near face's line (the report's from "
              "the camera, 0.25 m further ahead; for an oriented joist the perpendicular "
              "distance, the distance ahead times cos(yaw)). 'error': every estimate against "
              "the simulator's truth at the same moment. 'ground truth': crossed = body centre "
              "and all six feet past the far face; body touched = any contact of torso, camera "
              "or coxa brackets with the joist. 'shin contacts': contact episodes of a femur or "
              f"tibia with the joist. 'faults': {FAULTS_WORDS}; the report ran no such runs."))
    tables = [t25]
    figs: list[Figure] = []
    series_sets = {}  # headline key -> (what the panel is called, the series)
    for label, key, name in SERIES_RUNS:
        r = by_label.get(label)
        if r is not None and not isinstance(r, TaskError):
            series_sets[key] = (name, series(r))
    if series_sets:
        tables.append(_table26(series_sets, headline))
        figs.append(_plot(ctx, series_sets))
    tables.append(_honest_table(runs, by_label))
    figs += _test_figures(ctx, runs, by_label)
    return Section(name=NAME, title=TITLE, method=_method(ctx), tables=tables, figures=figs,
                   reading=_reading(headline, rows), headline=headline,
                   verdict=_verdict(headline))


def _method(ctx: Context) -> str:
    quick = (f" Quick set: tests {', '.join(map(str, QUICK_TESTS))}, test "
             f"{', '.join(map(str, QUICK_FAULT_TESTS))} also with faults."
             if ctx.quick else "")
    w = load_world(TESTS[0].world)  # the seven share camera, noise and IMU settings
    cam, imu = w.camera, w.imu
    return "\n".join([
        "The report's mission (`joistbt/missions/cross_joist.yaml`) in the PyBullet simulation, "
        "one run per test and one more with faults; what happened is judged by the simulator's "
        "ground truth, not by the robot's belief." + quick,
        "",
        "- World files `joistbt/worlds/paper-test-N.yaml` (the simulation's reading of Table "
        f"2.5: near face 1.0 / 1.5 / 2.7 m ahead along the heading), the L515 at "
        f"{cam.width}x{cam.height} and {cam.rate_hz:g} Hz with depth noise, dropouts and floor "
        f"reflections, {w.latency_s:g} s perception delay, and the camera's IMU (BMI085) at "
        f"{imu.rate_hz:g} Hz with the datasheet's noise and per-run offsets "
        f"({math.degrees(imu.gyro_bias):g} deg/s gyro, {imu.accel_bias / MG:g} mg "
        "accelerometer, std). The robot is given no pose: it estimates its motion and the "
        "camera's pose from the IMU, its joints and the depth frames (`joistbt.estimation`).",
        f"- Faults (rows marked so): {FAULTS_WORDS}. The tree must still do what the report's "
        "robot did, or stop safely.",
        "- Perception runs on every frame (`JoistDetector`, the report's 1.0 x 1.2 x 0.4 m "
        "crop; Test 7 with its 3.0 m crop); the estimate handed to the tree is moved by the "
        "robot's estimated motion since the frame was captured. A joist that has come too close "
        "for the camera to see (its near edge inside the blind zone under the camera) stays "
        "the closest joist until the climb is over.",
        "- Yawed joists (Tests 4-6): `AlignYaw` turns by the estimated yaw and turns again by "
        "what is left once the motion estimate has caught up (the feet slip); the paper "
        "worlds put the joist's middle on the heading line, so once square to it the robot "
        "stands off its end and `ApproachJoist` first steps sideways in front of the part it "
        "has seen. "
        "Squared up close, the joist can lie under the camera's view; `BackUpToSee` then "
        "backs off (at most 0.3 m) until a frame shows it again, so the approach and the "
        "climb start from a measurement, not from dead reckoning through the turn.",
        "- Figures, one per test, a row per run: left, the path seen from above (ground "
        "truth solid, the robot's own estimate dashed, joists as boxes, each estimate's near "
        "edge drawn where the robot believed it); right, estimated and true distance to the "
        "near face over time."])


def _test_figures(ctx: Context, runs: list[tuple[str, PaperTest, bool, World]],
                  by_label: dict[str, Any]) -> list[Figure]:
    """One figure per paper test, a row per run that returned a result."""
    from joistbt.experiments.report import save_figure
    from joistbt.experiments.run_figure import plot_runs

    figs = []
    for test in TESTS:
        rows = [(f"Test {test.number}" + (" with faults" if faults else ""), world,
                 by_label[label]) for label, t, faults, world in runs
                if t is test and not isinstance(by_label[label], TaskError)]
        if rows:
            fig = plot_runs(rows, CLIMB_LIMIT_M)
            figs.append(save_figure(fig, ctx, test.world, f"Test {test.number} "
                                    f"({test.setup}, should {test.should})"
                                    + (": without, then with faults" if len(rows) > 1 else "")))
    return figs


def _table26(sets: dict[str, tuple[str, list[tuple[float, float, float]]]],
             headline: dict[str, float]) -> Table:
    first = next(iter(sets.values()))[1]
    rows = []
    for est_r, true_r in REPORT_SERIES:
        if not first:
            break
        t, comp, cap = min(first, key=lambda s: abs(s[0] - true_r))
        rows.append([f"{est_r:.2f}", f"{true_r:.2f}", f"{est_r - true_r:+.2f}", f"{t:.2f}",
                     f"{comp:.2f}", f"{comp - t:+.3f}", f"{cap:.2f}", f"{cap - t:+.3f}"])
    note = []
    for key, (name, s) in sets.items():
        if not s:
            continue
        ec = np.array([c - t for t, c, _ in s])
        eu = np.array([u - t for t, _, u in s])
        note.append(f"{name}: {len(s)} estimates, error with compensation mean {ec.mean():+.3f} "
                    f"m, max |{np.abs(ec).max():.3f}| m; without, mean {eu.mean():+.3f} m, max "
                    f"|{np.abs(eu).max():.3f}| m")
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


def _verdict(h: dict[str, float]) -> str:
    text = (f"{h['plain_passed']:.0f} of {h['plain_run']:.0f} of the report's tests did what "
            "they should in the physics simulation (the report: 7 of 7 on the real robot)")
    if h["faults_run"]:
        text += (f", {h['faults_passed']:.0f} of {h['faults_run']:.0f} also with dropped frames "
                 "and a 2 s delay (the report ran none)")
    if "t7_fast_max_abs_err_comp_m" in h:
        text += (f"; Test 7's distance error is within "
                 f"{h['t7_fast_max_abs_err_comp_m'] * 100:.0f} cm (report: -7..+16 cm)")
    return text + "."


def _reading(h: dict[str, float], rows: list[list[str]]) -> list[str]:
    text = [f"{h['tests_passed']:.0f} of {h['tests_run']:.0f} runs did what the setup asks, "
            "judged by the simulator's ground truth rather than by the robot's belief."]
    failed = [r for r in rows if r[-1].startswith("no")]
    if failed:
        text.append("Not as expected: " + "; ".join(f"test {r[0]}: {r[-1][4:-1]}"
                                                    for r in failed) + ".")
    text.append(
        f"Over every run the estimates' mean absolute errors stay within "
        f"{h['max_yaw_mae_deg']:.1f} deg of yaw and {h['max_height_mae_m'] * 100:.1f} cm of "
        "height (the report: 3-8 deg, 1-2 cm); the simulated floor is flat, so what is left is "
        "the method's error and that of the robot's own camera pose estimate. Femurs and tibias "
        f"touched the joists in {h['shin_contacts']:.0f} contact episodes over all runs (the "
        "report does not count them).")
    if "t7_fast_max_abs_err_comp_m" in h:
        text.append(
            f"Test 7's distance error stays within {h['t7_fast_max_abs_err_comp_m'] * 100:.1f} "
            "cm over the approach against the report's -7..+16 cm, with the robot's own motion "
            "and camera pose estimates (the report blamed sync delay, sparse far clouds and "
            "logging delay).")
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


def _plot(ctx: Context, sets: dict[str, tuple[str, list[tuple[float, float, float]]]]) -> Figure:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from joistbt.experiments.report import save_figure

    fig, axes = plt.subplots(1, len(sets), figsize=(4.2 * len(sets), 3.4), squeeze=False)
    for ax, (name, s) in zip(axes[0], sets.values(), strict=True):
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
                       "in, with and without the motion compensation, beside the report's "
                       "six readings.")
