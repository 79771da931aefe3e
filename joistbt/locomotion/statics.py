"""Static joint torques: what each servo holds on each sample, to compare with the AX-18A's
1.8 N m stall and about 0.36 N m continuous budget.

The robot's weight (robot file masses) is shared by the standing feet as vertical forces
that balance it (force and the two tipping moments about the CoM), the least-norm
solution when more than three feet are down; each leg's joints then hold its foot force
and the weight of the links beyond them. Horizontal foot forces are taken as zero, so
this is an estimate of the static load, not of dynamics or internal squeezing forces.
"""

from __future__ import annotations

import numpy as np

from joistbt.locomotion.geometry import RobotModel
from joistbt.locomotion.motion import Motion
from joistbt.locomotion.plan import rotations
from joistbt.locomotion.stability import centre_of_mass_of_points, leg_points_in_plan

GRAVITY = 9.81

_lstsq: np.ufunc | None
try:  # the stacked solver behind np.linalg.lstsq (which takes one system at a time)
    from numpy.linalg._umath_linalg import lstsq as _private_lstsq
except ImportError:  # pragma: no cover - a numpy without it: one lstsq call per system
    _lstsq = None
else:
    _lstsq = _private_lstsq


def _raise_lstsq(err: str, flag: int) -> None:
    raise np.linalg.LinAlgError("SVD did not converge in Linear Least Squares")


def _each_lstsq(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([np.linalg.lstsq(ak, b, rcond=None)[0] for ak in a]).reshape(len(a), -1)


def _least_norm(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.linalg.lstsq(a[k], b)[0] for each of the systems a (K, 3, m), b (3,): the same LAPACK
    solver (numpy's gufunc behind lstsq) on the whole stack at once, so bit for bit the same."""
    if _lstsq is None:
        return _each_lstsq(a, b)
    rcond = np.finfo(float).eps * max(a.shape[1:])  # lstsq's rcond=None
    rhs = np.broadcast_to(b[:, None], (len(a), len(b), 1))
    with np.errstate(call=_raise_lstsq, invalid="call", over="ignore", divide="ignore",
                     under="ignore"):
        return _lstsq(a, rhs, rcond, signature="ddd->ddid")[0][..., 0]


def _private_solver_works() -> bool:
    """Whether this numpy's private gufunc still takes the call above and agrees with lstsq:
    it is not public API, so a numpy that changed it gets the per-system loop instead."""
    a = np.array([[[1.0, 1.0, 1.0, 1.0], [0.1, -0.2, 0.3, -0.1], [0.2, 0.1, -0.3, 0.05]]])
    b = np.array([20.0, 0.0, 0.0])
    try:
        return bool(np.array_equal(_least_norm(a, b), _each_lstsq(a, b)))
    except Exception:  # any failure of a private API means: do not use it
        return False


if _lstsq is not None and not _private_solver_works():  # pragma: no cover - other numpy
    _lstsq = None


def foot_forces(feet_xy: np.ndarray, contact: np.ndarray, com_xy: np.ndarray,
                weight: float) -> np.ndarray:
    """Vertical ground forces (N, 6) on the feet (N, 6, 2) in contact (N, 6) balancing
    ``weight`` (N) at the CoM (N, 2): least-norm, negatives clipped and re-solved.

    Each round solves the samples that share a set of standing feet together."""
    n = len(com_xy)
    out = np.zeros((n, 6))
    active = np.array(contact, dtype=bool)
    pending = np.ones(n, dtype=bool)
    rhs = np.array([weight, 0.0, 0.0])
    for _ in range(6):
        rows = np.flatnonzero(pending)
        if len(rows) == 0:
            break
        keys = active[rows] @ (1 << np.arange(6))
        for key in np.unique(keys):
            sel = rows[keys == key]
            idx = np.flatnonzero(active[sel[0]])
            if len(idx) == 0:
                pending[sel] = False
                continue
            rel = feet_xy[sel[:, None], idx] - com_xy[sel, None]  # (K, m, 2)
            a = np.stack([np.ones(rel.shape[:2]), rel[..., 0], rel[..., 1]], axis=1)
            f = _least_norm(a, rhs)  # (K, m)
            done = np.all(f >= -1e-9, axis=1) | (len(idx) <= 1)
            out[sel[done, None], idx] = np.maximum(f[done], 0.0)
            pending[sel[done]] = False
            worst = idx[np.argmin(f[~done], axis=1)]
            active[sel[~done], worst] = False
    return out


def static_torques(robot: RobotModel, motion: Motion, stride: int = 1,
                   share_factor: float = 1.0) -> np.ndarray:
    """Absolute static torques (M, 18) N m on every ``stride``-th sample of ``motion``
    (coxa, femur, tibia per leg in joint-vector order).

    ``share_factor`` > 1 makes the estimate conservative where the stance is statically
    indeterminate (more than three feet down): each standing foot is taken to carry at
    least ``share_factor`` times an even share of the weight, as stiff position-controlled
    legs share load unevenly (a few mm of height error unloads a foot)."""
    idx = np.arange(0, len(motion.times), stride)
    body, q = motion.body[idx], motion.positions[idx]
    pts = leg_points_in_plan(robot, body, q)  # (M, 6, 4, 3): coxa, femur joint, knee, foot
    com = centre_of_mass_of_points(robot, body, pts)
    return torques_of_points(robot, body, q, motion.contact[idx], pts, com, share_factor)


def torques_of_points(robot: RobotModel, body: np.ndarray, q: np.ndarray, contact: np.ndarray,
                      pts: np.ndarray, com: np.ndarray, share_factor: float = 1.0) -> np.ndarray:
    """static_torques (M, 18) for samples given by body (M, 6), joints (M, 18), contacts
    (M, 6), their leg_points_in_plan (M, 6, 4, 3) and CoM (M, 3): for callers that have them."""
    mass = robot.body.total_mass
    forces = foot_forces(pts[:, :, 3, :2], contact, com[:, :2], mass * GRAVITY)
    if share_factor > 1.0:
        n = contact.sum(axis=1, keepdims=True)
        uneven = np.minimum(share_factor * mass * GRAVITY / np.maximum(n, 1), mass * GRAVITY)
        forces = np.where(contact & (n > 3), np.maximum(forces, uneven), forces)
    # joint axes in the plan frame: coxa = body z; femur and tibia = -Y of the coxa link
    rot = rotations(body[:, 3:6])  # (M, 3, 3)
    psi = np.array([leg.yaw for leg in robot.legs])[None, :] + q.reshape(-1, 6, 3)[:, :, 0]
    axis_link = np.stack([np.sin(psi), -np.cos(psi), np.zeros_like(psi)], axis=-1)
    axis = axis_link @ rot.transpose(0, 2, 1)  # (M, 6, 3)
    z_axis = rot[:, None, :2, 2]  # (M, 1, 2): x and y of the body z axis
    b = robot.body
    w_coxa, w_femur, w_tibia = (-m * GRAVITY for m in (b.coxa_link_mass, b.femur_link_mass,
                                                       b.tibia_link_mass))
    xy = pts[..., :2]  # every load is vertical: only the horizontal lever arms matter
    coxa, femur, knee, foot = xy[:, :, 0], xy[:, :, 1], xy[:, :, 2], xy[:, :, 3]
    mid_coxa, mid_femur, mid_tibia = 0.5 * (coxa + femur), 0.5 * (femur + knee), 0.5 * (knee + foot)

    def moment(about: np.ndarray, at: np.ndarray, force: np.ndarray | float) -> np.ndarray:
        """x, y (M, 6, 2) of the moment about ``about`` of the vertical ``force`` at ``at``:
        r x (0, 0, F) = (r_y F, -r_x F, 0)."""
        r = at - about
        return np.stack([r[..., 1] * force, -(r[..., 0] * force)], axis=-1)

    m_tibia = moment(knee, foot, forces) + moment(knee, mid_tibia, w_tibia)
    m_femur = (moment(femur, foot, forces) + moment(femur, mid_tibia, w_tibia)
               + moment(femur, mid_femur, w_femur))
    m_coxa = (moment(coxa, foot, forces) + moment(coxa, mid_tibia, w_tibia)
              + moment(coxa, mid_femur, w_femur) + moment(coxa, mid_coxa, w_coxa))

    def about_axis(m: np.ndarray, ax: np.ndarray) -> np.ndarray:
        return np.abs(m[..., 0] * ax[..., 0] + m[..., 1] * ax[..., 1])

    tau = np.stack([about_axis(m_coxa, z_axis), about_axis(m_femur, axis),
                    about_axis(m_tibia, axis)], axis=-1)  # (M, 6, 3)
    return tau.reshape(len(body), 18)
