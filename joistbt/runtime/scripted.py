"""A scripted climb (no tree, no perception) over the first joist of a simulated world.

The script knows the world (it reads the joist from the world file and the robot's true
pose from the simulator's ground truth), turns square to the joist, walks up to it and
plays the locomotion package's climb stages, re-measuring the distance to the near face
before each stage as the tree would. Before each stage it raises the body 2 mm and lowers
it back, so that all six feet share the load before the first lift. Everything physical
happens in the simulator: the feet push the body over the joist, or they do not.
``joistbt sim-climb`` and ``joistbt bench sim`` run it.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from joistbt.errors import JoistbtError
from joistbt.locomotion.params import BODY_PRESS
from joistbt.pose import wrap_angle
from joistbt.world import Joist

APPROACH_DISTANCE = 0.30  # m from base_footprint to the near face where the climb starts
PRESS = BODY_PRESS  # m the body rises and falls back before each stage
ALIGN_TOLERANCE = math.radians(1.0)  # rad: heading error left before walking to the joist


@dataclass
class StageReport:
    """What one move did: its name, commanded and simulated time, and the truth after it."""

    name: str
    duration: float
    x: float
    y: float
    yaw_deg: float
    body_height: float
    max_torque: float
    touched_by_body: bool
    shin_contacts: int
    fell: bool


@dataclass
class ClimbRun:
    """The whole scripted run: per-move reports, the outcome and the time it took."""

    world: str
    outcome: str  # climbed, refused, failed
    message: str = ""
    stages: list[StageReport] = field(default_factory=list)
    crossed: bool = False
    touched_by_body: bool = False
    shin_contacts: int = 0
    fell: bool = False
    faults: list[str] = field(default_factory=list)
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    timing: dict[str, float] = field(default_factory=dict)


def joist_frame(joist: Joist, x: float, y: float, yaw: float) -> tuple[float, float]:
    """Distance (m) from (x, y) to the joist's near face along its normal, and the heading
    (rad) that faces the joist square on."""
    (ax, ay), _ = joist.axes()
    normal = np.array([ax, ay])
    to_joist = np.array([joist.x - x, joist.y - y])
    if normal @ to_joist < 0:
        normal = -normal
    distance = float(normal @ to_joist) - joist.width / 2
    return distance, math.atan2(normal[1], normal[0])


def play(backend: Any, runner: Any, motion: Any, rate_hz: float, on_tick: Any = None) -> float:
    """Play ``motion`` to its end at the control rate; returns the largest |torque| seen."""
    period = 1.0 / rate_hz
    peak = 0.0
    runner.submit(motion)
    while runner.busy:
        runner.step()
        backend.advance(period)
        peak = max(peak, float(np.max(np.abs(backend.joint_state().efforts))))
        if on_tick is not None:
            on_tick()
        if backend.faults():
            runner.halt() if hasattr(runner, "halt") else None
            break
    return peak


def scripted_climb(backend: Any, approach: float = APPROACH_DISTANCE, rate_hz: float = 50.0,
                   on_tick: Any = None, on_frame: Any = None, params: Any = None,
                   press: float = PRESS) -> ClimbRun:
    """Run the scripted climb on an opened backend; ``on_tick`` is called each control period,
    ``on_frame(frame)`` with every newly delivered depth frame (the bench times perception)."""
    from joistbt.locomotion import MotionRunner, stand_pose, turn, walk
    from joistbt.locomotion.climb import ClimbRefused, JoistGeometry, stage_function

    world, robot = backend.world, backend.robot
    run = ClimbRun(world=world.name, outcome="failed")
    if not world.joists:
        raise JoistbtError(f"world '{world.name}' has no joist to climb")
    joist = world.joists[0]
    runner = MotionRunner(backend, robot, rate_hz=rate_hz)
    wall0 = time.perf_counter()
    planning = [0.0, 0.0]  # wall, CPU

    def plan(fn: Any, *args: Any, **kwargs: Any) -> Any:
        t0, c0 = time.perf_counter(), time.thread_time()
        try:
            return fn(*args, **kwargs)
        finally:
            planning[0] += time.perf_counter() - t0
            planning[1] += time.thread_time() - c0
    last_frame = [None]

    def tick() -> None:
        frame = backend.depth_frame()
        if on_frame is not None and frame is not None and frame is not last_frame[0]:
            last_frame[0] = frame
            on_frame(frame)
        if on_tick is not None:
            on_tick()

    def report(name: str, motion: Any, peak: float) -> None:
        g = backend.ground_truth()
        jt = g.joists[0]
        run.stages.append(StageReport(name, motion.duration, g.pose.x, g.pose.y,
                                      math.degrees(g.pose.yaw), g.body_height, peak,
                                      jt.touched_by_body, jt.shin_contacts, g.fell))

    def press_down(joints: Any, stage: str) -> Any:
        """Raise the body ``press`` m and lower it back: all six feet share the load again
        (stiff servos leave the tripod set down last unloaded). Returns the end joints."""
        from joistbt.locomotion import body_press

        base = joints if joints is not None else stand_pose(robot)
        up, down = plan(body_press, robot, base, press)
        peak = max(play(backend, runner, up, rate_hz, tick),
                   play(backend, runner, down, rate_hz, tick))
        report(f"press {1000 * press:.0f} mm before {stage}", down, peak)
        return down.end

    def distance_now() -> tuple[float, float]:
        g = backend.ground_truth()
        d, heading = joist_frame(joist, g.pose.x, g.pose.y, g.pose.yaw)
        return d, wrap_angle(heading - g.pose.yaw)

    try:
        d, off = distance_now()
        for _ in range(3):  # turn square to the joist, correcting the feet's slip
            if abs(off) <= ALIGN_TOLERANCE or backend.faults():
                break
            m = plan(turn, robot, off)
            report(f"turn {math.degrees(off):+.1f} deg", m, play(backend, runner, m, rate_hz, tick))
            d, off = distance_now()
        for _ in range(3):  # walk, then correct for the feet's slip on the way
            if d - approach < 0.02 or backend.faults():
                break
            m = plan(walk, robot, d - approach)
            report(f"walk {d - approach:.3f} m", m, play(backend, runner, m, rate_hz, tick))
            d, off = distance_now()
        start = None
        d = math.nan
        for stage in ("front", "middle", "back"):
            if backend.faults():
                break
            if press > 0:
                start = press_down(start if start is not None else runner.last_joints, stage)
            d, _ = distance_now()
            geometry = JoistGeometry(distance=d, height=joist.height, width=joist.width)
            m = plan(stage_function(stage), robot, geometry, start, params)
            report(f"climb {stage} (joist {d:.3f} m ahead)", m,
                   play(backend, runner, m, rate_hz, tick))
            start = m.end
    except ClimbRefused as exc:
        run.outcome, run.message = "refused", f"{exc} [joist {d:.3f} m ahead]"
    backend.advance(0.5)
    g = backend.ground_truth()
    jt = g.joists[0]
    run.crossed, run.touched_by_body = jt.crossed, jt.touched_by_body
    run.shin_contacts, run.fell = jt.shin_contacts, g.fell
    run.faults = [str(f) for f in backend.faults()]
    if run.outcome != "refused":
        ok = run.crossed and not run.fell and not run.touched_by_body and not run.faults
        run.outcome = "climbed" if ok else "failed"
    run.sim_time_s = backend.now()
    run.wall_time_s = time.perf_counter() - wall0
    run.timing = dict(backend.timing, planning=planning[0], planning_cpu=planning[1])
    return run


def print_run(run: ClimbRun, out: Any = None) -> None:
    """The run as a person reads it: one line a move, then the verdict."""
    out = out or sys.stdout
    print(f"world {run.world}", file=out)
    for s in run.stages:
        print(f"  {s.name:<34} {s.duration:5.1f} s  ->  x {s.x:+.3f} y {s.y:+.3f} m "
              f"yaw {s.yaw_deg:+5.1f} deg  body {s.body_height:.3f} m  peak torque "
              f"{s.max_torque:.2f} N m  body touched {str(s.touched_by_body).lower()}  "
              f"shin contacts {s.shin_contacts}", file=out)
    if run.message:
        print(f"  {run.message}", file=out)
    for f in run.faults:
        print(f"  fault: {f}", file=out)
    print(f"outcome {run.outcome}: crossed {str(run.crossed).lower()}, fell "
          f"{str(run.fell).lower()}, touched_by_body {str(run.touched_by_body).lower()}, "
          f"shin_contacts {run.shin_contacts}; {run.sim_time_s:.1f} s simulated in "
          f"{run.wall_time_s:.1f} s", file=out)
