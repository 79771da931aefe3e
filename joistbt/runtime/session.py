"""One mission run end to end: load the mission and world, open the backend (a real robot
then stands up), build the state estimator, the perception pipeline and the context, tick
the tree, and assemble the result.

Robot-side code (estimator, pipeline, leaves, runner) is handed a ``RobotPort``: the
backend's sensing and actuation, with no way to its ground truth. Only this module and
the recorder read the truth, to judge and record the run.

``joistbt run``, the tests and ``joistbt bench mission`` all go through ``run_mission``,
so what is measured and asserted is exactly what a person runs.
"""

from __future__ import annotations

import contextlib
import math
import sys
import time
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import py_trees
from py_trees.common import Status

from joistbt import signals
from joistbt.backend import RobotPort, create_backend, ground_truth_of
from joistbt.errors import JoistbtError, Mark, Problem, SourceError
from joistbt.estimation import EstimatorConfig, StateEstimator
from joistbt.locomotion import MotionRunner, PoseParams, load_robot
from joistbt.mission.loader import load_mission
from joistbt.mission.runparams import RUN_PARAMETERS
from joistbt.mission.shipped import DEFAULT_MISSION as SHIPPED_DEFAULT
from joistbt.perception import DetectorConfig, JoistDetector
from joistbt.perception.camera import CameraMount
from joistbt.pose import Pose2D
from joistbt.record import (
    motions_json,
    open_recorders,
    result_json,
    true_near_face,
    write_json,
)
from joistbt.runtime.context import MissionContext
from joistbt.runtime.execution import MissionExecutor, RunReport
from joistbt.runtime.moves import LocomotionMoves
from joistbt.runtime.pipeline import PerceptionPipeline
from joistbt.runtime.shutdown import opened
from joistbt.signals import signal_name
from joistbt.world import World, load_world

DEFAULT_MISSION = SHIPPED_DEFAULT  # the shipped cross_joist, found from any folder
DEFAULT_WORLD = "paper-test-1"
DEFAULT_BACKEND = "pybullet"

# Mission parameters the run itself reads (besides those its leaves take through `$name`):
# the DetectorConfig field each sets, within the range of joistbt.mission.runparams (the
# same rule the loader applies to declarations and --set).
DETECTOR_PARAMETERS: dict[str, tuple[str, float, float]] = {
    name: (field_, cast(float, RUN_PARAMETERS[name].minimum),
           cast(float, RUN_PARAMETERS[name].maximum))
    for name, field_ in (("crop_forward", "forward"), ("min_line_height", "min_line_height"))}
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
    record_frames: bool = True  # with record_dir: figures of every frames_every-th frame
    record_gif: bool = True  # with record_dir: run.gif
    rrd_path: Path | None = None  # the rerun recording (record_dir/run.rrd when not given)
    view: str | None = None  # stream to a live viewer: "" on this machine, or a viewer's URL
    frames_every: int = 1
    frames_dir: Path | None = None  # figures of every frames_every-th frame, besides record_dir
    gif_path: Path | None = None  # a GIF from a third-person camera, besides record_dir
    backend_options: dict[str, Any] = field(default_factory=dict)
    pose_params: PoseParams | None = None  # a real robot's start-up stand and stop-signal sit
    detector: dict[str, Any] = field(default_factory=dict)  # DetectorConfig fields to override
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    estimator_tap: Callable[[Any], None] | None = None  # sees every period's sensor readings


@dataclass
class RunResult:
    """The run's report and its result JSON (the contract's object)."""

    report: RunReport
    result: dict[str, Any]


def detector_config(parameters: Mapping[str, Any], camera_x: float,
                    overrides: Mapping[str, Any] | None = None,
                    marks: Mapping[str, Mark] | None = None,
                    from_set: Collection[str] = ()) -> DetectorConfig:
    """The report's detector, with the mission's crop_forward / min_line_height when declared
    and any explicit DetectorConfig field overrides (Test 7's 3.0 m crop).

    Each mission value must be a finite number in its DETECTOR_PARAMETERS range, checked
    here before anything runs; a bad one is an error at its declaration (``marks``) or
    naming ``--set`` when it came from there (``from_set``)."""
    given: dict[str, Any] = {}
    problems = []
    for name, (field_, low, high) in DETECTOR_PARAMETERS.items():
        if name not in parameters:
            continue
        value = parameters[name]
        ok = (isinstance(value, (int, float)) and not isinstance(value, bool)
              and math.isfinite(value) and low <= value <= high)
        if ok:
            given[field_] = float(value)
            continue
        what = (f"{name}: the run's joist detector takes a number from {low} to {high} m, "
                f"found {value!r}")
        if name in from_set or marks is None or name not in marks:
            raise JoistbtError(f"--set {what}" if name in from_set else what)
        problems.append(Problem(marks[name], what))
    if problems:
        raise SourceError(problems)
    given.update(overrides or {})
    return DetectorConfig(camera_x=camera_x, **given)


def run_mission(settings: RunSettings,
                on_tick: Callable[[MissionExecutor], None] | None = None) -> RunResult:
    """Run one mission against one backend and world; bad input raises JoistbtError first.
    A run ended by a stop signal raises ``joistbt.signals.Interrupted`` (a KeyboardInterrupt)
    once the robot is safe and the result written; its ``run`` is the RunResult."""
    mission = load_mission(settings.mission, dict(settings.overrides))
    world = load_world(settings.world)
    detector_settings = detector_config(
        mission.parameters, world.camera.forward, settings.detector,
        marks={n: d.mark for n, d in mission.declarations.items()},
        from_set=tuple(settings.overrides))
    robot = load_robot()
    backend = create_backend(settings.backend, world=world, robot=robot, gui=settings.gui,
                             seed=settings.seed, **settings.backend_options)
    py_trees.blackboard.Blackboard.clear()
    root = mission.build()
    wall0 = time.perf_counter()
    outcome = _ResultWriter(settings, mission.name, world.name, wall0)
    recorder = open_recorders(settings, root=root, backend=backend, world=world, robot=robot)
    with outcome, opened(backend, robot, settings.pose_params), recorder:  # the result is
        # written on every way out, the recording closed first, then the backend (a real
        # robot stands up once open, and sits down on a stop signal)
        cam = world.camera
        mount = CameraMount(x=cam.forward, height=robot.stance.height + cam.above_body,
                            pitch=cam.pitch)
        detector = JoistDetector(detector_settings)
        port = RobotPort(backend)
        runner = MotionRunner(port, robot, rate_hz=settings.rate_hz)
        truths: dict[float, Any] = {}
        estimator = StateEstimator(robot, mount, settings.estimator, tap=settings.estimator_tap)
        pipeline = PerceptionPipeline(port, detector, recorder.tap(estimator), mount)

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
                                   time_limit_s=settings.time_limit_s, on_tick=tick,
                                   pose_params=settings.pose_params)
        report = executor.run()
        outcome.finished(report)  # the robot is safe: from here a stop signal waits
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
                    "motions": motions_json(ctx.runner.played),
                    "estimator": estimator_errors(trajectory),
                    "sensor_problems": [str(p) for p in estimator.problems()],
                    "perception": {"frames": stats.frames, "unpaired": stats.unpaired,
                                   "detections": stats.detections,
                                   "unconfirmed": stats.unconfirmed,
                                   "tracks": [tr.summary() for tr in pipeline.tracks.tracks],
                                   "detect_wall_s": round(stats.detect_time_s, 3)},
                    "parameters": dict(mission.parameters),
                    "backend_timing_s": _backend_timing(backend),
                    "signal": signal_name(report.signal) if report.signal else None,
                    "trajectory": trajectory},
            start=start, goal_x=world.goal_x)
        outcome.result = result
        if recorder is not None:
            recorder.finish(result)
    return RunResult(report, result)


class ResultNotWritten(JoistbtError):
    """``--result`` could not be written at the end of a run; ``run`` holds what was."""

    exit_code = 1

    def __init__(self, message: str, run: RunResult | None) -> None:
        super().__init__(message)
        self.run = run


def interrupted_run(stop: signals.Interrupted) -> RunResult | None:
    """The run a stop signal ended, as ``run_mission`` attached it to the signal."""
    return stop.run if isinstance(stop.run, RunResult) else None


class _ResultWriter:
    """Writes the result JSON however the run ends: finished, by a fault, an error or a stop
    signal (then a result saying so, status FAILURE or INVALID); only input refused before
    the mission ran (exit 2) leaves none. From ``finished()`` on, a stop signal waits until
    the records and the result are written (joistbt.signals); a run a stop signal ended
    then raises it on (``Interrupted`` with ``.run``), so whatever called it stops too."""

    def __init__(self, settings: RunSettings, mission: str, world: str, wall0: float) -> None:
        self.settings = settings
        self.mission, self.world, self.wall0 = mission, world, wall0
        self.report: RunReport | None = None
        self.result: dict[str, Any] | None = None
        self._waiting = contextlib.ExitStack()

    def finished(self, report: RunReport) -> None:
        self.report = report
        self._waiting.enter_context(signals.deferred())

    def __enter__(self) -> _ResultWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: Any) -> None:
        self._waiting.enter_context(signals.deferred())
        try:
            self._write(exc)
        finally:
            try:
                self._waiting.close()  # a signal that came while writing is raised now
            except signals.Interrupted as sig:
                if exc is None and self.report is not None and self.result is not None:
                    sig.run = RunResult(self.report, self.result)
                raise
        if exc is None and self.report is not None and self.report.signal:
            # the run ended on a stop signal, safely and written: the caller stops too
            # (``run`` prints the summary from ``.run``; a batch of runs ends here)
            stop = signals.Interrupted(self.report.signal)
            stop.run = RunResult(self.report, self.result or {})
            raise stop

    def _write(self, exc: BaseException | None) -> None:
        path = self.settings.result_path
        if path is None:
            return
        if self.result is None:
            bad_input = isinstance(exc, JoistbtError) and exc.exit_code == 2
            if exc is None or (bad_input and self.report is None):
                return  # refused input (a port that does not exist, say): nothing ran
            self.result = self._failed(exc)
        try:
            write_json(Path(path), self.result)
        except OSError as err:
            message = f"--result {path}: cannot write the result: {err.strerror or err}"
            if exc is not None:  # the error under way is the one to report; say this too
                print(f"joistbt run: {message}", file=sys.stderr)
                return
            run = RunResult(self.report, self.result) if self.report is not None else None
            raise ResultNotWritten(message, run) from None

    def _failed(self, exc: BaseException) -> dict[str, Any]:
        """The result of a run that ended by an exception before its result was assembled."""
        stage = "before its result was assembled" if self.report else "before the mission ran"
        if isinstance(exc, KeyboardInterrupt):
            status = Status.INVALID
            reason = f"interrupted ({signals.describe(signals.signum_of(exc))}) {stage}"
        else:
            status = Status.FAILURE
            what = str(exc) if isinstance(exc, JoistbtError) else f"{type(exc).__name__}: {exc}"
            reason = f"error {stage}: {what}"
        wall = time.perf_counter() - self.wall0
        report = RunReport(status=status, outcome="stopped", reason=reason, sim_time_s=None,
                           wall_time_s=wall, ticks=0, tick_wall_s=0.0, perception_wall_s=0.0)
        return result_json(mission=self.mission, world=self.world,
                           backend=self.settings.backend, report=report, detections=[],
                           truth=None, final_pose=None,
                           extras={"faults": [str(f) for f in getattr(exc, "faults", [])],
                                   "signal": (signals.signal_name(signals.signum_of(exc))
                                              if isinstance(exc, KeyboardInterrupt) else None)})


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
    odo = ctx.world_pose(ctx.estimator.latest() if ctx.estimator is not None else None)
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
