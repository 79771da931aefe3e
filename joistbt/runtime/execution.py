"""The tick loop: one control period is estimator update, tree tick, runner step, advance.

Before the first tick the robot stands still for ``calibrate_s`` while the estimator
learns the gyro's bias. Safety lives here, outside any leaf: a backend fault (servo
overload, overheating) or a lost sensor (the estimator's problems: IMU stalled or NaN,
joint positions no longer updating) halts the tree and holds every joint; the
simulated-time limit stops a mission that never ends; Ctrl-C, SIGTERM or SIGHUP stops the
tree, holds the robot (a real robot then sits and turns its torque off:
``joistbt.runtime.shutdown``) and ends the run INVALID with the reason. Knows py_trees
only through the tree's root.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import py_trees
from py_trees.common import Status

from joistbt.backend import Backend
from joistbt.behaviours import keys
from joistbt.behaviours.base import StatefulAction
from joistbt.locomotion import PoseParams
from joistbt.runtime.context import MissionContext, leaf_context
from joistbt.runtime.shutdown import safe_stop
from joistbt.signals import describe, signum_of

# s standing still before the first tick: the gyro's bias is averaged over the last 2.7 s
# of it (noise 0.014 deg/s/sqrt(Hz): a 0.009 deg/s residual, 0.8 deg of heading in 90 s)
CALIBRATE_S = 3.0


@dataclass
class RunReport:
    """How a mission run ended and what it cost."""

    status: Status
    outcome: str
    reason: str
    sim_time_s: float | None  # None: the run ended before its backend kept time
    wall_time_s: float
    ticks: int
    tick_wall_s: float  # wall time inside tree ticks (perception update included)
    perception_wall_s: float  # of that, the perception pipeline's share
    planning_wall_s: float = 0.0  # and the motion planners' share (leaves planning moves)
    faults: list[str] = field(default_factory=list)
    signal: int | None = None  # the stop signal that interrupted the run (2, 15, 1), if any

    @property
    def tick_overhead_s(self) -> float:
        """Mean wall time of one tree tick without perception and motion planning (the tree's
        own cost: composites, conditions, blackboard, leaf bookkeeping)."""
        own = self.tick_wall_s - self.perception_wall_s - self.planning_wall_s
        return own / self.ticks if self.ticks else 0.0


def running_leaf(root: py_trees.behaviour.Behaviour) -> py_trees.behaviour.Behaviour | None:
    """The deepest RUNNING leaf other than the every-tick perception update."""
    found = None
    for node in root.iterate():
        if (node.status == Status.RUNNING and not node.children
                and type(node).__name__ != "UpdatePerception"):
            found = node
    return found


def raising_node(exc: BaseException) -> str:
    """The name of the innermost behaviour whose method was running when ``exc`` was raised."""
    name, tb = "the tree", exc.__traceback__
    while tb is not None:
        owner = tb.tb_frame.f_locals.get("self")
        if isinstance(owner, py_trees.behaviour.Behaviour):
            name = owner.name
        tb = tb.tb_next
    return name


class MissionExecutor:
    """Ticks a mission tree against a backend until it finishes, faults, times out or is stopped.

    ``on_tick(executor)`` is called after every tick (recording, live status).
    """

    def __init__(self, root: py_trees.behaviour.Behaviour, context: MissionContext,
                 backend: Backend,
                 rate_hz: float = 25.0, time_limit_s: float = 600.0, settle_s: float = 1.0,
                 calibrate_s: float = CALIBRATE_S,
                 on_tick: Callable[[MissionExecutor], None] | None = None,
                 pose_params: PoseParams | None = None) -> None:
        """``backend`` is the Backend itself (the loop owns time: ``advance``); the leaves
        reach the robot only through ``context``. ``pose_params``: the speeds of a real
        robot's sit-down after a stop signal (None: ``PoseParams()``)."""
        if rate_hz <= 0:
            raise ValueError(f"control rate must be positive, found {rate_hz}")
        self.root = root
        self.context = context
        self.backend = backend
        self.calibrate_s = calibrate_s
        self.dt = 1.0 / rate_hz
        self.time_limit_s = time_limit_s
        self.settle_s = settle_s
        self.on_tick = on_tick
        self.pose_params = pose_params
        self.ticks = 0
        self.tick_wall_s = 0.0
        self._setup_done = False
        self.blackboard = py_trees.blackboard.Client(name="executor")
        self.blackboard.register_key(key=keys.OUTCOME.key, access=py_trees.common.Access.READ)

    def setup(self) -> None:
        """Hand the context to every leaf (``tree.setup(context=...)``)."""
        if not self._setup_done:
            for node in self.root.iterate():
                node.setup(context=leaf_context(self.context))
            self._setup_done = True

    def outcome(self, default: str) -> str:
        if self.blackboard.exists(keys.OUTCOME.key):
            value = self.blackboard.get(keys.OUTCOME.key)
            if value:
                return str(value)
        return default

    def run(self) -> RunReport:
        """Tick until the root finishes; always leaves the robot standing still."""
        self.setup()
        backend, runner = self.backend, self.context.runner
        estimator, port = self.context.estimator, self.context.backend
        t_start, wall_start = backend.now(), time.perf_counter()
        status, reason, faults = Status.INVALID, "", []
        interrupted_by: int | None = None
        try:
            if estimator is not None:  # stand still while the estimator learns the gyro bias
                end = backend.now() + self.calibrate_s
                while backend.now() < end - 1e-9:
                    estimator.update(port, moving=False)
                    backend.advance(self.dt)
            t_ticks = backend.now()  # the time limit counts the tree's ticks, not calibration
            while True:
                faults = [str(f) for f in backend.faults()]
                if faults:
                    self._halt()
                    status, reason = Status.FAILURE, "backend fault: " + "; ".join(faults)
                    break
                if estimator is not None:
                    estimator.update(port, moving=runner.busy,
                                     contact=runner.planned_contact())
                problems = [str(p) for p in estimator.problems()] if estimator is not None else []
                if problems:
                    self._halt()
                    faults = problems
                    status, reason = Status.FAILURE, "sensor lost: " + "; ".join(problems)
                    break
                w0 = time.perf_counter()
                try:
                    self.root.tick_once()
                except Exception as exc:  # a leaf's bug: stop the robot, say which leaf
                    self._halt()
                    status = Status.FAILURE
                    reason = f"{raising_node(exc)} raised {type(exc).__name__}: {exc}"
                    break
                self.tick_wall_s += time.perf_counter() - w0
                self.ticks += 1
                if self.on_tick is not None:
                    self.on_tick(self)
                if self.root.status in (Status.SUCCESS, Status.FAILURE):
                    status = self.root.status
                    reason = "" if status == Status.SUCCESS else self._why_failed()
                    break
                if backend.now() - t_ticks > self.time_limit_s:
                    self._halt()
                    status, reason = Status.FAILURE, f"time limit {self.time_limit_s:g} s reached"
                    break
                runner.step()
                backend.advance(self.dt)
            self._settle()
        except KeyboardInterrupt as exc:  # Ctrl-C, SIGTERM or SIGHUP (joistbt.signals)
            interrupted_by = signum_of(exc)
            self.root.stop(Status.INVALID)
            backend.hold()
            status = Status.INVALID
            reason = (f"interrupted ({describe(interrupted_by)}): robot stopped and "
                      f"{self._safe_stop()}")
        default = "stopped" if status != Status.SUCCESS else "done"
        stats = getattr(self.context.perception, "stats", None)
        return RunReport(status=status, outcome=self.outcome(default), reason=reason,
                         sim_time_s=backend.now() - t_start,
                         wall_time_s=time.perf_counter() - wall_start, ticks=self.ticks,
                         tick_wall_s=self.tick_wall_s,
                         perception_wall_s=getattr(stats, "update_time_s", 0.0),
                         planning_wall_s=getattr(self.context, "planning_wall_s", 0.0),
                         faults=faults, signal=interrupted_by)

    def _safe_stop(self) -> str:
        """After a stop signal: a real robot sits and turns its torque off; a simulator
        stays held. Says which, for the reason."""
        return safe_stop(self.backend, self.context.robot, self.pose_params)

    def _halt(self) -> None:
        """Stop the tree (running moves halt) and hold every joint where it is."""
        self.root.stop(Status.INVALID)
        self.context.runner.halt()
        self.backend.hold()

    def _settle(self) -> None:
        """Let a safe ending the runner still plays finish, then let the physics come to rest.
        After a fault or a lost sensor nothing more is commanded: the robot holds."""
        backend, runner = self.backend, self.context.runner
        estimator = self.context.estimator
        if backend.faults() or (estimator is not None and estimator.problems()):
            # Nothing more is commanded: hold, and let the physics show where the robot rests.
            backend.hold()
            end = backend.now() + self.settle_s
            while backend.now() < end:
                backend.advance(self.dt)
            return
        deadline = backend.now() + 10.0
        while runner.busy and backend.now() < deadline:
            runner.step()
            backend.advance(self.dt)
        end = backend.now() + self.settle_s
        while backend.now() < end:
            runner.step()
            backend.advance(self.dt)

    def _why_failed(self) -> str:
        """The feedback of the leaf that failed last, e.g. 'perception stale: ...'."""
        failed = [n for n in self.root.iterate()
                  if n.status == Status.FAILURE and not n.children and n.feedback_message]
        moves = [n for n in failed if isinstance(n, StatefulAction)]
        pick = moves or failed
        return f"{pick[-1].name}: {pick[-1].feedback_message}" if pick else "tree failed"
