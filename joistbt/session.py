"""One mission run end to end: load the mission and world, open the backend, build the
state estimator, the perception pipeline and the context, tick the tree, and assemble the
result.

Robot-side code (estimator, pipeline, leaves, runner) is handed a ``RobotPort``: the
backend's sensing and actuation, with no way to its ground truth. Only this module and
the recorder read the truth, to judge and record the run.

``joistbt run``, the tests and ``joistbt bench mission`` all go through ``run_mission``,
so what is measured and asserted is exactly what a person runs.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import py_trees

from joistbt.backend import RobotPort, create_backend, ground_truth_of
from joistbt.behaviours.context import MissionContext
from joistbt.behaviours.moves import LocomotionMoves
from joistbt.behaviours.pipeline import PerceptionPipeline
from joistbt.estimation import EstimatorConfig, StateEstimator
from joistbt.execution import MissionExecutor, RunReport
from joistbt.locomotion import MotionRunner, load_robot
from joistbt.mission.loader import load_mission
from joistbt.perception import DetectorConfig, JoistDetector
from joistbt.perception.camera import CameraMount
from joistbt.pose import Pose2D
from joistbt.record import RunRecorder, result_json, true_near_face, write_json
from joistbt.world import World, load_world

DEFAULT_MISSION = "trees/cross_joist.yaml"
DEFAULT_WORLD = "paper-test-1"
DEFAULT_BACKEND = "pybullet"

# Mission parameters the run itself reads (besides those its leaves take through `$name`).
DETECTOR_PARAMETERS = {"crop_forward": "forward", "min_line_height": "min_line_height"}
TRAJECTORY_PERIOD_S = 0.25  # result["trajectory"]: [t, true x, y, yaw_deg, estimated x, y, yaw_deg]


@dataclass
class RunSettings:
    """What ``joistbt run`` is asked to do."""

    mission: str | Path = DEFAULT_MISSION
    world: str | Path | World = DEFAULT_WORLD
    backend: str = DEFAULT_BACKEND
    gui: bool = False
    overrides: Mapping[str, Any] = field(default_factory=dict)
    seed: int = 0
    rate_hz: float = 25.0
    time_limit_s: float = 400.0
    record_dir: Path | None = None
    result_path: Path | None = None
    record_frames: bool = True
    record_gif: bool = True
    backend_options: dict[str, Any] = field(default_factory=dict)
    detector: dict[str, Any] = field(default_factory=dict)  # DetectorConfig fields to override
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    estimator_tap: Callable[[Any], None] | None = None  # sees every period's sensor readings


@dataclass
class RunResult:
    """The run's report and its result JSON (the contract's object)."""

    report: RunReport
    result: dict[str, Any]


def detector_config(parameters: Mapping[str, Any], camera_x: float,
                    overrides: Mapping[str, Any] | None = None) -> DetectorConfig:
    """The report's detector, with the mission's crop_forward / min_line_height when declared
    and any explicit DetectorConfig field overrides (Test 7's 3.0 m crop)."""
    given = {field_: float(parameters[name]) for name, field_ in DETECTOR_PARAMETERS.items()
             if name in parameters}
    given.update(overrides or {})
    return DetectorConfig(camera_x=camera_x, **given)


def run_mission(settings: RunSettings,
                on_tick: Callable[[MissionExecutor], None] | None = None) -> RunResult:
    """Run one mission against one backend and world; bad input raises JoistbtError first."""
    mission = load_mission(settings.mission, dict(settings.overrides))
    world = load_world(settings.world)
    robot = load_robot()
    backend = create_backend(settings.backend, world=world, robot=robot, gui=settings.gui,
                             seed=settings.seed, **settings.backend_options)
    py_trees.blackboard.Blackboard.clear()
    root = mission.build()
    wall0 = time.perf_counter()
    with backend:
        cam = world.camera
        mount = CameraMount(x=cam.forward, height=robot.stance.height + cam.above_body,
                            pitch=cam.pitch)
        detector = JoistDetector(detector_config(mission.parameters, cam.forward,
                                                   settings.detector))
        port = RobotPort(backend)
        runner = MotionRunner(port, robot, rate_hz=settings.rate_hz)
        recorder = (RunRecorder(settings.record_dir, root, backend,
                                frames=settings.record_frames, gif=settings.record_gif)
                    if settings.record_dir is not None else None)
        truths: dict[float, Any] = {}
        estimator = StateEstimator(robot, mount, settings.estimator, tap=settings.estimator_tap)
        pipeline = PerceptionPipeline(port, detector, estimator, mount)

        def on_frame(frame: Any, analysis: Any, pose: Any) -> None:
            if analysis is not None and analysis.estimate is not None:
                gt = ground_truth_of(backend)
                if gt is not None:
                    truths[frame.stamp] = _matching_truth(world, gt.pose, pipeline)
            if recorder is not None:
                recorder.on_frame(frame, analysis, pose)

        pipeline.on_frame = on_frame
        start = Pose2D(world.robot.x, world.robot.y, world.robot.yaw)
        ctx = MissionContext(backend=port, robot=robot, runner=runner, perception=pipeline,
                             estimator=estimator, moves=LocomotionMoves(robot, runner),
                             mount=mount,
                             goal_x=world.goal_x, start_pose=start)

        trajectory: list[list[Any]] = []
        next_sample = [0.0]

        def tick(executor: MissionExecutor) -> None:
            if recorder is not None:
                recorder.on_tick(executor)
            t = backend.now()
            if t >= next_sample[0]:
                next_sample[0] = t + TRAJECTORY_PERIOD_S
                trajectory.append(_trajectory_sample(t, backend, ctx))
            if on_tick is not None:
                on_tick(executor)

        if recorder is not None:
            recorder.start({"mission": mission.name, "world": world.name,
                            "backend": settings.backend, "parameters": dict(mission.parameters)})
        executor = MissionExecutor(root, ctx, backend, rate_hz=settings.rate_hz,
                                   time_limit_s=settings.time_limit_s, on_tick=tick)
        report = executor.run()
        report.wall_time_s = time.perf_counter() - wall0
        truth = ground_truth_of(backend)
        final = truth.pose if truth is not None else ctx.world_pose(estimator.latest())
        stats = pipeline.stats
        result = result_json(
            mission=mission.name, world=world.name, backend=settings.backend, report=report,
            detections=stats.detections_log, truth=truth, final_pose=final, truths=truths,
            extras={"outcomes": list(ctx.outcomes), "faults": report.faults,
                    "ticks": report.ticks,
                    "tick_overhead_ms": round(report.tick_overhead_s * 1e3, 4),
                    "planning_wall_s": round(report.planning_wall_s, 3),
                    "estimator": estimator_errors(trajectory),
                    "sensor_problems": [str(p) for p in estimator.problems()],
                    "perception": {"frames": stats.frames, "unpaired": stats.unpaired,
                                   "detections": stats.detections,
                                   "detect_wall_s": round(stats.detect_time_s, 3)},
                    "parameters": dict(mission.parameters),
                    "backend_timing_s": _backend_timing(backend),
                    "trajectory": trajectory})
        if recorder is not None:
            recorder.finish(result)
    if settings.result_path is not None:
        write_json(Path(settings.result_path), result)
    return RunResult(report, result)


def _backend_timing(backend: Any) -> dict[str, float]:
    """The simulator's wall-time counters (a dict ``timing``), rounded; {} for others."""
    timing = getattr(backend, "timing", None)
    return {k: round(v, 3) for k, v in timing.items()} if isinstance(timing, dict) else {}


def estimator_errors(trajectory: list[list[Any]]) -> dict[str, float | None]:
    """The estimate's final and worst position (m) and heading (deg) error against ground
    truth over the trajectory samples (None without ground truth)."""
    pos, head = [], []
    for row in trajectory:
        if row[1] is None or row[4] is None:
            continue
        pos.append(math.hypot(row[4] - row[1], row[5] - row[2]))
        head.append(abs((row[6] - row[3] + 180.0) % 360.0 - 180.0))
    if not pos:
        return {"final_position_m": None, "worst_position_m": None,
                "final_heading_deg": None, "worst_heading_deg": None}
    return {"final_position_m": round(pos[-1], 4), "worst_position_m": round(max(pos), 4),
            "final_heading_deg": round(head[-1], 2), "worst_heading_deg": round(max(head), 2)}


def _trajectory_sample(t: float, backend: Any, ctx: MissionContext) -> list[Any]:
    """[t, true x, true y, true yaw_deg, estimated x, y, yaw_deg] (world frame; None if unknown)."""
    gt = ground_truth_of(backend)
    odo = ctx.world_pose(ctx.estimator.latest())
    row: list[Any] = [round(t, 3)]
    for pose in (gt.pose if gt is not None else None, odo):
        row += ([round(pose.x, 4), round(pose.y, 4), round(pose.yaw_deg, 2)] if pose is not None
                else [None, None, None])
    return row


def _matching_truth(world: World, pose: Pose2D, pipeline: PerceptionPipeline) -> dict[str, Any]:
    """The true near face the newest detection most likely saw (closest in distance and yaw)."""
    det = pipeline.stats.detections_log[-1] if pipeline.stats.detections_log else None
    faces = [f for f in true_near_face(world, pose) if f["distance"] > -0.05]
    if not faces:
        return {}
    if det is None:
        best = min(faces, key=lambda f: f["distance"])
    else:
        est = det.compensated
        best = min(faces, key=lambda f: abs(f["distance"] - est.distance)
                   + 0.01 * abs(f["yaw_deg"] - est.yaw_deg))
    return {k: round(v, 4) if isinstance(v, float) and math.isfinite(v) else v
            for k, v in best.items()}
