"""The state estimator: where the robot is and how its camera is posed, from its own sensors.

Three sources, each in a module of its own, fused here:

- ``legs``: leg odometry from the servos' reported joint positions and loads (planar
  motion, body height above the stance feet, and the stance plane's tilt);
- ``imu``: the camera IMU's attitude filter (roll and pitch against gravity; heading from
  the bias-corrected gyro, whose bias is learnt whenever the robot stands still);
- ``depth``: the floor plane in each depth frame (the camera's true height, roll and pitch
  above the floor, whatever the mount's error), and the frames' scan registration against a
  keyframe (``registration``: x, y and heading, where what is in view fixes them).

The fusion is a complementary split by what each source observes best, as legged-robot
estimators do with an EKF's update rates: heading from the gyro (leg odometry's heading
from quantised counts is coarser), translation from the stance legs rotated by that
heading, and the camera pose for a depth frame from the floor seen in that frame (the IMU
tilt and the legs' height as its prior and fallback). A frame's registration corrects the
planar pose at its capture by a Kalman update along the directions the scene fixes; the
correction is carried to the present pose and to the pose stream since the capture. The pose
stream (``history``) is in the estimator's own odometry frame, which starts at the robot's
first pose.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from joistbt.backend import JointState
from joistbt.estimation.attitude import AttitudeFilter, vector3
from joistbt.estimation.legs import LegOdometry, on_plane, tilt_from_support
from joistbt.estimation.registration import RegistrationConfig, ScanRegistration
from joistbt.locomotion.geometry import RobotModel
from joistbt.perception.camera import CameraMount, DepthFrame
from joistbt.pose import Pose2D, StampedPose, wrap_angle
from joistbt.sensors import ImuSample

SOURCES = ("legs", "imu", "depth")
TILT_FIX_FLAT = 0.004  # m: six feet within this of one plane stand on a flat floor
TILT_FIX_SAMPLES = 250  # joint states standing: the tilt fix's averaging length
FLOOR_HOLD_S = 2.0  # s: a floor fit this recent stands in for a frame where none is found


class Sensors(Protocol):
    """What the estimator reads: the robot's clock, IMU samples and servo states."""

    def now(self) -> float: ...

    def imu_samples(self) -> list[ImuSample]: ...

    def joint_state(self) -> JointState: ...


@dataclass(frozen=True)
class SensorReading:
    """One control period's readings, as ``update`` took them (a sensor log's line), and the
    depth frames ``camera_pose`` was handed since the period before (replayed before it)."""

    now: float
    imu: list[ImuSample]
    joints: JointState
    moving: bool
    contact: np.ndarray | None = None
    frames: tuple[DepthFrame, ...] = ()


class Replay:
    """Sensors that give back a logged period's readings: feed a log to another estimator."""

    def __init__(self, reading: SensorReading) -> None:
        self.reading = reading

    def now(self) -> float:
        return self.reading.now

    def imu_samples(self) -> list[ImuSample]:
        return self.reading.imu

    def joint_state(self) -> JointState:
        return self.reading.joints


@dataclass(frozen=True)
class EstimatorConfig:
    """Which sources are fused (a subset of ``SOURCES``, "legs" always) and when a sensor that
    stopped delivering counts as lost."""

    sources: tuple[str, ...] = SOURCES
    imu_timeout_s: float = 0.5
    joints_timeout_s: float = 1.0
    history_s: float = 30.0
    still_after_s: float = 0.3  # standing still this long: the gyro's readings are its bias
    # the depth source's scan registration (x, y, yaw); None: the floor fit alone
    registration: RegistrationConfig | None = field(default_factory=RegistrationConfig)

    def __post_init__(self) -> None:
        unknown = [s for s in self.sources if s not in SOURCES]
        if unknown or "legs" not in self.sources:
            raise ValueError(f"estimator sources: expected 'legs' and any of {SOURCES}, "
                             f"found {self.sources}")


@dataclass(frozen=True)
class SensorProblem:
    """A sensor that stopped delivering, or delivered garbage; ``str()`` names it."""

    sensor: str  # imu, joints, depth
    detail: str

    def __str__(self) -> str:
        return f"{self.sensor}: {self.detail}"


@dataclass
class EstimatorStats:
    """Counters and wall time for the benchmark and the run record."""

    imu_samples: int = 0
    imu_wall_s: float = 0.0
    joint_states: int = 0
    legs_wall_s: float = 0.0
    frames: int = 0
    floor_fits: int = 0
    frame_wall_s: float = 0.0


@dataclass(frozen=True)
class _Attitude:
    stamp: float
    footprint_from_optical: np.ndarray  # 3x3, heading removed
    camera_height: float  # m, from the legs


@dataclass
class StateEstimator:
    """Fuses leg odometry, the IMU and the floor in depth frames into a pose stream."""

    robot: RobotModel
    mount: CameraMount = field(default_factory=CameraMount)
    config: EstimatorConfig = field(default_factory=EstimatorConfig)

    tap: Callable[[SensorReading], None] | None = None  # sees every period's readings

    def __post_init__(self) -> None:
        self.legs = LegOdometry(self.robot)
        self.attitude = AttitudeFilter()
        self.stats = EstimatorStats()
        self.history: deque[StampedPose] = deque()
        self.pose = Pose2D()
        # the camera on the body: nominal offset from base_link and optical rotation
        self._cam_offset = np.array([self.mount.x, self.mount.y,
                                     self.mount.height - self.robot.stance.height])
        self._body_from_optical = self.mount.rotation()
        self._optical_from_body = self._body_from_optical.T
        self._attitudes: deque[_Attitude] = deque(maxlen=200)
        self._heading0: float | None = None
        self._last_imu: float | None = None
        self._last_joint_stamp: float | None = None
        self._last_joint_change: float | None = None
        self._last_positions: np.ndarray | None = None
        self._first_update: float | None = None
        self._still_since: float | None = None
        self._problems: list[SensorProblem] = []
        self._level_from_body = np.eye(3)
        self._last_floor: tuple[float, np.ndarray] | None = None
        # body <- body as the IMU's attitude and the nominal mount have it: roll and pitch
        # learnt standing on a flat floor (_learn_tilt_fix)
        self._tilt_fix = np.eye(3)
        self._tilt_samples = 0
        self._tapped: list[DepthFrame] = []  # frames seen since the last update, for the tap
        self.scan = (ScanRegistration(self.config.registration)
                     if self.uses_depth and self.config.registration is not None else None)

    @property
    def uses_imu(self) -> bool:
        return "imu" in self.config.sources

    @property
    def uses_depth(self) -> bool:
        return "depth" in self.config.sources

    # -- the control loop's update --------------------------------------------------------
    def update(self, sensors: Sensors, moving: bool = True,
               contact: np.ndarray | None = None) -> StampedPose:
        """Read the sensors once (every control period); ``moving``: motion is being
        commanded (when it is not, the robot stands still and the gyro's bias is learnt);
        ``contact``: the feet (6,) the gait being played has on the ground, if known."""
        now = sensors.now()
        if self._first_update is None:
            self._first_update = now
        if moving:
            self._still_since = None
        elif self._still_since is None:
            self._still_since = now
        still = (self._still_since is not None
                 and now - self._still_since >= self.config.still_after_s)
        imu, joints = sensors.imu_samples(), sensors.joint_state()
        if self.tap is not None:
            self.tap(SensorReading(now, imu, joints, moving, contact, tuple(self._tapped)))
            self._tapped.clear()
        self._read_imu(imu, now, still)
        self._read_joints(joints, now, moving, contact, still)
        sample = StampedPose(now, self.pose)
        self.history.append(sample)
        while len(self.history) > 2 and self.history[0].stamp < now - self.config.history_s:
            self.history.popleft()
        return sample

    def _read_imu(self, samples: list[ImuSample], now: float, still: bool) -> None:
        if not self.uses_imu:
            return
        t0 = time.perf_counter()
        update, isfinite = self.attitude.update_values, math.isfinite
        for s in samples:
            # as floats once: numpy's per-call cost on a 3-vector outweighs the arithmetic
            accel, gyro = vector3(s.accel), vector3(s.gyro)
            if not all(map(isfinite, accel + gyro)):
                self._problem("imu", f"sample at t={s.stamp:.2f} s is not finite "
                                     f"(accel {np.round(s.accel, 3).tolist()}, "
                                     f"gyro {np.round(s.gyro, 4).tolist()})")
                continue
            update(s.stamp, accel, gyro, still)
            self._last_imu = s.stamp
        self.stats.imu_samples += len(samples)
        self.stats.imu_wall_s += time.perf_counter() - t0
        start = self._first_update if self._first_update is not None else now
        last = self._last_imu if self._last_imu is not None else start
        if now - last > self.config.imu_timeout_s:
            self._problem("imu", "no samples since the estimator started (does the backend "
                                 "deliver the camera's IMU?)" if self._last_imu is None
                          else f"no samples for {now - last:.2f} s (stalled)")

    def _read_joints(self, state: JointState, now: float, moving: bool,
                     contact: np.ndarray | None, still: bool = False) -> None:
        t0 = time.perf_counter()
        q = np.asarray(state.positions, dtype=float)
        if q.shape != (18,) or not np.all(np.isfinite(q)):
            self._problem("joints", f"reported positions are not 18 finite angles "
                                    f"(shape {q.shape})")
            return
        fresh = self._last_joint_stamp is None or state.stamp > self._last_joint_stamp
        changed = self._last_positions is None or not np.array_equal(q, self._last_positions)
        if changed or not moving or self._last_joint_change is None:
            self._last_joint_change = now
        if fresh:
            self._last_joint_stamp = state.stamp
        elif now - (self._last_joint_stamp or now) > self.config.joints_timeout_s:
            assert self._last_joint_stamp is not None  # else the difference above is 0
            self._problem("joints", f"no new state for {now - self._last_joint_stamp:.2f} s")
        if moving and now - self._last_joint_change > self.config.joints_timeout_s:
            self._problem("joints", f"reported positions frozen for "
                                    f"{now - self._last_joint_change:.2f} s while moving")
        self._last_positions = q
        if not fresh:
            return
        self.stats.joint_states += 1
        from_imu = self.uses_imu and self.attitude.initialised
        level = self.body_tilt() if from_imu else self._level_from_body
        step = self.legs.update(q, level, state.efforts, contact)
        if step is not None:
            if not from_imu:
                feet = self.legs.feet(q)
                self._level_from_body = level = tilt_from_support(feet, step.stance)
            elif still and step.stance.all():
                self._learn_tilt_fix(q, level)
            self._integrate(step.motion)
            self._remember_attitude(state.stamp, step.height, level)
        self.stats.legs_wall_s += time.perf_counter() - t0

    def _learn_tilt_fix(self, q: np.ndarray, level_from_body: np.ndarray) -> None:
        """Standing still on six feet in one plane (a flat floor): the body's tilt is the
        stance plane's, and what the IMU says beyond it is the mount's error and the
        accelerometer's offset. Their roll and pitch are averaged into ``_tilt_fix``."""
        feet = self.legs.feet(q)
        if not on_plane(feet, np.ones(6, dtype=bool), TILT_FIX_FLAT).all():
            return
        residual = level_from_body.T @ tilt_from_support(feet, np.ones(6, dtype=bool))
        # small rotation (level frame): roll about x, pitch about y; heading is the gyro's
        roll = 0.5 * float(residual[2, 1] - residual[1, 2])
        pitch = 0.5 * float(residual[0, 2] - residual[2, 0])
        self._tilt_samples += 1
        k = max(1.0 / self._tilt_samples, 1.0 / TILT_FIX_SAMPLES)
        self._tilt_fix = self._tilt_fix @ _small_rotation(k * roll, k * pitch)

    def body_tilt(self) -> np.ndarray:
        """level <- body rotation (roll and pitch) from the IMU, the mount's error and the
        accelerometer's offset taken out as far as standing has shown them."""
        return self._imu_level_from_body() @ self._tilt_fix

    def _imu_level_from_body(self) -> np.ndarray:
        """level <- body rotation (heading removed) from the camera's attitude."""
        r = self.attitude.matrix() @ self._optical_from_body
        return _rz(-math.atan2(r[1, 0], r[0, 0])) @ r

    def _integrate(self, motion: Pose2D) -> None:
        yaw0 = self.pose.yaw
        if self.uses_imu and self.attitude.initialised:
            heading = self.attitude.heading()
            if self._heading0 is None:
                self._heading0 = heading
            yaw1 = wrap_angle(heading - self._heading0)
        else:
            yaw1 = wrap_angle(yaw0 + motion.yaw)
        mid = yaw0 + 0.5 * wrap_angle(yaw1 - yaw0)
        c, s = math.cos(mid), math.sin(mid)
        self.pose = Pose2D(self.pose.x + c * motion.x - s * motion.y,
                           self.pose.y + s * motion.x + c * motion.y, yaw1)

    def _remember_attitude(self, stamp: float, body_height: float,
                           level_from_body: np.ndarray) -> None:
        if not math.isfinite(body_height):
            body_height = self.robot.stance.height
        cam = level_from_body @ self._cam_offset
        self._attitudes.append(_Attitude(stamp, level_from_body @ self._body_from_optical,
                                         body_height + float(cam[2])))

    def _problem(self, sensor: str, detail: str) -> None:
        if not any(p.sensor == sensor for p in self._problems):
            self._problems.append(SensorProblem(sensor, detail))

    # -- what the rest of the robot reads ------------------------------------------------
    def problems(self) -> list[SensorProblem]:
        """Sensors lost or delivering garbage (one entry per sensor); non-empty means stop."""
        return list(self._problems)

    def latest(self) -> StampedPose | None:
        return self.history[-1] if self.history else None

    def camera_pose(self, frame: DepthFrame) -> np.ndarray:
        """4x4 optical-frame pose in ``base_footprint`` when ``frame`` was captured."""
        t0 = time.perf_counter()
        if self.tap is not None:
            self._tapped.append(frame)
        prior = self.prior_camera_pose(frame.stamp)
        pose = prior
        self.stats.frames += 1
        if self.uses_depth:
            from joistbt.estimation.floor import fit_floor

            fit = fit_floor(frame, prior)
            last = self._last_floor
            if fit is None and last is not None and frame.stamp - last[0] < FLOOR_HOLD_S:
                # the IMU's tilt mid-step was off: look for the floor where it last was
                fit = fit_floor(frame, last[1])
            if fit is not None:
                pose = fit.camera_pose(float(prior[0, 3]), float(prior[1, 3]))
                self._last_floor = (frame.stamp, pose)
                self.stats.floor_fits += 1
            elif last is not None and frame.stamp - last[0] < FLOOR_HOLD_S:
                pose = last[1]
            if self.scan is not None:
                self._register(frame, pose)
        self.stats.frame_wall_s += time.perf_counter() - t0
        return pose

    def _register(self, frame: DepthFrame, camera: np.ndarray) -> None:
        """Scan registration of ``frame``: corrects the planar pose from its capture on."""
        assert self.scan is not None
        prior = self.pose_at(frame.stamp) if self.scan.due() else None
        if prior is None:
            return
        step = self.scan.update(frame, camera, prior)
        if step is None:
            return
        fix = prior.compose(step).compose(prior.inverse())  # odometry frame: prior -> corrected
        self.pose = fix.compose(self.pose)
        if self._heading0 is not None:
            self._heading0 -= step.yaw  # the gyro's heading carries the corrected yaw on
        # the pose stream from the sample nearest the capture (the frame's pair) on
        h = self.history
        i = len(h)
        while i > 0 and (h[i - 1].stamp >= frame.stamp or i == len(h)
                         or frame.stamp - h[i - 1].stamp < h[i].stamp - frame.stamp):
            i -= 1
            h[i] = StampedPose(h[i].stamp, fix.compose(h[i].pose))

    def pose_at(self, stamp: float) -> Pose2D | None:
        """The estimated pose at ``stamp``, interpolated in the pose stream (None before it)."""
        h = self.history
        if not h or stamp < h[0].stamp:
            return None
        if stamp >= h[-1].stamp:
            return h[-1].pose
        i = len(h) - 1
        while h[i - 1].stamp > stamp:
            i -= 1
        a, b = h[i - 1], h[i]
        w = (stamp - a.stamp) / (b.stamp - a.stamp) if b.stamp > a.stamp else 1.0
        pa, pb = a.pose, b.pose
        return Pose2D(pa.x + w * (pb.x - pa.x), pa.y + w * (pb.y - pa.y),
                      wrap_angle(pa.yaw + w * wrap_angle(pb.yaw - pa.yaw)))

    def prior_camera_pose(self, stamp: float) -> np.ndarray:
        """The camera pose at ``stamp`` from the IMU (or stance) tilt and the legs' height."""
        pose = np.eye(4)
        att = min(self._attitudes, key=lambda a: abs(a.stamp - stamp), default=None)
        if att is None:
            return self.mount.transform()
        pose[:3, :3] = att.footprint_from_optical
        pose[:3, 3] = (self.mount.x, self.mount.y, att.camera_height)
        return pose


def _small_rotation(roll: float, pitch: float) -> np.ndarray:
    """The rotation by ``roll`` about x, then ``pitch`` about y (rad)."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    return (np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
            @ np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]]))


def _rz(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
