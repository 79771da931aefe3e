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
from joistbt.locomotion.stability import centre_of_mass, leg_points_in_plan

GRAVITY = 9.81


def foot_forces(feet_xy: np.ndarray, contact: np.ndarray, com_xy: np.ndarray,
                weight: float) -> np.ndarray:
    """Vertical ground forces (N, 6) on the feet (N, 6, 2) in contact (N, 6) balancing
    ``weight`` (N) at the CoM (N, 2): least-norm, negatives clipped and re-solved."""
    n = len(com_xy)
    out = np.zeros((n, 6))
    for i in range(n):
        active = contact[i].copy()
        for _ in range(6):
            idx = np.flatnonzero(active)
            if len(idx) == 0:
                break
            rel = feet_xy[i, idx] - com_xy[i]
            a = np.vstack([np.ones(len(idx)), rel[:, 0], rel[:, 1]])
            f = np.linalg.lstsq(a, np.array([weight, 0.0, 0.0]), rcond=None)[0]
            if np.all(f >= -1e-9) or len(idx) <= 1:
                out[i, idx] = np.maximum(f, 0.0)
                break
            active[idx[int(np.argmin(f))]] = False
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
    com = centre_of_mass(robot, body, q)
    mass = robot.body.total_mass
    contact = motion.contact[idx]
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
    z_axis = rot[:, :, 2][:, None, :].repeat(6, axis=1)
    b = robot.body
    up = np.array([0.0, 0.0, 1.0])
    f_foot = forces[..., None] * up  # (M, 6, 3)
    w_femur = -b.femur_link_mass * GRAVITY * up
    w_tibia = -b.tibia_link_mass * GRAVITY * up
    w_coxa = -b.coxa_link_mass * GRAVITY * up
    mid_coxa = 0.5 * (pts[:, :, 0] + pts[:, :, 1])
    mid_femur = 0.5 * (pts[:, :, 1] + pts[:, :, 2])
    mid_tibia = 0.5 * (pts[:, :, 2] + pts[:, :, 3])

    def moment(about: np.ndarray, at: np.ndarray, force: np.ndarray) -> np.ndarray:
        return np.cross(at - about, force)

    m_tibia = moment(pts[:, :, 2], pts[:, :, 3], f_foot) + moment(pts[:, :, 2], mid_tibia, w_tibia)
    m_femur = (moment(pts[:, :, 1], pts[:, :, 3], f_foot)
               + moment(pts[:, :, 1], mid_tibia, w_tibia)
               + moment(pts[:, :, 1], mid_femur, w_femur))
    m_coxa = (moment(pts[:, :, 0], pts[:, :, 3], f_foot)
              + moment(pts[:, :, 0], mid_tibia, w_tibia)
              + moment(pts[:, :, 0], mid_femur, w_femur)
              + moment(pts[:, :, 0], mid_coxa, w_coxa))
    tau = np.stack([np.abs((m_coxa * z_axis).sum(-1)), np.abs((m_femur * axis).sum(-1)),
                    np.abs((m_tibia * axis).sum(-1))], axis=-1)  # (M, 6, 3)
    return tau.reshape(len(idx), 18)
