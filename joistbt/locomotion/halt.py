"""Stopping a motion midway safely: lifted feet retrace their swing back to where they left
their support while the body holds still, so the support polygon only grows."""

from __future__ import annotations

import math

import numpy as np

from joistbt.locomotion.ik import KinematicsError
from joistbt.locomotion.motion import SAMPLE_DT, Motion
from joistbt.locomotion.plan import feet_to_link, min_jerk, polyline

MIN_HALT_TIME = 0.2  # s: the shortest set-down, also the hold when nothing is lifted


def halt_motion(m: Motion, t: float) -> Motion:
    """The safe ending of ``m`` from time ``t`` (see Motion.halt)."""
    from joistbt.locomotion.ik import joints_for_feet_in_body

    if m.robot is None:
        raise ValueError(f"cannot halt '{m.name}': the motion has no robot model to solve IK on")
    robot = m.robot
    t = min(max(float(t), 0.0), m.duration)
    i, a = m._locate(t)
    k = i + 1 if a > 0.0 else i  # the sample at or just after t: its contacts and swings apply
    q_t = m.joints(t)
    body_t = m.body_at(t)
    feet_t = (1.0 - a) * m.feet[i] + a * m.feet[min(i + 1, len(m.times) - 1)]
    lifted = [j for j in range(6) if not m.contact[k, j] and m.swing_start[k, j] >= 0]
    paths: dict[int, np.ndarray] = {}
    elapsed = 0.0
    for j in lifted:
        s = int(m.swing_start[k, j])
        back = np.vstack([feet_t[j][None], m.feet[i:s - 1 if s > 0 else None:-1, j]])
        paths[j] = back
        elapsed = max(elapsed, t - float(m.times[s]))
    duration = max(MIN_HALT_TIME, elapsed)
    n = max(1, math.ceil(duration / SAMPLE_DT - 1e-9))
    tau = np.arange(n + 1) / n
    feet = np.repeat(feet_t[None], n + 1, axis=0)
    for j, path in paths.items():
        feet[:, j] = polyline(path, min_jerk(tau))
    body = np.repeat(body_t[None], n + 1, axis=0)
    contact = np.ones((n + 1, 6), dtype=bool)
    swing = np.full((n + 1, 6), -1)
    for j in paths:
        contact[:-1, j] = False
        swing[:-1, j] = 0
    try:
        q = joints_for_feet_in_body(robot, feet_to_link(body, feet))
    except KinematicsError as exc:
        raise KinematicsError(exc.leg, exc.joint, f"cannot set the foot back down when halting "
                              f"'{m.name}' at t={t:.2f} s") from None
    q[0] = q_t
    # Re-express in the halt's own plan frame: base_footprint under the body at t.
    c, s_ = math.cos(body_t[5]), math.sin(body_t[5])
    rot = np.array([[c, s_, 0.0], [-s_, c, 0.0], [0.0, 0.0, 1.0]])
    origin = np.array([body_t[0], body_t[1], 0.0])
    feet_local = (feet - origin) @ rot.T
    body_local = body.copy()
    body_local[:, :3] = (body[:, :3] - origin) @ rot.T
    body_local[:, 5] = 0.0
    return Motion(f"{m.name}/halt", tau * duration, q, body_local, feet_local, contact, swing,
                  robot)
