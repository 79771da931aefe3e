"""``joistbt bench estimation``: the state estimator's drift against ground truth, per source.

Each run plays one move in the PyBullet simulation or a whole climbing mission
(paper-test-1), driven by the full estimator, while its sensor log is kept (the readings of
every period and the depth frames handed to the estimator, as the perception pipeline hands
them). The moves: two 1 m walks, a 90 deg turn and a 0.4 m sidestep on an open floor (a
bare floor: nothing in view fixes x, y or yaw); a 0.5 m walk toward paper-test-1's joist,
in view all the way (``approach``: x is fixed, y along the joist is not); and the two 1 m
walks past boxes and posts beside the path (``clutter``: x, y and yaw fixed). The log is
then replayed into estimators that fuse fewer sources (leg odometry alone; legs and IMU;
legs, IMU and depth), so every source set sees exactly the same readings. The error is the
relative pose error over the run's measured segment: the estimate's motion against the
true motion, per metre walked, per turn, per climb. Also printed: the estimator's wall time
per IMU sample and per depth frame (one core; the frames' is the mean over every replayed
frame of the full estimator, and per scenario).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from joistbt import arguments as num

if TYPE_CHECKING:
    from joistbt.estimation import StateEstimator
    from joistbt.estimation.estimator import EstimatorStats, SensorReading
    from joistbt.locomotion import Motion, RobotModel
    from joistbt.perception.camera import CameraMount
    from joistbt.pose import Pose2D, StampedPose
    from joistbt.world import World

NAME = "estimation"
HELP = "estimator drift per metre, turn and climb against ground truth, per source set"

SOURCE_SETS = {"legs": ("legs",), "legs+imu": ("legs", "imu"),
               "legs+imu+depth": ("legs", "imu", "depth")}
SCENARIOS = ("walk", "turn", "sidestep", "approach", "clutter", "climb")
GOALS = "goal: <= 2 % of distance and <= 1 deg per metre walked; <= 1 cm and <= 1 deg per climb"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seeds", type=num.whole(1, 1000), default=2,
                        help="runs per scenario (default 2)")
    parser.add_argument("--scenarios", default=",".join(SCENARIOS),
                        help=f"comma-separated subset of {','.join(SCENARIOS)}")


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


def _clutter_world(seed: int) -> World:
    from joistbt.world import Clutter

    # the open floor with boxes and posts beside the path (|y| >= 0.38 m, clear of the feet)
    # and in view over the whole walk: things that fix x, y and yaw
    box, post = "box", "cylinder"
    things = (Clutter(box, 1.0, 0.45, math.radians(30), (0.20, 0.10, 0.08)),
              Clutter(post, 1.5, -0.45, radius=0.05, height=0.10),
              Clutter(box, 2.0, 0.50, math.radians(-20), (0.25, 0.12, 0.10)),
              Clutter(post, 2.5, -0.50, radius=0.06, height=0.12),
              Clutter(box, 3.0, 0.45, math.radians(45), (0.20, 0.20, 0.08)),
              Clutter(post, 3.5, -0.45, radius=0.05, height=0.10))
    return replace(_empty_world(seed), name=f"clutter-{seed}", clutter=things)


def _approach_world(seed: int) -> World:
    from joistbt.world import load_world

    # paper-test-1's joist 1.0 m ahead, in view all the way: what the approach walks toward
    return replace(load_world("paper-test-1"), name=f"approach-{seed}", goal_x=None)


def _move(kind: str, robot: RobotModel) -> list[Motion]:
    from joistbt.locomotion import sidestep, turn, walk

    if kind in ("walk", "clutter"):
        return [walk(robot, 1.0), walk(robot, 1.0)]
    if kind == "approach":
        return [walk(robot, 0.5)]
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
    from joistbt.runtime.execution import CALIBRATE_S

    world = {"approach": _approach_world, "clutter": _clutter_world}.get(kind, _empty_world)(seed)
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
        last_frame = [-math.inf]

        def tick(moving: bool) -> None:
            est.update(port, moving=moving, contact=runner.planned_contact())
            frame = port.depth_frame()  # as the perception pipeline asks for each new frame
            if frame is not None and frame.stamp > last_frame[0]:
                last_frame[0] = frame.stamp
                est.camera_pose(frame)
            gt = ground_truth_of(backend)
            truth.append((backend.now(), gt.pose if gt is not None else None))
            runner.step()
            backend.advance(dt)

        for _ in range(round(CALIBRATE_S * 25)):  # stand still as a mission does: the gyro bias
            tick(False)
        for motion in _move(kind, robot):
            runner.submit(motion)
            while runner.busy:
                tick(True)
            for _ in range(10):
                tick(False)
    return log, truth, est, mount


def _replay(log: list[SensorReading], sources: tuple[str, ...], mount: CameraMount,
            costs: list[tuple[str, EstimatorStats]] | None = None, kind: str = ""
            ) -> list[StampedPose]:
    """The pose stream of an estimator fusing ``sources`` fed ``log``; its wall time per
    depth frame is added to ``costs`` under ``kind`` when it fuses every source."""
    from joistbt.estimation import SOURCES, EstimatorConfig, StateEstimator
    from joistbt.estimation.estimator import Replay
    from joistbt.locomotion import load_robot

    est = StateEstimator(load_robot(), mount, EstimatorConfig(sources=sources))
    poses = []
    for r in log:
        if est.uses_depth:
            for frame in r.frames:  # handed over after the period before, as in the run
                est.camera_pose(frame)
        poses.append(est.update(Replay(r), moving=r.moving, contact=r.contact))
    if costs is not None and set(sources) == set(SOURCES):
        costs.append((kind, est.stats))
    return poses


def _world_poses(start: Pose2D, poses: list[StampedPose]) -> list[Pose2D]:
    origin = start.compose(poses[0].pose.inverse())
    return [origin.compose(p.pose) for p in poses]


def _move_rows(kind: str, seeds: int, costs: list[tuple[str, EstimatorStats]]) -> list[Row]:
    rows = []
    for seed in range(seeds):
        log, truth, _, mount = _play(kind, seed)
        start, end = truth[0][1], truth[-1][1]
        if start is None or end is None:
            raise RuntimeError(f"{kind}, seed {seed}: the simulator gave no ground truth")
        for label, sources in SOURCE_SETS.items():
            est = _world_poses(start, _replay(log, sources, mount, costs, kind))
            seg = Segment(start, end, est[0], est[-1])
            rows.append(Row(kind, seed, label, seg.errors()))
    return rows


def _climb_rows(seeds: int, costs: list[tuple[str, EstimatorStats]]) -> list[Row]:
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
            poses = _replay(log, sources, mount, costs, "climb")
            est = _world_poses(start, poses)
            e0 = _at(stamps[begin], poses, est)
            e1 = _at(stamps[-1], poses, est)
            climbed = result.result["outcome"] == "climbed"
            rows.append(Row("climb", seed, label, Segment(t0, t1, e0, e1).errors(), climbed))
    return rows


def _at(stamp: float, poses: list[StampedPose], world_poses: list[Pose2D]) -> Pose2D:
    i = min(range(len(poses)), key=lambda k: abs(poses[k].stamp - stamp))
    return world_poses[i]


def _imu_timing() -> float:
    """Wall us per IMU sample of the attitude filter (one core)."""
    import time

    from joistbt.backend import create_backend
    from joistbt.estimation import StateEstimator
    from joistbt.locomotion import load_robot
    from joistbt.perception.camera import CameraMount

    robot = load_robot()
    with create_backend("pybullet", world="paper-test-1", robot=robot, seed=0) as backend:
        backend.advance(1.5)
        samples = backend.imu_samples()
    est = StateEstimator(robot, CameraMount())
    for s in samples[:5]:
        est.attitude.update(s)
    t0 = time.perf_counter()
    n = 0
    for _ in range(20):
        for s in samples:
            est.attitude.update(s, still=False)
            n += 1
    return (time.perf_counter() - t0) / max(n, 1) * 1e6


def _frame_cost(costs: list[tuple[str, EstimatorStats]]) -> str:
    """Mean wall ms per depth frame of the full estimator over all runs, and per scenario."""
    total = sum(st.frames for _, st in costs)
    if not total:
        return "no depth frames"
    mean = sum(st.frame_wall_s for _, st in costs) / total * 1e3
    by_kind: dict[str, list[EstimatorStats]] = {}
    for kind, st in costs:
        by_kind.setdefault(kind, []).append(st)
    parts = [f"{kind} {sum(st.frame_wall_s for st in sts) / sum(st.frames for st in sts) * 1e3:.2f}"
             for kind, sts in by_kind.items() if sum(st.frames for st in sts)]
    return f"{mean:.2f} ms per depth frame ({', '.join(parts)})"


def run(args: argparse.Namespace) -> int:
    kinds = [k.strip() for k in args.scenarios.split(",") if k.strip()]
    rows: list[Row] = []
    costs: list[tuple[str, EstimatorStats]] = []
    for kind in kinds:
        if kind == "climb":
            rows += _climb_rows(args.seeds, costs)
        elif kind in SCENARIOS:
            rows += _move_rows(kind, args.seeds, costs)
        else:
            print(f"unknown scenario {kind!r} (expected {', '.join(SCENARIOS)})")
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
    print(f"estimator cost: {_imu_timing():.1f} us per IMU sample, {_frame_cost(costs)} "
          f"(goal <= 50 us, <= 2 ms)")
    return 0
