"""Planner: builds a Motion phase by phase from body targets and foot paths in the plan frame.

Every generator (stand, gait, body moves, climb) is a sequence of phases: the body
moves smoothly from one pose to the next while standing feet stay put and lifted
feet follow polylines. Each sample is solved by whole-body IK; a failure names the
motion, the time, the leg and the joint.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from joistbt.locomotion.geometry import RobotModel
from joistbt.locomotion.ik import KinematicsError, feet_in_body, joints_for_feet_in_body
from joistbt.locomotion.motion import SAMPLE_DT, Motion


def min_jerk(s: np.ndarray) -> np.ndarray:
    """Smooth 0..1 profile with zero velocity and acceleration at both ends."""
    s = np.clip(s, 0.0, 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


def rotations(rpy: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) = Rz(yaw) Ry(pitch) Rx(roll) for rows (roll, pitch, yaw)."""
    r, p, y = rpy[:, 0], rpy[:, 1], rpy[:, 2]
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    m = np.empty((len(rpy), 3, 3))
    m[:, 0, 0], m[:, 0, 1], m[:, 0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
    m[:, 1, 0], m[:, 1, 1], m[:, 1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
    m[:, 2, 0], m[:, 2, 1], m[:, 2, 2] = -sp, cp * sr, cp * cr
    return m


def feet_to_link(body: np.ndarray, feet: np.ndarray) -> np.ndarray:
    """Plan-frame feet (N, 6, 3) seen from base_link at body poses (N, 6)."""
    rot = rotations(body[:, 3:6])
    return (feet - body[:, None, :3]) @ rot  # row vectors: rot^T v


def feet_from_link(body: np.ndarray, feet_link: np.ndarray) -> np.ndarray:
    """Inverse of feet_to_link."""
    rot = rotations(body[:, 3:6])
    return feet_link @ rot.transpose(0, 2, 1) + body[:, None, :3]


def _arc_fractions(points: np.ndarray) -> np.ndarray | None:
    """Cumulative arc length (K,) at each point of ``points`` as a fraction of the whole
    polyline, or None when it has no length."""
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    total = float(seg.sum())
    if total < 1e-12:
        return None
    return np.concatenate([[0.0], np.cumsum(seg)]) / total


def polyline(points: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Points at arc-length fractions ``s`` (M,) along the polyline ``points`` (K, 3)."""
    cum = _arc_fractions(points)
    if cum is None:
        return np.repeat(points[:1], len(s), axis=0)
    return np.stack([np.interp(s, cum, points[:, k]) for k in range(3)], axis=1)


def polyline_stops(points: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Points at time fractions ``tau`` along ``points`` (K, 3), coming to rest at every
    waypoint: each segment is a min-jerk move, given time in proportion to its length (so
    the mean speed is that of ``polyline`` over the whole path)."""
    cum = _arc_fractions(points)
    if cum is None:
        return np.repeat(points[:1], len(tau), axis=0)
    t = np.clip(tau, 0.0, 1.0)
    k = np.clip(np.searchsorted(cum, t, side="right") - 1, 0, len(cum) - 2)
    width = np.maximum(cum[k + 1] - cum[k], 1e-12)
    return polyline(points, cum[k] + (cum[k + 1] - cum[k]) * min_jerk((t - cum[k]) / width))


_PROFILES: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "smooth": min_jerk,  # rest to rest
    "linear": lambda s: s,  # constant speed
    "accel": lambda s: s * s,  # rest to the constant speed of a linear phase twice as long
    "decel": lambda s: 1.0 - (1.0 - s) ** 2,  # that speed down to rest
}


# Planner.checkpoint: phases and samples so far, time, body, feet
Mark = tuple[int, int, float, np.ndarray, np.ndarray]
# Planner.since: each phase list's entries after a mark (times, body, feet, contacts, swing
# starts, joints: None where not solved yet), then the samples, time, body and feet after them
Phases = tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...], tuple[np.ndarray, ...],
               tuple[np.ndarray, ...], tuple[np.ndarray, ...], tuple[np.ndarray | None, ...]]
Added = tuple[Phases, int, float, np.ndarray, np.ndarray]
# Planner.state: name, body and feet bytes, time, samples
PlannerState = tuple[str, bytes, bytes, float, int]


class Planner:
    """Accumulates samples of body (6,), feet (6, 3) and contacts in the plan frame."""

    def __init__(self, robot: RobotModel, name: str, body: np.ndarray, feet: np.ndarray,
                 start_joints: np.ndarray | None = None) -> None:
        self.robot = robot
        self.name = name
        self.body = np.asarray(body, dtype=float).copy()
        self.feet = np.asarray(feet, dtype=float).copy()
        self._t: list[np.ndarray] = [np.zeros(1)]
        self._b: list[np.ndarray] = [self.body[None].copy()]
        self._f: list[np.ndarray] = [self.feet[None].copy()]
        self._c: list[np.ndarray] = [np.ones((1, 6), dtype=bool)]
        self._s: list[np.ndarray] = [np.full((1, 6), -1)]
        self._q: list[np.ndarray | None] = [None if start_joints is None
                                            else np.asarray(start_joints, float)[None]]
        self._n = 1
        self.time = 0.0

    def move(self, duration: float, body: Sequence[float] | np.ndarray | None = None,
             swings: Mapping[int, Sequence[Sequence[float] | np.ndarray]] | None = None,
             body_profile: str = "smooth", swing_stops: bool = False) -> None:
        """One phase of ``duration`` s: the body goes to ``body`` (6,) (None = stays), each leg
        in ``swings`` lifts and follows the polyline from its foot through the given points,
        landing on the last; the other feet stay where they are. ``body_profile`` is one of
        smooth, linear, accel, decel (see _PROFILES). With ``swing_stops`` a swing comes to
        rest at each of its points (``polyline_stops``): servos lagging a moving setpoint
        cut a path's corners, which over a joist means landing on it."""
        if body_profile not in _PROFILES:
            raise ValueError(f"body_profile: expected one of {', '.join(_PROFILES)}")
        n = max(1, math.ceil(duration / SAMPLE_DT - 1e-9))
        tau = np.arange(1, n + 1) / n
        target = self.body if body is None else np.asarray(body, dtype=float)
        s_body = _PROFILES[body_profile](tau)
        b = self.body + s_body[:, None] * (target - self.body)
        f = np.repeat(self.feet[None], n, axis=0)
        c = np.ones((n, 6), dtype=bool)
        st = np.full((n, 6), -1)
        for leg, pts in (swings or {}).items():
            path = np.vstack([self.feet[leg][None], np.asarray(pts, dtype=float)])
            f[:, leg] = polyline_stops(path, tau) if swing_stops else polyline(path, min_jerk(tau))
            c[:-1, leg] = False
            st[:-1, leg] = self._n - 1
        self._append(tau * duration, b, f, c, st, None)

    def joint_move(self, duration: float, start: np.ndarray, target: np.ndarray) -> None:
        """Joint-space phase from ``start`` to ``target`` (used when the start pose is not a
        known stance); the body is held in place and the feet are recorded by FK."""
        n = max(1, math.ceil(duration / SAMPLE_DT - 1e-9))
        tau = np.arange(1, n + 1) / n
        q = start + min_jerk(tau)[:, None] * (np.asarray(target) - start)
        b = np.repeat(self.body[None], n, axis=0)
        f = feet_from_link(b, feet_in_body(self.robot, q))
        self._append(tau * duration, b, f, np.ones((n, 6), dtype=bool), np.full((n, 6), -1), q)

    def hold(self, duration: float) -> None:
        self.move(duration)

    def _append(self, t: np.ndarray, b: np.ndarray, f: np.ndarray, c: np.ndarray,
                st: np.ndarray, q: np.ndarray | None) -> None:
        self._t.append(self.time + t)
        self._b.append(b)
        self._f.append(f)
        self._c.append(c)
        self._s.append(st)
        self._q.append(q)
        self.time += float(t[-1])
        self._n += len(t)
        self.body = b[-1].copy()
        self.feet = f[-1].copy()

    def last_joints(self) -> np.ndarray:
        """The joint vector (18,) of the last sample (solving the last phase if needed)."""
        q = self._q[-1]
        if q is None:
            q = joints_for_feet_in_body(self.robot, feet_to_link(self._b[-1], self._f[-1]))
            self._q[-1] = q
        return q[-1].copy()

    def checkpoint(self) -> Mark:
        """A mark to ``rollback`` to, or to ``build(since=mark)`` a trial of what follows."""
        return (len(self._t), self._n, self.time, self.body.copy(), self.feet.copy())

    def rollback(self, mark: Mark) -> None:
        """Forget every phase added after ``mark``."""
        k, self._n, self.time, body, feet = mark
        for lst in self._lists():
            del lst[k:]
        self.body, self.feet = body.copy(), feet.copy()

    def state(self) -> PlannerState:
        """A hashable record of everything the next phase depends on: body, feet, time and
        sample count (equal states plan equal phases from equal commands)."""
        return self.name, self.body.tobytes(), self.feet.tobytes(), self.time, self._n

    def since(self, mark: Mark) -> Added:
        """What was added after ``mark`` and the state it ends in, for ``redo`` from that same
        state later (a trial worth keeping for the next time it is tried)."""
        k = mark[0]
        added = (tuple(self._t[k:]), tuple(self._b[k:]), tuple(self._f[k:]),
                 tuple(self._c[k:]), tuple(self._s[k:]), tuple(self._q[k:]))
        return added, self._n, self.time, self.body.copy(), self.feet.copy()

    def redo(self, added: Added) -> None:
        """Add again what ``since`` recorded; the planner must be in the state it started from."""
        (t, b, f, c, st, q), self._n, self.time, body, feet = added
        self._t.extend(t)
        self._b.extend(b)
        self._f.extend(f)
        self._c.extend(c)
        self._s.extend(st)
        self._q.extend(q)
        self.body, self.feet = body.copy(), feet.copy()

    def _lists(self) -> tuple[list[np.ndarray] | list[np.ndarray | None], ...]:
        return self._t, self._b, self._f, self._c, self._s, self._q

    def build(self, since: Mark | None = None) -> Motion:
        """Solve IK on every sample and return the Motion; KinematicsError names when and where.

        With ``since`` (a checkpoint), only the phases added after it (a trial to check)."""
        first = 0 if since is None else since[0]
        solved: list[np.ndarray] = []
        for k in range(first, len(self._q)):
            q = self._q[k]
            if q is None:
                link = feet_to_link(self._b[k], self._f[k])
                try:
                    q = joints_for_feet_in_body(self.robot, link)
                except KinematicsError as exc:
                    i = min(exc.sample, len(self._t[k]) - 1)
                    raise KinematicsError(
                        exc.leg, exc.joint, f"{exc.detail} (in '{self.name}' at "
                        f"t={self._t[k][i]:.2f} s)", exc.sample) from None
                self._q[k] = q
            solved.append(q)
        sl = slice(first, None)
        return Motion(self.name, np.concatenate(self._t[sl]), np.concatenate(solved),
                      np.concatenate(self._b[sl]), np.concatenate(self._f[sl]),
                      np.concatenate(self._c[sl]), np.concatenate(self._s[sl]), self.robot)
