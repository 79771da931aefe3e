"""What every trial step of the climb is checked against: clearances, stability, torque."""

from __future__ import annotations

import numpy as np

from joistbt.locomotion.clearance import (
    Box2D,
    body_box_distances,
    point_box_distance,
    segment_box_distance,
)
from joistbt.locomotion.climb.params import ClimbParams
from joistbt.locomotion.geometry import LEG_NAMES, RobotModel
from joistbt.locomotion.motion import Motion
from joistbt.locomotion.stability import centre_of_mass_of_points, leg_points_in_plan, margins
from joistbt.locomotion.statics import torques_of_points

START_SLACK = 2e-4  # m: a leg back where the stage began measures this much nearer (IK)


def leg_clearances(robot: RobotModel, m: Motion, box: Box2D
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per sample and leg (N, 6): foot sphere, femur and tibia surface distances (m) to the
    joist ``box``; and the leg points (N, 6, 4, 3) they were measured on."""
    col = robot.collision
    pts = leg_points_in_plan(robot, m.body, m.positions)  # (N, 6, 4, 3)
    sphere = pts[:, :, 3].copy()
    sphere[..., 2] += col.foot_radius
    side = sphere[..., [0, 2]]
    foot = point_box_distance(box, side.reshape(-1, 2)).reshape(side.shape[:2]) - col.foot_radius
    # femur (femur joint to knee) and tibia (knee to foot sphere) in one call: (N, 6, 2)
    ends = np.stack([pts[:, :, 2], sphere], axis=2)[..., [0, 2]]
    legs = segment_box_distance(box, pts[:, :, 1:3][..., [0, 2]], ends)
    return foot, legs[..., 0] - col.femur_radius, legs[..., 1] - col.tibia_radius, pts


def check_sample_set(robot: RobotModel, m: Motion, box: Box2D, p: ClimbParams,
                     start: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
                     ) -> str | None:
    """The first rule a sampled motion breaks near the joist ``box``, or None. Rules: lifted
    foot spheres ``clearance`` from the box, femur and tibia surfaces ``leg_clearance``,
    the body box ``body_clearance``, CoM ``stability_margin`` inside the standing feet,
    static servo torque at most ``max_static_torque``.

    ``start``: the (6,) foot, femur and tibia clearances where the legs stood when the
    stage began (default: the motion's first sample). A leg that stood nearer than its
    margin (its foot landed short of the estimate, which is about 1 cm off) may move from
    there, never nearer; a lifted foot at least ``leg_clearance`` from the box."""
    foot, femur, tibia, pts = leg_clearances(robot, m, box)
    foot0, femur0, tibia0 = start if start is not None else (foot[0], femur[0], tibia[0])
    lifted = ~m.contact
    if lifted.any():
        need = np.maximum(np.minimum(foot0 - START_SLACK, p.clearance), p.leg_clearance)
        short = np.where(lifted, foot - need[None, :], np.inf)
        if short.min() < -1e-9:
            i, j = np.unravel_index(int(np.argmin(short)), short.shape)
            return (f"{LEG_NAMES[j]} foot passes {foot[i, j]:.3f} m from the joist "
                    f"(needs {need[j]:.3f} m)")
    for name, d, d0 in (("femur", femur, femur0), ("tibia", tibia, tibia0)):
        need = np.minimum(d0 - START_SLACK, p.leg_clearance)
        short = d - need[None, :]
        if short.min() < -1e-9:
            i, j = np.unravel_index(int(np.argmin(short)), short.shape)
            return (f"{LEG_NAMES[j]} {name} passes {d[i, j]:.3f} m from the joist "
                    f"(needs {need[j]:.3f} m)")
    d = body_box_distances(robot, box, m.body)
    if d.min() < p.body_clearance - 1e-9:
        return f"body passes {d.min():.3f} m from the joist (needs {p.body_clearance:.3f} m)"
    com = centre_of_mass_of_points(robot, m.body, pts)
    marg = margins(m.feet, m.contact, com[:, :2])
    if marg.min() < p.stability_margin - 1e-9:
        worst = int(np.argmin(marg))
        up = ", ".join(LEG_NAMES[j] for j in range(6) if not m.contact[worst, j]) or "no leg"
        return (f"stability margin {marg[worst]:.3f} m with {up} lifted "
                f"(needs {p.stability_margin:.3f} m)")
    idx = np.arange(0, len(m.times), 10)  # static_torques(robot, m, stride=10, ...)
    tau = torques_of_points(robot, m.body[idx], m.positions[idx], m.contact[idx], pts[idx],
                            com[idx], share_factor=p.load_share_factor)
    if tau.max() > p.max_static_torque + 1e-9:
        joint = int(np.unravel_index(int(np.argmax(tau)), tau.shape)[1])
        return (f"{robot.joint_names[joint]} would hold {tau.max():.2f} N m "
                f"(allowed {p.max_static_torque:.2f} N m)")
    return None


def beyond_gap(robot: RobotModel, p: ClimbParams) -> float:
    """How far (m) a landed foot's centre must stand past the far face for a stage to start
    from it: its sphere clear by ``leg_clearance``. A foot landed ``land_margin`` past the
    estimate stands a little nearer or farther than planned (the estimate is about 1 cm
    off, the feet slip); one that stays put need not clear the face by a swing's margin."""
    return robot.collision.foot_radius + p.leg_clearance
