"""Experiment 6 (beyond the report): the mission over hundreds of random worlds.

Each world has one joist at a random distance, offset, yaw, height (half of
them within 2 cm of the 0.14 m climb threshold), width, some clutter beside
the path, and random depth noise, dropout, reflections, perception delay, a camera
mount pitch error and a gyro offset, neither known to the robot. The mission should
climb a joist under 0.14 m and sidestep one above; the simulator's ground truth
judges it, and every failure is put down to one cause. ``--workers`` runs worlds in
parallel processes; ``--ray-address`` sends the same tasks to a Ray cluster.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections import Counter
from dataclasses import dataclass
from typing import Any

import numpy as np

from joistbt.experiments import missions
from joistbt.experiments.base import Context, Figure, Section, Table, fmt
from joistbt.experiments.missions import CLIMB_LIMIT_M
from joistbt.experiments.parallel import TaskError
from joistbt.world import (
    CameraSettings,
    Clutter,
    ImuSettings,
    Joist,
    NoiseSettings,
    RobotStart,
    World,
    layout_problems,
)

NAME = "robustness"
TITLE = "Experiment 6: robustness over random worlds (beyond the report)"
DEFAULT = True

DEFAULT_WORLDS = 200  # the study's size: at ~2.9 s wall a world on two workers (the cost
# table on the page), the default run stays inside 15 minutes on two cores (160: 9.7 min)
QUICK_WORLDS = 2
TIME_LIMIT_S = 150.0


@dataclass(frozen=True)
class Draw:
    """The random factors of one world (SI units; ``yaw_deg``, the mount error in degrees,
    the gyro offset's std in deg/s)."""

    index: int
    ahead: float
    lateral: float
    yaw_deg: float
    height: float
    width: float
    clutter: int
    depth_std: float
    dropout: float
    reflections: float
    latency_s: float
    mount_pitch_error_deg: float
    gyro_bias_dps: float

    @property
    def expected(self) -> str:
        return "climbed" if self.height < CLIMB_LIMIT_M else "sidestepped"


def draw(rng: np.random.Generator, index: int) -> Draw:
    near_threshold = rng.random() < 0.5
    height = (rng.uniform(CLIMB_LIMIT_M - 0.02, CLIMB_LIMIT_M + 0.02) if near_threshold
              else rng.uniform(0.06, 0.20))
    return Draw(index=index, ahead=float(rng.uniform(0.9, 1.6)),
                lateral=float(rng.uniform(-0.10, 0.10)), yaw_deg=float(rng.uniform(-60, 60)),
                height=float(height), width=float(rng.uniform(0.03, 0.08)),
                clutter=int(rng.integers(0, 3)), depth_std=float(rng.uniform(0.001, 0.006)),
                dropout=float(rng.uniform(0.0, 0.05)), reflections=float(rng.uniform(0.0, 0.4)),
                latency_s=float(rng.uniform(0.2, 2.0)),
                mount_pitch_error_deg=float(rng.uniform(-2.0, 2.0)),
                gyro_bias_dps=float(rng.uniform(0.05, 0.5)))


def world_of(d: Draw, rng: np.random.Generator) -> World:
    """The world of one draw: the joist's near face crosses the heading ``ahead`` m out."""
    yaw = math.radians(d.yaw_deg)
    cx = d.ahead + (d.width / 2.0) / math.cos(yaw)
    joist = Joist(x=cx, y=d.lateral, yaw=yaw, height=d.height, width=d.width, length=0.83)
    clutter: list[Clutter] = []
    for _ in range(d.clutter):  # beside the path, low: things an attic floor has
        side = 1.0 if rng.random() < 0.5 else -1.0
        x, y = float(rng.uniform(0.4, 2.0)), side * float(rng.uniform(0.45, 0.8))
        if rng.random() < 0.5:
            size = (float(rng.uniform(0.05, 0.2)), float(rng.uniform(0.05, 0.2)),
                    float(rng.uniform(0.02, 0.08)))
            item = Clutter("box", x, y, float(rng.uniform(0, math.pi)), size=size)
        else:
            item = Clutter("cylinder", x, y, radius=float(rng.uniform(0.02, 0.06)),
                           height=float(rng.uniform(0.03, 0.10)))
        # an item that would stand in the joist or in another is left out (its draws are
        # still taken, so the worlds after it stay as they were): a world file of it loads
        if not layout_problems(World("candidate", (joist,), clutter=(*clutter, item))):
            clutter.append(item)
    return World(
        name=f"random-{d.index:04d}", joists=(joist,), robot=RobotStart(),
        clutter=tuple(clutter), goal_x=cx + 0.7,
        camera=CameraSettings(mount_pitch_error=math.radians(d.mount_pitch_error_deg)),
        noise=NoiseSettings(depth_std_at_1m=d.depth_std, dropout=d.dropout,
                            reflections=d.reflections),
        latency_s=d.latency_s, imu=ImuSettings(gyro_bias=math.radians(d.gyro_bias_dps)),
        description="robustness sweep")


def worlds(n: int, seed: int) -> list[tuple[Draw, World]]:
    rng = np.random.default_rng([seed, 6])
    out = []
    for i in range(n):
        d = draw(rng, i)
        out.append((d, world_of(d, rng)))
    return out


def cause(d: Draw, r: dict[str, Any] | TaskError) -> str:
    """'' for a success, else the one cause a failure is put down to."""
    broke = missions.run_failure(r)
    if broke or isinstance(r, TaskError):
        return broke
    est = r.get("estimates") or []
    if not est:
        return "joist never detected"
    outcome = r.get("outcome")
    joists = r.get("joists") or []
    crossed = bool(joists) and all(j["crossed"] for j in joists)
    if r.get("status") == "SUCCESS" and outcome == d.expected:
        if d.expected == "climbed" and not crossed:
            return "climb ended short of the far face"
        if d.expected == "sidestepped" and crossed:
            return "crossed a joist it should have sidestepped"
        return ""
    near = [e["height"] for e in est if e.get("height") is not None and e["distance"] <= 1.0]
    if near and (np.median(near) < CLIMB_LIMIT_M) != (d.height < CLIMB_LIMIT_M):
        return "height misread across the 0.14 m threshold"
    if outcome and outcome not in (d.expected, "stopped") and outcome in ("climbed",
                                                                          "sidestepped"):
        return f"{outcome} instead of {d.expected}"
    reason = str(r.get("reason") or r.get("status"))
    if "time" in reason.lower():
        return "time limit"
    if "ClimbRefused" in reason:  # 'ClimbMiddle: ClimbRefused: climb middle: could not ...'
        stage = reason.split(":")[0].strip()
        why = reason.split("ClimbRefused:", 1)[1].split(":", 1)[-1].strip()
        return f"climb refused by the planner in {stage}: {_clip(why, 70)}"
    return f"{r.get('status')}: {_clip(reason, 90)}"


def _clip(text: str, n: int) -> str:
    """``text`` cut at a word boundary to at most ``n`` characters, marked when cut."""
    if len(text) <= n:
        return text
    return text[:n].rsplit(" ", 1)[0] + " ..."


def unavailable() -> str | None:
    return missions.unavailable()


def run(ctx: Context) -> Section:
    n = ctx.worlds or (QUICK_WORLDS if ctx.quick else DEFAULT_WORLDS)
    pairs = worlds(n, ctx.seed)
    tasks = [{"label": w.name, "world": w, "seed": ctx.seed * 100_000 + d.index,
              "time_limit_s": TIME_LIMIT_S, "run_cache": ctx.run_cache} for d, w in pairs]
    results = ctx.map(missions.run_world, tasks, label="robustness: worlds")
    draws = [d for d, _ in pairs]
    causes = [cause(d, r) for d, r in zip(draws, results, strict=True)]
    ok = [c == "" for c in causes]
    rate = sum(ok) / n if n else math.nan
    climb = [o for d, o in zip(draws, ok, strict=True) if d.expected == "climbed"]
    side = [o for d, o in zip(draws, ok, strict=True) if d.expected == "sidestepped"]
    counts = Counter(c for c in causes if c)
    fail_rows = [[c, str(k), ", ".join(f"{i}" for i, cc in enumerate(causes) if cc == c)[:80]]
                 for c, k in counts.most_common()]
    t_fail = Table("Failures by cause", ["cause", "worlds", "world indices"],
                   fail_rows or [["none", "0", ""]])
    factor_rows = _factor_rows(draws, ok)
    t_fac = Table("Success by factor (share of the worlds in each bin that succeeded)",
                  ["factor", "bin", "worlds", "success"], factor_rows)
    t_sum = Table("Summary", ["worlds", "succeeded", "climb worlds ok", "sidestep worlds ok"],
                  [[str(n), f"{sum(ok)} ({fmt(rate * 100, 0)} %)",
                    f"{sum(climb)}/{len(climb)}", f"{sum(side)}/{len(side)}"]])
    headline = {"worlds": float(n), "success_rate": rate,
                "climb_success": sum(climb) / len(climb) if climb else math.nan,
                "sidestep_success": sum(side) / len(side) if side else math.nan,
                "errors": float(sum(isinstance(r, TaskError) for r in results))}
    t_cost = _cost_table(draws, results, ok, headline)
    t_sum.rows.append([f"{PRIVILEGED[0]} (privileged sensing)", f"{PRIVILEGED[1]} "
                       f"({fmt(100 * PRIVILEGED[1] / PRIVILEGED[0], 0)} %)", PRIVILEGED[2],
                       PRIVILEGED[3]])
    t_sum = dataclasses.replace(t_sum, note=(
        "The last row: 200 worlds of seed 0 before honest sensing, when each frame carried the "
        "true camera pose, the simulator handed out odometry from the true motion and "
        "'crossed' looked at the final position only; their faults were odometry errors "
        "where these are a mount error and a gyro offset (`joistbt experiments --workers 2` "
        "at commit f5091ec)."))
    return Section(
        name=NAME, title=TITLE,
        method=(f"{n} random worlds (seed {ctx.seed}): joist near face 0.9-1.6 m ahead, up to "
                "0.10 m off the heading, yaw -60..60 deg, height 0.06-0.20 m (half of the "
                "worlds within 2 cm of the 0.14 m threshold), width 0.03-0.08 m, 0-2 low "
                "obstacles beside the path; depth noise 1-6 mm at 1 m, dropout 0-5 %, "
                "reflections 0-40 %, perception delay 0.2-2.0 s, camera mount pitch error "
                "+/-2 deg and gyro offset std 0.05-0.5 deg/s (neither known to the robot). "
                f"Each run is the report's mission with a "
                f"{TIME_LIMIT_S:.0f} s limit; success is the expected outcome confirmed by the "
                "simulator's ground truth (crossed for a climb, not crossed for a sidestep, "
                "never fallen)."),
        tables=[t_sum, t_fail, t_fac, t_cost], figures=[_plot(ctx, draws, ok)],
        reading=_reading(headline, counts), headline=headline,
        verdict=(f"{rate * 100:.0f} % of {n} random worlds succeeded; the report has no such "
                 "study" + (f"; the commonest failure: {counts.most_common(1)[0][0]}"
                            if counts else "") + "."))


COST_GROUPS = ("climbed", "sidestepped", "failed")


def _group(d: Draw, ok: bool) -> str:
    """Which cost group a world is in: its expected outcome when it succeeded, else failed."""
    return d.expected if ok else "failed"


def _cost_table(draws: list[Draw], results: list[Any], ok: list[bool],
                headline: dict[str, float]) -> Table:
    """Simulated, CPU and wall seconds per world by how it ended: what the study's size
    (``DEFAULT_WORLDS``) is chosen from. Headline ``cost_<group>_<sim|cpu|wall>_s`` (means)
    and ``cost_cpu_s``, the mean CPU seconds of a world over all of them."""
    measures = (("sim", "sim_time_s"), ("cpu", "cpu_time_s"), ("wall", "wall_time_s"))
    rows = []
    for group in COST_GROUPS:
        runs = [r for d, r, o in zip(draws, results, ok, strict=True) if _group(d, o) == group]
        row = [group, str(len(runs))]
        for short, key in measures:  # a run that raised has no times
            vals = [float(r[key]) for r in runs if isinstance(r, dict) and r.get(key) is not None]
            mean = float(np.mean(vals)) if vals else math.nan
            if runs:
                headline[f"cost_{group}_{short}_s"] = mean
            row += [fmt(mean, 1), fmt(max(vals) if vals else math.nan, 1)]
        rows.append(row)
    cpus = [float(r["cpu_time_s"]) for r in results
            if isinstance(r, dict) and r.get("cpu_time_s") is not None]
    headline["cost_cpu_s"] = float(np.mean(cpus)) if cpus else math.nan
    cpu_min = len(results) * headline["cost_cpu_s"] / 60.0
    return Table("What a world costs, by how it ended",
                 ["ended", "worlds", "sim s, mean", "sim s, max", "CPU s, mean", "CPU s, max",
                  "wall s, mean", "wall s, max"], rows,
                 note=("Each world runs in one worker process; its CPU seconds are what it "
                       "costs on a free core (wall seconds grow when the machine is shared). "
                       f"At {fmt(headline['cost_cpu_s'], 1)} CPU s a world, these "
                       f"{len(results)} worlds are {fmt(cpu_min, 1)} CPU-minutes, half that on "
                       f"two free cores. The time limit is {TIME_LIMIT_S:.0f} s simulated."))


def _bins(values: list[float], edges: list[float]) -> list[tuple[str, list[int]]]:
    out = []
    for lo, hi in itertools.pairwise(edges):
        idx = [i for i, v in enumerate(values) if lo <= v < hi]
        out.append((f"{lo:g}..{hi:g}", idx))
    return out


FACTORS: tuple[tuple[str, str, list[float]], ...] = (
    ("height (m)", "height", [0.06, 0.12, 0.14, 0.16, 0.201]),
    ("yaw, absolute (deg)", "abs_yaw", [0.0, 20.0, 40.0, 60.1]),
    ("delay (s)", "latency_s", [0.2, 0.8, 1.4, 2.01]),
    ("distance (m)", "ahead", [0.9, 1.25, 1.61]),
    ("mount pitch error, absolute (deg)", "abs_mount", [0.0, 1.0, 2.01]),
    ("gyro offset std (deg/s)", "gyro_bias_dps", [0.05, 0.2, 0.35, 0.501]),
)


def _factor(d: Draw, key: str) -> float:
    if key == "abs_yaw":
        return abs(d.yaw_deg)
    if key == "abs_mount":
        return abs(d.mount_pitch_error_deg)
    return float(getattr(d, key))


def _factor_rows(draws: list[Draw], ok: list[bool]) -> list[list[str]]:
    rows = []
    for label, key, edges in FACTORS:
        vals = [_factor(d, key) for d in draws]
        for name, idx in _bins(vals, edges):
            if idx:
                rate = sum(ok[i] for i in idx) / len(idx) * 100
                rows.append([label, name, str(len(idx)), f"{rate:.0f} %"])
    return rows


# worlds, succeeded, climb worlds ok, sidestep worlds ok: the study before honest sensing
PRIVILEGED = (200, 154, "67/111", "87/89")


def _reading(h: dict[str, float], counts: Counter[str]) -> list[str]:
    text = [f"{h['success_rate'] * 100:.0f} % of {h['worlds']:.0f} random worlds succeeded "
            f"({fmt(h['climb_success'] * 100, 0, ' %')} of the climbs, "
            f"{fmt(h['sidestep_success'] * 100, 0, ' %')} of the sidesteps)."]
    if counts:
        top = ", ".join(f"{c} ({k})" for c, k in counts.most_common(3))
        text.append(f"The failures, most common first: {top}. The report ran seven setups by "
                    "hand; this is where its method, as built here, still breaks.")
    else:
        text.append("No world failed at this size; a larger study (--workers on more cores, "
                    "or --ray-address) is what would find the rarer failures.")
    return text


def _plot(ctx: Context, draws: list[Draw], ok: list[bool]) -> Figure:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from joistbt.experiments.report import save_figure

    fig, axes = plt.subplots(1, 2, figsize=(8.0, 3.2))
    h = np.array([d.height for d in draws])
    yaw = np.array([d.yaw_deg for d in draws])
    lat = np.array([d.latency_s for d in draws])
    okk = np.array(ok, dtype=bool)
    for ax, x, lab, lim in ((axes[0], h, "joist height (m)", (0.05, 0.21)),
                            (axes[1], lat, "perception delay (s)", (0.1, 2.1))):
        ax.scatter(x[okk], yaw[okk], s=14, marker="o", color="#2ca02c", label="success")
        ax.scatter(x[~okk], yaw[~okk], s=22, marker="x", color="#d62728", label="failure")
        ax.set_xlabel(lab)
        ax.set_ylabel("joist yaw (deg)")
        ax.set_xlim(*lim)
        ax.set_ylim(-65, 65)
        ax.grid(True, alpha=0.3)
    axes[0].axvline(CLIMB_LIMIT_M, color="k", lw=0.8, ls="--")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, ctx, "robustness", "Random worlds: success and failure by joist "
                       "height (dashed: the 0.14 m climb threshold), yaw and perception delay.")
