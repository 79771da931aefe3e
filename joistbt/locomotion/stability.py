"""Static stability: the centre of mass over the support polygon of the feet that are down.

The CoM comes from the robot file's masses (torso at base_link, each leg link at its
midpoint, placed by FK). The margin is the signed distance from the CoM's floor
projection to the edge of the convex hull of the standing feet: positive inside.
"""

from __future__ import annotations

import itertools

import numpy as np

from joistbt.locomotion.geometry import RobotModel
from joistbt.locomotion.ik import leg_frames
from joistbt.locomotion.plan import feet_from_link


def leg_points(robot: RobotModel, joints: np.ndarray) -> np.ndarray:
    """Joint and foot positions in base_link, (..., 6, 4, 3): coxa joint, femur joint, knee,
    foot, for joints (..., 18)."""
    q = np.asarray(joints, dtype=float).reshape(*np.shape(joints)[:-1], 6, 3)
    q0, q1, q2 = q[..., 0], q[..., 1], q[..., 2]
    r1 = np.full_like(q1, robot.coxa)
    r2 = r1 + robot.femur * np.cos(q1)
    z2 = robot.femur * np.sin(q1)
    r3 = r2 + robot.tibia * np.sin(q1 + q2)
    z3 = z2 - robot.tibia * np.cos(q1 + q2)
    r = np.stack([np.zeros_like(r1), r1, r2, r3], axis=-1)  # (..., 6, 4)
    z = np.stack([np.zeros_like(r1), np.zeros_like(r1), z2, z3], axis=-1)
    local = np.stack([r * np.cos(q0)[..., None], r * np.sin(q0)[..., None], z], axis=-1)
    pos, rot = leg_frames(robot)
    return np.matmul(rot[:, None], local[..., None])[..., 0] + pos[:, None, :]


def leg_points_in_plan(robot: RobotModel, body: np.ndarray, joints: np.ndarray) -> np.ndarray:
    """leg_points for samples (N, 18) at body poses (N, 6), in the plan frame: (N, 6, 4, 3)."""
    pts = leg_points(robot, joints)  # (N, 6, 4, 3)
    n = len(pts)
    flat = feet_from_link(body, pts.reshape(n, 24, 3))
    return flat.reshape(n, 6, 4, 3)


def centre_of_mass(robot: RobotModel, body: np.ndarray, joints: np.ndarray) -> np.ndarray:
    """CoM (N, 3) in the plan frame for body poses (N, 6) and joints (N, 18)."""
    body = np.atleast_2d(body)
    return centre_of_mass_of_points(robot, body,
                                    leg_points_in_plan(robot, body, np.atleast_2d(joints)))


def centre_of_mass_of_points(robot: RobotModel, body: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """CoM (N, 3) from body poses (N, 6) and their leg_points_in_plan (N, 6, 4, 3), for callers
    that already have the points."""
    b = robot.body
    mids = 0.5 * (pts[:, :, 1:] + pts[:, :, :-1])  # (N, 6, 3 links, 3)
    masses = np.array([b.coxa_link_mass, b.femur_link_mass, b.tibia_link_mass])
    legs = np.einsum("k,nlkj->nj", masses, mids)
    torso = b.mass * body[:, :3]
    return (legs + torso) / b.total_mass


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise hull (M, 2) of points (K, 2) (Andrew's monotone chain)."""
    pts = sorted({(float(x), float(y)) for x, y in points})
    if len(pts) <= 2:
        return np.array(pts)

    def half(seq: list[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for p in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 1e-15:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def polygon_margin(polygon: np.ndarray, point: np.ndarray) -> float:
    """Signed distance from ``point`` (2,) to the edges of a CCW convex polygon: + inside.
    Fewer than three vertices: minus the distance to them (never stable)."""
    if len(polygon) < 3:
        if len(polygon) == 0:
            return -np.inf
        return -float(np.min(np.linalg.norm(polygon - point, axis=1)))
    a = polygon
    b = np.roll(polygon, -1, axis=0)
    edge = b - a
    length = np.linalg.norm(edge, axis=1)
    cross = edge[:, 0] * (point[1] - a[:, 1]) - edge[:, 1] * (point[0] - a[:, 0])
    signed = cross / length
    if np.all(signed >= 0):
        return float(signed.min())
    # outside: distance to the nearest edge segment, negative
    t = np.clip(((point - a) * edge).sum(axis=1) / (length ** 2), 0.0, 1.0)
    nearest = a + t[:, None] * edge
    return -float(np.min(np.linalg.norm(nearest - point, axis=1)))


def polygon_margins(polygon: np.ndarray, points: np.ndarray) -> np.ndarray:
    """polygon_margin for many points (N, 2) at once."""
    pts = np.atleast_2d(points)
    if len(polygon) < 3:
        if len(polygon) == 0:
            return np.full(len(pts), -np.inf)
        return -np.min(np.linalg.norm(pts[:, None, :] - polygon[None], axis=2), axis=1)
    a = polygon[None]
    edge = np.roll(polygon, -1, axis=0)[None] - a
    length = np.linalg.norm(edge, axis=2)
    rel = pts[:, None, :] - a
    signed = (edge[..., 0] * rel[..., 1] - edge[..., 1] * rel[..., 0]) / length
    t = np.clip((rel * edge).sum(axis=2) / length ** 2, 0.0, 1.0)
    dist = np.linalg.norm(rel - t[..., None] * edge, axis=2).min(axis=1)
    inside = np.all(signed >= 0, axis=1)
    return np.where(inside, signed.min(axis=1), -dist)


def margins(feet: np.ndarray, contact: np.ndarray, com_xy: np.ndarray) -> np.ndarray:
    """Support margins (N,) for feet (N, 6, 2|3), contacts (N, 6) and CoM (N, 2); samples that
    share contacts and standing feet share one hull."""
    n = len(com_xy)
    key = np.concatenate([contact.astype(float),
                          (feet[:, :, :2] * contact[:, :, None]).reshape(n, 12)], axis=1)
    change = np.any(np.abs(np.diff(key, axis=0)) > 1e-12, axis=1)
    bounds = np.concatenate([[0], np.flatnonzero(change) + 1, [n]])
    out = np.empty(n)
    for start, end in itertools.pairwise(bounds):
        c0 = contact[start]
        out[start:end] = polygon_margins(convex_hull(feet[start, c0, :2]), com_xy[start:end])
    return out
