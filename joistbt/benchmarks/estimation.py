"""``joistbt bench estimation``: the state estimator's drift against ground truth, per source.

Each run plays one move in the PyBullet simulation (two 1 m walks, a 90 deg turn, a 0.4 m
sidestep) or a whole
climbing mission (paper-test-1), driven by the full estimator, while its sensor log is
kept. The log is then replayed into estimators that fuse fewer sources (leg odometry
alone; legs and IMU; legs, IMU and depth), so every source set sees exactly the same
readings. The error is the relative pose error over the run's measured segment: the
estimate's motion against the true motion, per metre walked, per turn, per climb. The
depth source corrects the camera's height and tilt (see the camera table), not the
planar pose, so its planar rows match legs + IMU. Also printed: the estimator's wall time
per IMU sample and per depth frame (one core).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from joistbt import arguments as num

if TYPE_CHECKING:
    from joistbt.estimation import StateEstimator
    from joistbt.estimation.estimator import SensorReading
    from joistbt.locomotion import Motion, RobotModel
    from joistbt.perception.camera import CameraMount
    from joistbt.pose import Pose2D, StampedPose
    from joistbt.world import World

NAME = "estimation"
HELP = "estimator drift per metre, turn and climb against ground truth, per source set"

SOURCE_SETS = {"legs": ("legs",), "legs+imu": ("legs", "imu"),
               "legs+imu+depth": ("legs", "imu", "depth")}
GOALS = "goal: <= 2 % of distance and <= 1 deg per metre walked; <= 1 cm and <= 1 deg per climb"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seeds", type=num.whole(1, 1000), default=2,
                        help="runs per scenario (default 2)")
    parser.add_argument("--scenarios", default="walk,turn,sidestep,climb",
                        help="comma-separated subset of walk,turn,sidestep,climb")


@dataclass(frozen=True)
class Segment:
    """True and estimated planar poses (world x, y, yaw) at a segment's start and end."""

    true0: Pose2D
    true1: Pose2D
    est0: Pose2D
    est1: Pose2D

    def errors(self) -> tuple[float, float, float, float]:
        """(distance travelled m, turned deg, position error m, heading error deg)."""
        t = self.true1.relative_to(self.true0)
        e = self.est1.relative_to(self.est0)
        dist = math.hypot(t.x, t.y)
        pos = math.hypot(e.x - t.x, e.y - t.y)
        from joistbt.pose import wrap_angle

        head = abs(math.degrees(wrap_angle(e.yaw - t.yaw)))
        return dist, abs(math.degrees(t.yaw)), pos, head


@dataclass(frozen=True)
class Row:
    """One line of the table: a run's errors (``Segment.errors``) for one source set, and
    for a climb whether the mission climbed."""

    scenario: str
    seed: int
    sources: str
    errors: tuple[float, float, float, float]
    climbed: bool | None = None


def _empty_world(seed: int) -> World:
    from joistbt.world import Joist, load_world

    base = load_world("paper-test-1")
    # a single joist far out of the way: the floor is what the moves walk on
    return replace(base, name=f"open-floor-{seed}",
                   joists=(Joist(x=8.0, y=8.0, yaw=0.0, height=0.10, width=0.04, length=0.83),),
                   goal_x=None)


def _move(kind: str, robot: RobotModel) -> list[Motion]:
    from joistbt.locomotion import sidestep, turn, walk

    if kind == "walk":
        return [walk(robot, 1.0), walk(robot, 1.0)]
    if kind == "turn":
        return [turn(robot, math.radians(90.0))]
    return [sidestep(robot, 0.4)]


def _play(kind: str, seed: int) -> tuple[list[SensorReading], list[tuple[float, Pose2D | None]],
                                        StateEstimator, CameraMount]:
    """Run one move scenario: (sensor log, truth samples (t, Pose2D), estimator, port)."""
    from joistbt.backend import RobotPort, create_backend, ground_truth_of
    from joistbt.estimation import StateEstimator
    from joistbt.locomotion import MotionRunner, load_robot
    from joistbt.perception.camera import CameraMount

    world = _empty_world(seed)
    robot = load_robot()
    log: list[SensorReading] = []
    truth: list[tuple[float, Pose2D | None]] = []
    cam = world.camera
    mount = CameraMount(x=cam.forward, height=robot.stance.height + cam.above_body,
                        pitch=cam.pitch)
    with create_backend("pybullet", world=world, robot=robot, seed=seed) as backend:
        port = RobotPort(backend)
        est = StateEstimator(robot, mount, tap=log.append)
        runner = MotionRunner(port, robot, rate_hz=25.0)
        dt = 1.0 / 25.0

        def tick(moving: bool) -> None:
            est.update(port, moving=moving, contact=runner.planned_contact())
            gt = ground_truth_of(backend)
            truth.append((backend.now(), gt.pose if gt is not None else None))
            runner.step()
            backend.advance(dt)

        for _ in range(25):  # stand still 1 s: the gyro bias
            tick(False)
        for motion in _move(kind, robot):
            runner.submit(motion)
            while runner.busy:
                tick(True)
            for _ in range(10):
                tick(False)
    return log, truth, est, mount


def _replay(log: list[SensorReading], sources: tuple[str, ...],
            mount: CameraMount) -> list[StampedPose]:
    from joistbt.estimation import EstimatorConfig, StateEstimator
    from joistbt.estimation.estimator import Replay
    from joistbt.locomotion import load_robot

    est = StateEstimator(load_robot(), mount, EstimatorConfig(sources=sources))
    return [est.update(Replay(r), moving=r.moving, contact=r.contact) for r in log]


def _world_poses(start: Pose2D, poses: list[StampedPose]) -> list[Pose2D]:
    origin = start.compose(poses[0].pose.inverse())
    return [origin.compose(p.pose) for p in poses]


def _move_rows(kind: str, seeds: int) -> list[Row]:
    rows = []
    for seed in range(seeds):
        log, truth, _, mount = _play(kind, seed)
        start, end = truth[0][1], truth[-1][1]
        if start is None or end is None:
            raise RuntimeError(f"{kind}, seed {seed}: the simulator gave no ground truth")
        for label, sources in SOURCE_SETS.items():
            est = _world_poses(start, _replay(log, sources, mount))
            seg = Segment(start, end, est[0], est[-1])
            rows.append(Row(kind, seed, label, seg.errors()))
    return rows


def _climb_rows(seeds: int) -> list[Row]:
    """paper-test-1 as a mission; the segment runs from 0.45 m before the joist to the end."""
    from joistbt.estimation import EstimatorConfig
    from joistbt.locomotion import load_robot
    from joistbt.perception.camera import CameraMount
    from joistbt.runtime.session import RunSettings, run_mission
    from joistbt.world import load_world

    rows = []
    world = load_world("paper-test-1")
    robot = load_robot()
    cam = world.camera
    mount = CameraMount(x=cam.forward, height=robot.stance.height + cam.above_body,
                        pitch=cam.pitch)
    joist_x = world.joists[0].x
    for seed in range(seeds):
        log: list[SensorReading] = []
        result = run_mission(RunSettings(world=world, seed=seed, estimator=EstimatorConfig(),
                                         estimator_tap=log.append))
        traj = result.result["trajectory"]
        truth = [(row[0], row[1], row[2], row[3]) for row in traj]
        begin = next((i for i, row in enumerate(truth) if row[1] >= joist_x - 0.45), None)
        if begin is None:
            continue
        from joistbt.pose import Pose2D

        t0 = Pose2D(truth[begin][1], truth[begin][2], math.radians(truth[begin][3]))
        t1 = Pose2D(truth[-1][1], truth[-1][2], math.radians(truth[-1][3]))
        stamps = [row[0] for row in truth]
        start = Pose2D(world.robot.x, world.robot.y, world.robot.yaw)
        for label, sources in SOURCE_SETS.items():
            poses = _replay(log, sources, mount)
            est = _world_poses(start, poses)
            e0 = _at(stamps[begin], poses, est)
            e1 = _at(stamps[-1], poses, est)
            climbed = result.result["outcome"] == "climbed"
            rows.append(Row("climb", seed, label, Segment(t0, t1, e0, e1).errors(), climbed))
    return rows


def _at(stamp: float, poses: list[StampedPose], world_poses: list[Pose2D]) -> Pose2D:
    i = min(range(len(poses)), key=lambda k: abs(poses[k].stamp - stamp))
    return world_poses[i]


def _timing() -> tuple[float, float]:
    """Wall us per IMU sample and ms per depth frame of the full estimator (one core)."""
    import time

    import numpy as np

    from joistbt.backend import create_backend
    from joistbt.estimation import StateEstimator
    from joistbt.locomotion import load_robot
    from joistbt.perception.camera import CameraMount

    robot = load_robot()
    with create_backend("pybullet", world="paper-test-1", robot=robot, seed=0) as backend:
        backend.advance(1.5)
        samples = backend.imu_samples()
        frame = backend.depth_frame()
        state = backend.joint_state()
    est = StateEstimator(robot, CameraMount())
    for s in samples[:5]:
        est.attitude.update(s)
    t0 = time.perf_counter()
    n = 0
    for _ in range(20):
        for s in samples:
            est.attitude.update(s, still=False)
            n += 1
    imu_us = (time.perf_counter() - t0) / max(n, 1) * 1e6
    est.legs.update(np.asarray(state.positions))
    frame_ms = math.nan
    if frame is not None:
        t0 = time.perf_counter()
        for _ in range(20):
            est.camera_pose(frame)
        frame_ms = (time.perf_counter() - t0) / 20 * 1e3
    return imu_us, frame_ms


def run(args: argparse.Namespace) -> int:
    kinds = [k.strip() for k in args.scenarios.split(",") if k.strip()]
    rows: list[Row] = []
    for kind in kinds:
        if kind == "climb":
            rows += _climb_rows(args.seeds)
        elif kind in ("walk", "turn", "sidestep"):
            rows += _move_rows(kind, args.seeds)
        else:
            print(f"unknown scenario {kind!r} (expected walk, turn, sidestep, climb)")
            return 2
    print("scenario  seed  sources          moved m  turned deg  pos err cm  head err deg"
          "  pos %   head deg/m")
    for row in rows:
        dist, turned, pos, head = row.errors
        per_m = f"{pos / dist * 100:6.2f}" if dist > 0.2 else "     -"
        head_m = f"{head / dist:6.2f}" if dist > 0.2 else "     -"
        extra = "" if row.climbed is None else ("  climbed" if row.climbed else "  NOT climbed")
        print(f"{row.scenario:8s}  {row.seed:4d}  {row.sources:15s}  {dist:7.3f}  "
              f"{turned:10.1f}  {pos * 100:10.2f}  {head:12.2f}  {per_m}  {head_m}{extra}")
    print(GOALS)
    imu_us, frame_ms = _timing()
    print(f"estimator cost: {imu_us:.1f} us per IMU sample, {frame_ms:.2f} ms per depth frame "
          f"(goal <= 50 us, <= 2 ms)")
    return 0
