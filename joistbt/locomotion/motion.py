"""Motion: a time-parameterised joint trajectory with the body and feet it was planned from.

A Motion is sampled (``SAMPLE_DT``) and interpolated linearly between samples, so a
caller can step it at any control rate, stop it anywhere (``halt``) and read the
commanded body displacement for dead reckoning. Frames: the motion's ``plan`` frame
is ``base_footprint`` at the motion's start (z = 0 is the floor).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from joistbt.locomotion.geometry import LEG_NAMES, RobotModel
from joistbt.pose import Pose2D

SAMPLE_DT = 0.01  # s: plans are sampled at 100 Hz and interpolated in between


@dataclass(frozen=True)
class Motion:
    """A joint trajectory (rad, ``RobotModel.joint_names`` order) over ``duration`` s.

    ``times`` (N,), ``positions`` (N, 18); ``body`` (N, 6) is base_link in the plan
    frame (x, y, z, roll, pitch, yaw); ``feet`` (N, 6, 3) the feet in the plan frame;
    ``contact`` (N, 6) which feet bear load; ``swing_start`` (N, 6) the sample index at
    which each lifted foot left its support (-1 when down). Only ``times`` and
    ``positions`` are needed to play it; the rest lets it stop safely and be checked.
    """

    name: str
    times: np.ndarray
    positions: np.ndarray
    body: np.ndarray
    feet: np.ndarray
    contact: np.ndarray
    swing_start: np.ndarray
    robot: RobotModel | None = field(repr=False, compare=False, default=None)

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    @property
    def start(self) -> np.ndarray:
        return self.positions[0].copy()

    @property
    def end(self) -> np.ndarray:
        return self.positions[-1].copy()

    def _locate(self, t: float) -> tuple[int, float]:
        """Sample index i and fraction a with t between times[i] and times[i+1]."""
        t = min(max(float(t), 0.0), self.duration)
        if len(self.times) == 1:
            return 0, 0.0
        i = int(min(np.searchsorted(self.times, t, side="right") - 1, len(self.times) - 2))
        span = self.times[i + 1] - self.times[i]
        return i, (t - self.times[i]) / span if span > 0 else 0.0

    def joints(self, t: float) -> np.ndarray:
        """Joint vector (18,) at time ``t`` (clamped to [0, duration])."""
        i, a = self._locate(t)
        if a == 0.0:
            return self.positions[i].copy()
        return (1.0 - a) * self.positions[i] + a * self.positions[i + 1]

    def contact_at(self, t: float) -> np.ndarray:
        """Which feet (6,) the plan has bearing load through the sample interval at ``t``."""
        i, _ = self._locate(t)
        j = min(i + 1, len(self.times) - 1)
        return np.asarray(self.contact[i], dtype=bool) & np.asarray(self.contact[j], dtype=bool)

    def velocities(self, t: float) -> np.ndarray:
        """Joint velocities (18,) rad/s of the trajectory at ``t`` (signed, may be 0)."""
        if len(self.times) == 1:
            return np.zeros(self.positions.shape[1])
        i, _ = self._locate(t)
        return (self.positions[i + 1] - self.positions[i]) / (self.times[i + 1] - self.times[i])

    def body_at(self, t: float) -> np.ndarray:
        """base_link (x, y, z, roll, pitch, yaw) in the plan frame at ``t``."""
        i, a = self._locate(t)
        if a == 0.0:
            return self.body[i].copy()
        return (1.0 - a) * self.body[i] + a * self.body[i + 1]

    def displacement(self, t: float) -> Pose2D:
        """Commanded planar displacement of base_footprint since the start (dead reckoning)."""
        b = self.body_at(t) - self.body[0]
        yaw0 = self.body[0, 5]
        c, s = math.cos(yaw0), math.sin(yaw0)
        return Pose2D(float(c * b[0] + s * b[1]), float(-s * b[0] + c * b[1]), float(b[5]))

    def lifted_at(self, t: float) -> list[str]:
        """Names of the legs in the air at ``t``."""
        i, a = self._locate(t)
        k = i + 1 if a > 0.5 else i
        return [LEG_NAMES[j] for j in range(6) if not self.contact[k, j]]

    def halt(self, t: float) -> Motion:
        """A short safe ending from ``t``: every lifted foot retraces its path back to the
        support it left, the body holds still, and the robot ends standing on six feet."""
        from joistbt.locomotion.halt import halt_motion

        return halt_motion(self, t)


def concat(name: str, motions: list[Motion]) -> Motion:
    """One motion playing ``motions`` back to back; each must start where the last ended.

    Body and feet of each part are taken into the first part's plan frame.
    """
    if not motions:
        raise ValueError("concat: no motions")
    parts_t: list[np.ndarray] = []
    parts_q: list[np.ndarray] = []
    parts_b: list[np.ndarray] = []
    parts_f: list[np.ndarray] = []
    parts_c: list[np.ndarray] = []
    parts_s: list[np.ndarray] = []
    offset_t, offset_n = 0.0, 0
    frame = np.zeros(6)  # base_footprint of the part's start, in the first plan frame
    for k, m in enumerate(motions):
        if k and not np.allclose(m.positions[0], parts_q[-1][-1], atol=1e-6):
            raise ValueError(f"concat: '{m.name}' does not start where the previous part ends")
        body, feet = _to_frame(m.body, m.feet, frame)
        skip = 1 if k else 0
        parts_t.append(m.times[skip:] + offset_t)
        parts_q.append(m.positions[skip:])
        parts_b.append(body[skip:])
        parts_f.append(feet[skip:])
        parts_c.append(m.contact[skip:])
        parts_s.append(np.where(m.swing_start[skip:] >= 0, m.swing_start[skip:] + offset_n, -1))
        offset_t += m.duration
        offset_n += len(m.times) - 1
        end = body[-1]
        frame = np.array([end[0], end[1], 0.0, 0.0, 0.0, end[5]])
    return Motion(name, np.concatenate(parts_t), np.concatenate(parts_q),
                  np.concatenate(parts_b), np.concatenate(parts_f), np.concatenate(parts_c),
                  np.concatenate(parts_s), motions[0].robot)


def _to_frame(body: np.ndarray, feet: np.ndarray, frame: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
    """Map body (N, 6) and feet (N, 6, 3) from a part's plan frame into the parent frame
    where that part's plan frame sits at planar pose ``frame`` (x, y, _, _, _, yaw)."""
    c, s = math.cos(frame[5]), math.sin(frame[5])
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    t = np.array([frame[0], frame[1], 0.0])
    b = body.copy()
    b[:, :3] = body[:, :3] @ rot.T + t
    b[:, 5] = body[:, 5] + frame[5]
    return b, feet @ rot.T + t
