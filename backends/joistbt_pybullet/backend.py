"""PyBulletBackend: the Backend protocol over an honest rigid-body simulation of the hexapod.

The robot moves only because its 18 position-controlled, torque-limited joints
push its feet against the floor and the joists: the body is a free base, never
reset, held or filtered out of collisions after spawning. One PyBullet client per
instance (``BulletClient``), so several backends can live in one process.

The robot senses only what the real one does: servo-reported joint states (whole
encoder counts), noisy depth frames without a pose, and the camera IMU's samples.
Ground truth (``ground_truth``, ``true_pose``, ``feet_positions``) is for judging
and recording a run.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
import time
from collections import deque
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
import pybullet as p
from pybullet_utils import bullet_client

from joistbt.backend import Fault, GroundTruth, JointState, JointTargets
from joistbt.errors import JoistbtError
from joistbt.locomotion.geometry import JOINT_NAMES, LEG_NAMES, RobotModel, load_robot
from joistbt.locomotion.stance import stand_pose
from joistbt.perception.camera import DepthFrame
from joistbt.sensors import ImuSample
from joistbt.servo import OverloadRule, ServoModel
from joistbt.world import World, load_world
from joistbt_pybullet.camera import SimulatedL515, mount_in_body
from joistbt_pybullet.imu import SimulatedImu
from joistbt_pybullet.noise import DepthNoise
from joistbt_pybullet.quiet import quiet_stdout
from joistbt_pybullet.servo import SimServos
from joistbt_pybullet.threads import limit_blas_threads
from joistbt_pybullet.truth import RobotLinks, TruthTracker
from joistbt_pybullet.urdf import robot_urdf
from joistbt_pybullet.world_builder import BuiltWorld, build_world

PHYSICS_HZ = 200  # at 150 Hz a sidestep turned the body 69 deg
SOLVER_ITERATIONS = 50  # PGS iterations; with the Dantzig solver only its fallback
# The contact and motor LCP (about 35 rows) solved exactly by Dantzig's pivoting: a physics
# step about a quarter cheaper than with 50 projected Gauss-Seidel sweeps, and converged.
SOLVER = "dantzig"
SOLVERS = {"dantzig": p.CONSTRAINT_SOLVER_LCP_DANTZIG, "pgs": p.CONSTRAINT_SOLVER_LCP_SI}
GRAVITY = 9.81  # m/s^2, the physics' own
TRUTH_HZ = 50.0  # ground-truth contact and overload samples per second
CAPTURES_KEPT = 128  # true camera poses kept for frames still in flight or just delivered
SHIN_FRICTION = 0.5  # tibia and femur plates are smooth aluminium and plastic


class PyBulletBackend:
    """The simulated hexapod in a world. Keywords are what ``joistbt run`` passes."""

    name = "pybullet"

    def __init__(self, world: World | str | Path = "paper-test-1",
                 robot: RobotModel | str | Path = "phantomx_ax18", gui: bool = False,
                 seed: int = 0, physics_hz: int = PHYSICS_HZ,
                 solver_iterations: int = SOLVER_ITERATIONS, solver: str = SOLVER,
                 camera: bool | None = None,
                 settle_s: float = 0.5, stand: np.ndarray | None = None,
                 overload: OverloadRule | None = None, realtime: bool | None = None,
                 blas_threads: int | None = 1, **_ignored: Any) -> None:
        self.world = load_world(world)
        self.robot = robot if isinstance(robot, RobotModel) else load_robot(robot)
        self.gui = gui
        self.seed = seed
        self.physics_hz = physics_hz
        self.dt = 1.0 / physics_hz
        self._truth_every = max(1, round(physics_hz / TRUTH_HZ))  # physics steps
        self.solver_iterations = solver_iterations
        if solver not in SOLVERS:
            raise JoistbtError(f"pybullet backend: unknown solver {solver!r}; expected one of "
                               f"{', '.join(sorted(SOLVERS))}")
        self.solver = solver
        self.camera_on = self.world.camera.enabled if camera is None else camera
        self.settle_s = settle_s
        self.stand = stand_pose(self.robot) if stand is None else np.asarray(stand, float)
        self.overload_rule = overload or OverloadRule()
        self.realtime = gui if realtime is None else realtime
        self.model = ServoModel(self.robot)
        self.blas_threads = blas_threads  # numpy's OpenBLAS threads (None: leave as it is)
        self.client: Any = None
        self.body = -1
        # wall and CPU (this thread) seconds spent in the physics and in rendering
        self.timing = {"physics": 0.0, "rendering": 0.0, "physics_cpu": 0.0,
                       "rendering_cpu": 0.0}
        self._t = 0.0
        self._steps = 0
        self._pending_dt = 0.0
        self._faults: list[Fault] = []
        self._frames: deque[tuple[float, DepthFrame]] = deque()
        self._captures: dict[float, np.ndarray] = {}  # capture stamp: true camera pose
        self._frame: DepthFrame | None = None
        self._next_capture = 0.0
        self._state: JointState | None = None
        # the joints' true state after the last step, as PyBullet returns it (arrays are
        # made only when asked for: converting every step costs more than the servo model)
        self._velocities: tuple[float, ...] = (0.0,) * 18
        self._efforts: tuple[float, ...] = (0.0,) * 18
        self._true_positions: tuple[float, ...] = (0.0,) * 18
        self._wall_start = 0.0
        self.imu: SimulatedImu | None = None
        self._frozen_joints: JointState | None = None

    # -- lifecycle -----------------------------------------------------------------------

    def open(self) -> None:
        """Build the world, spawn the robot standing on its feet, and let it settle."""
        if self.client is not None:
            return
        if self.blas_threads is not None:
            limit_blas_threads(self.blas_threads)
        if self.gui and sys.platform.startswith("linux") and not (
                os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            # PyBullet would print "cannot connect to X server" and exit the process
            raise JoistbtError("pybullet backend: --gui needs a display (DISPLAY is not set); "
                               "run headless without --gui")
        try:
            with quiet_stdout():
                self.client = bullet_client.BulletClient(
                    connection_mode=p.GUI if self.gui else p.DIRECT)
        except p.error as exc:
            where = "open the PyBullet window (is there a display?)" if self.gui else "start"
            raise JoistbtError(f"pybullet backend: cannot {where}: {exc}") from None
        c = self.client
        c.resetSimulation()
        c.setGravity(0, 0, -GRAVITY)
        with quiet_stdout():  # switching the solver prints "Constraint Solver: ..."
            c.setPhysicsEngineParameter(fixedTimeStep=self.dt,
                                        numSolverIterations=self.solver_iterations,
                                        constraintSolverType=SOLVERS[self.solver],
                                        deterministicOverlappingPairs=1)
        if self.gui:
            c.configureDebugVisualizer(p.COV_ENABLE_GUI, 0)
        # bound once: BulletClient builds a new partial on every attribute lookup
        self._step_simulation = c.stepSimulation
        self._get_joint_states = c.getJointStates
        self._get_base_pose = c.getBasePositionAndOrientation
        self._get_base_velocity = c.getBaseVelocity
        self.built: BuiltWorld = build_world(c, self.world)
        self._spawn()
        rng_seed = np.random.SeedSequence(self.seed).spawn(3)
        self._drop_rng = np.random.default_rng(rng_seed[2])
        start = self.world.robot
        self.imu = None
        if self.world.imu.enabled:
            self.imu = SimulatedImu(self.world.imu, self.physics_hz,
                                    mount_in_body(self.world.camera), rng_seed[0],
                                    gravity=(0.0, 0.0, -GRAVITY))
            self.imu.start(self._get_base_pose(self.body)[1],
                           *self._get_base_velocity(self.body))
        self._frozen_joints = None
        noise = DepthNoise(self.world.noise, int(rng_seed[1].generate_state(1)[0]))
        self.camera = SimulatedL515(c, self.world.camera, noise, self.world.joists,
                                    self.built.floor)
        self.truth = TruthTracker(c, self.body, self._links, self.built.floor, self.world.joists,
                                  self.built.joists, (start.x, start.y))
        self._read_state()
        self._wall_start = time.perf_counter()
        self.advance(self.settle_s)

    def _spawn(self) -> None:
        c = self.client
        start = self.world.robot
        cam = self.world.camera
        with tempfile.TemporaryDirectory(prefix="joistbt-urdf-") as tmp:
            path = Path(tmp) / f"{self.robot.name}.urdf"
            path.write_text(robot_urdf(self.robot, cam.forward, cam.above_body))
            height = self._stand_height()
            self.body = c.loadURDF(str(path), [start.x, start.y, height + 0.002],
                                   p.getQuaternionFromEuler([0, 0, start.yaw]),
                                   flags=p.URDF_USE_INERTIA_FROM_FILE)
        info = [c.getJointInfo(self.body, i) for i in range(c.getNumJoints(self.body))]
        index = {row[1].decode(): i for i, row in enumerate(info)}
        self.joints = [index[n] for n in JOINT_NAMES]
        link = {row[12].decode(): i for i, row in enumerate(info)}
        self.link_index = link
        feet = tuple(link[f"{leg}_foot_link"] for leg in LEG_NAMES)
        shins = tuple(link[f"{leg}_{k}_link"] for leg in LEG_NAMES for k in ("femur", "tibia"))
        body = (-1, link["camera_link"], *(link[f"{leg}_coxa_link"] for leg in LEG_NAMES))
        self._links = RobotLinks(body=body, shins=shins, feet=feet)
        for i in feet:
            c.changeDynamics(self.body, i, lateralFriction=self.world.friction.foot)
        for i in shins:
            c.changeDynamics(self.body, i, lateralFriction=SHIN_FRICTION)
        for i, q in zip(self.joints, self.stand, strict=True):
            c.resetJointState(self.body, i, float(q))
            # the URDF's default velocity motors are replaced by the servo model's
            c.setJointMotorControl2(self.body, i, p.VELOCITY_CONTROL, force=0)
        self.servos = SimServos(c, self.body, self.joints, self.model, self.stand,
                                self.overload_rule)

    def _stand_height(self) -> float:
        """Height of base_link when the stand pose's feet touch the floor."""
        q = self.stand.reshape(6, 3)
        z = self.robot.femur * np.sin(q[:, 1]) - self.robot.tibia * np.cos(q[:, 1] + q[:, 2])
        return float(-z.min())

    def close(self) -> None:
        """Disconnect the physics client; safe to call twice."""
        if self.client is not None:
            with contextlib.suppress(p.error):
                self.client.disconnect()
            self.client = None

    def __enter__(self) -> PyBulletBackend:
        self.open()
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    # -- the Backend protocol ------------------------------------------------------------

    def now(self) -> float:
        return self._t

    def advance(self, dt: float) -> None:
        """Step the physics through ``dt`` seconds (at physics_hz), sampling sensors on the way."""
        self._require_open()
        if dt < 0 or not math.isfinite(dt):
            raise JoistbtError(f"advance: expected a time step >= 0 s, found {dt}")
        self._pending_dt += dt
        n = int(self._pending_dt * self.physics_hz + 1e-6)
        self._pending_dt -= n * self.dt
        t0, c0 = time.perf_counter(), time.thread_time()
        rendering, rendering_cpu = self.timing["rendering"], self.timing["rendering_cpu"]
        for _ in range(n):
            self._step()
        # physics: everything stepping did but render (timed per call, not per step: the
        # clock reads would cost 2 % of a step)
        self.timing["physics"] += (time.perf_counter() - t0
                                   - (self.timing["rendering"] - rendering))
        self.timing["physics_cpu"] += (time.thread_time() - c0
                                       - (self.timing["rendering_cpu"] - rendering_cpu))
        if self.realtime:
            lag = self._t - (time.perf_counter() - self._wall_start)
            if lag > 0:
                time.sleep(lag)

    def _step(self) -> None:
        c = self.client
        self.servos.step(self.dt, self._velocities, self._true_positions)
        self._step_simulation()
        stop = self.world.joints.stop_updating_after
        if (stop is not None and self._frozen_joints is None
                and (self._steps + 1) * self.dt > stop + 1e-9):
            self._frozen_joints = self.joint_state()  # the last report at or before ``stop``
        self._steps += 1
        self._t = self._steps * self.dt
        self._read_state()
        self.truth.step(self._t)  # contacts shorter than a truth sample are counted too
        if self.imu is not None and self._steps % self.imu.every == 0:
            self.imu.record(self._t, self._get_base_pose(self.body)[1],
                            *self._get_base_velocity(self.body))
        if self._steps % self._truth_every == 0:
            tripped = self.servos.watch(self._t, self._efforts)
            if tripped:
                self._overload(tripped)
            self.truth.update(self._t)
            self.truth.torques(self._efforts)
        if self.camera_on and self._t + 1e-9 >= self._next_capture:
            self._next_capture += 1.0 / self.world.camera.rate_hz
            t1, c1 = time.perf_counter(), time.thread_time()
            pos, orn = c.getBasePositionAndOrientation(self.body)
            world_from_body = self._world_from_body(pos, orn)
            frame = self.camera.capture(self._t, world_from_body)
            self._captures[frame.stamp] = (np.linalg.inv(self._world_from_footprint(pos, orn))
                                           @ world_from_body @ self.camera.mount)
            if len(self._captures) > CAPTURES_KEPT:
                del self._captures[next(iter(self._captures))]
            self.timing["rendering"] += time.perf_counter() - t1
            self.timing["rendering_cpu"] += time.thread_time() - c1
            if self._drop_rng.random() >= self.world.camera.drop_rate:
                self._frames.append((self._t + self.world.latency_s, frame))
        while self._frames and self._frames[0][0] <= self._t + 1e-9:
            self._frame = self._frames.popleft()[1]

    def _read_state(self) -> None:
        pos, vel, _, eff = zip(*self._get_joint_states(self.body, self.joints), strict=True)
        self._true_positions, self._velocities, self._efforts = pos, vel, eff
        self._state = None

    def _overload(self, tripped: list[int]) -> None:
        rule = self.overload_rule
        for i in tripped:
            joint = JOINT_NAMES[i]
            torque = float(self._efforts[i])
            self._faults.append(Fault(
                stamp=self._t, kind="overload", servo_id=int(self.model.ids[i]), joint=joint,
                detail=f"{abs(torque):.2f} N m >= {rule.fraction:.0%} of stall for "
                       f"{rule.hold_s} s; torque off"))
        self.servos.hold(np.array(self._true_positions))

    @staticmethod
    def _world_from_body(pos: Any, orn: Any) -> np.ndarray:
        t = np.eye(4)
        t[:3, :3] = np.asarray(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        t[:3, 3] = pos
        return t

    @staticmethod
    def _world_from_footprint(pos: Any, orn: Any) -> np.ndarray:
        yaw = p.getEulerFromQuaternion(orn)[2]
        t = np.eye(4)
        cy, sy = math.cos(yaw), math.sin(yaw)
        t[:2, :2] = [[cy, -sy], [sy, cy]]
        t[:2, 3] = pos[:2]
        return t

    def command(self, targets: JointTargets) -> None:
        """Goal positions (and speeds) for the 18 joints; ignored once a fault has stopped us."""
        self._require_open()
        q = np.asarray(targets.positions, dtype=float)
        if q.shape != (18,):
            raise JoistbtError(f"command: expected 18 joint positions, found shape {q.shape}")
        bad = self.model.check_limits(q)
        if bad:
            i = bad[0]
            raise JoistbtError(f"command: {JOINT_NAMES[i]} goal {math.degrees(q[i]):.1f} deg is "
                               f"outside its limits [{math.degrees(self.model.lower[i]):.0f}, "
                               f"{math.degrees(self.model.upper[i]):.0f}] deg")
        v = None
        if targets.velocities is not None:
            v = np.asarray(targets.velocities, dtype=float)
            if v.shape != (18,) or not np.all(np.isfinite(v)) or np.any(v <= 0):
                raise JoistbtError("command: expected 18 joint speeds > 0 rad/s")
        if self._faults:
            return
        self.servos.set_goal(q, v)

    def joint_state(self) -> JointState:
        """Positions as the servos report them (whole encoder counts), velocities, torques;
        after the world's ``joints.stop_updating_after`` the last report, unchanged."""
        self._require_open()
        if self._frozen_joints is not None:
            return self._frozen_joints
        if self._state is None:
            self._state = JointState(stamp=self._t,
                                     positions=self.model.quantise(
                                         np.array(self._true_positions)),
                                     velocities=np.array(self._velocities),
                                     efforts=np.array(self._efforts))
        return self._state

    def depth_frame(self) -> DepthFrame | None:
        return self._frame

    def imu_samples(self) -> list[ImuSample]:
        """The camera IMU's samples since the previous call, oldest first (none without one)."""
        self._require_open()
        return self.imu.drain() if self.imu is not None else []

    def faults(self) -> list[Fault]:
        return list(self._faults)

    def hold(self) -> None:
        self._require_open()
        self.servos.hold(np.array(self._true_positions))

    def ground_truth(self) -> GroundTruth | None:
        if self.client is None:
            return None
        return self.truth.truth(self._t)

    # -- simulator extras ----------------------------------------------------------------

    def true_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Body position (3,) and quaternion (4,) in world, for recorders and tests."""
        pos, orn = self.client.getBasePositionAndOrientation(self.body)
        return np.asarray(pos), np.asarray(orn)

    def true_camera_pose(self, stamp: float) -> np.ndarray | None:
        """4x4 true pose of the optical frame (mount error included) in ``base_footprint`` when
        the frame stamped ``stamp`` was captured, for judging perception; None if not kept."""
        return self._captures.get(stamp)

    def feet_positions(self) -> np.ndarray:
        """World positions (6, 3) of the foot spheres' centres."""
        states = self.client.getLinkStates(self.body, list(self._links.feet))
        return np.array([s[0] for s in states])

    def _require_open(self) -> None:
        if self.client is None:
            raise JoistbtError("the pybullet backend is not open (use it as a context manager "
                               "or call open())")
