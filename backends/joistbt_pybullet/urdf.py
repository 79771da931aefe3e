"""The hexapod's URDF, generated at run time from the RobotModel so the two never drift apart.

Axes follow the joint convention of ``joistbt/locomotion/geometry.py``: coxa about
+Z at the leg's mount yaw, femur and tibia about -Y, tibia straight down at zero.
Each leg ends in a separate ``foot`` link (a sphere whose bottom point is the IK
foot point when the tibia is vertical), so ground truth can tell a foot standing
on a joist from a shin hitting it.

Masses: the robot file's ``body`` section when it has one (2.22 kg for phantomx_ax18),
else these estimates (2.37 kg), both within the 2-2.5 kg of a PhantomX with an L515:
- AX-18A: 54.5 g each (ROBOTIS AX-18A e-manual; the robot file's ``servo.mass_kg``);
  the coxa servos sit in the body, femur and tibia servos ride on coxa and femur links.
- Brackets: F2/F3 brackets and the tibia plate about 20-30 g a link (Trossen/Interbotix
  PhantomX Mark III bill of materials; weights estimated from the aluminium parts).
- Body: two plates + ArbotiX-M + 3S 1000 mAh LiPo + onboard computer, about 0.78 kg
  (estimate), plus 6 coxa servos; the L515 is 100 g (Intel L515 datasheet) on a mast.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from joistbt.locomotion.geometry import LEG_NAMES, RobotModel

BODY_SIZE = (0.26, 0.14, 0.04)  # m: length, width, thickness of the body's collision box
BODY_FRAME_MASS = 0.78  # kg: plates, controller, battery, computer (estimate, see docstring)
CAMERA_MASS = 0.100  # kg: Intel RealSense L515 datasheet
BRACKET_MASS = {"coxa": 0.020, "femur": 0.030, "tibia": 0.030}  # kg, estimates
FOOT_RADIUS = 0.010  # m
FOOT_MASS = 0.005  # kg: the rubber foot tip
SHIN_RADIUS = 0.010  # m: tibia collision cylinder
FEMUR_RADIUS = 0.017  # m: femur collision cylinder (the tibia servo rides on it)
CAMERA_BOX = (0.026, 0.061, 0.061)  # m: the L515 is a 61 mm disc, 26 mm deep (datasheet)


@dataclass(frozen=True)
class LinkNames:
    """Names of the links ground truth and the servo model look up."""

    body: str = "base_link"
    camera: str = "camera_link"

    @staticmethod
    def leg_link(leg: str, part: str) -> str:
        return f"{leg}_{part}_link"


def _box_inertia(m: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    return (m * (y * y + z * z) / 12.0, m * (x * x + z * z) / 12.0, m * (x * x + y * y) / 12.0)


def _cyl_inertia_x(m: float, r: float, length: float) -> tuple[float, float, float]:
    """A cylinder lying along X."""
    side = m * (3 * r * r + length * length) / 12.0
    return (m * r * r / 2.0, side, side)


def _inertial(m: float, xyz: tuple[float, float, float],
              inertia: tuple[float, float, float]) -> str:
    ixx, iyy, izz = (max(v, 1e-7) for v in inertia)
    return (f'<inertial><origin xyz="{xyz[0]:.5f} {xyz[1]:.5f} {xyz[2]:.5f}"/>'
            f'<mass value="{m:.5f}"/>'
            f'<inertia ixx="{ixx:.8f}" iyy="{iyy:.8f}" izz="{izz:.8f}" ixy="0" ixz="0" iyz="0"/>'
            f'</inertial>')


def _shape(kind: str, geometry: str, xyz: tuple[float, float, float], rpy: str = "0 0 0",
           colour: str | None = None) -> str:
    origin = f'<origin xyz="{xyz[0]:.5f} {xyz[1]:.5f} {xyz[2]:.5f}" rpy="{rpy}"/>'
    material = f'<material name="{colour}"/>' if colour and kind == "visual" else ""
    return f"<{kind}>{origin}<geometry>{geometry}</geometry>{material}</{kind}>"


def _both(geometry: str, xyz: tuple[float, float, float], rpy: str = "0 0 0",
          colour: str = "grey") -> str:
    return _shape("visual", geometry, xyz, rpy, colour) + _shape("collision", geometry, xyz, rpy)


def body_size(robot: RobotModel) -> tuple[float, float, float]:
    """The body's collision box (m): the robot file's ``body`` section when it has one."""
    spec = getattr(robot, "body", None)
    return (spec.length, spec.width, spec.thickness) if spec is not None else BODY_SIZE


def leg_radii(robot: RobotModel) -> tuple[float, float, float]:
    """(foot, tibia, femur) collision radii (m): the robot file's ``collision`` section, which
    the climb planner's clearance checks use too; else this module's defaults."""
    spec = getattr(robot, "collision", None)
    if spec is None:
        return FOOT_RADIUS, SHIN_RADIUS, FEMUR_RADIUS
    return spec.foot_radius, spec.tibia_radius, spec.femur_radius


def masses(robot: RobotModel) -> dict[str, float]:
    """Link masses (kg): from the robot file's ``body`` section when given (the locomotion
    statics use the same numbers), else from the servo mass and the bracket estimates."""
    spec = getattr(robot, "body", None)
    servo = robot.servo.mass_kg
    if spec is not None:
        torso, coxa, femur, tibia = (spec.mass, spec.coxa_link_mass, spec.femur_link_mass,
                                     spec.tibia_link_mass)
    else:
        torso = BODY_FRAME_MASS + 6 * servo + CAMERA_MASS
        coxa = BRACKET_MASS["coxa"] + servo
        femur = BRACKET_MASS["femur"] + servo
        tibia = BRACKET_MASS["tibia"] + FOOT_MASS
    return {"base_link": torso - CAMERA_MASS, "camera_link": CAMERA_MASS, "coxa": coxa,
            "femur": femur, "tibia": tibia - FOOT_MASS, "foot": FOOT_MASS}


def total_mass(robot: RobotModel) -> float:
    """Mass of the whole robot (kg) as the URDF gives it."""
    m = masses(robot)
    return m["base_link"] + m["camera_link"] + 6 * (m["coxa"] + m["femur"] + m["tibia"]
                                                   + m["foot"])


def _box(x: float, y: float, z: float) -> str:
    return f'<box size="{x:.4f} {y:.4f} {z:.4f}"/>'


def _cylinder(r: float, length: float) -> str:
    return f'<cylinder radius="{r:.4f}" length="{length:.4f}"/>'


def robot_urdf(robot: RobotModel, camera_forward: float = 0.25,
               camera_above: float = 0.20) -> str:
    """The URDF text of ``robot``: body, camera mast, and 6 legs of coxa, femur, tibia, foot."""
    foot_r, shin_r, femur_r = leg_radii(robot)
    lim = robot.limits
    effort = robot.servo.stall_torque_nm
    velocity = robot.servo.max_speed
    parts = [f'<?xml version="1.0"?>\n<robot name="{robot.name}">',
             '<material name="grey"><color rgba="0.35 0.35 0.38 1"/></material>',
             '<material name="dark"><color rgba="0.12 0.12 0.14 1"/></material>',
             '<material name="orange"><color rgba="0.95 0.55 0.1 1"/></material>']
    m = masses(robot)
    bx, by, bz = body_size(robot)
    body_mass = m["base_link"]
    parts.append('<link name="base_link">'
                 + _inertial(body_mass, (0, 0, 0), _box_inertia(body_mass, bx, by, bz))
                 + _both(_box(bx, by, bz), (0, 0, 0), colour="dark") + "</link>")
    cx, cy, cz = CAMERA_BOX
    parts.append('<link name="camera_link">'
                 + _inertial(CAMERA_MASS, (0, 0, 0), _box_inertia(CAMERA_MASS, cx, cy, cz))
                 + _both(_box(cx, cy, cz), (-cx / 2 - 0.001, 0, 0), colour="grey")  # behind lens
                 + _shape("visual", _cylinder(0.006, camera_above),
                          (-0.01, 0, -camera_above / 2), colour="grey")
                 + "</link>"
                 + '<joint name="camera_mount" type="fixed"><parent link="base_link"/>'
                 + f'<child link="camera_link"/><origin xyz="{camera_forward} 0 {camera_above}"/>'
                 + "</joint>")
    for leg_name in LEG_NAMES:
        leg = robot.leg(leg_name)
        coxa_link = LinkNames.leg_link(leg_name, "coxa")
        femur_link = LinkNames.leg_link(leg_name, "femur")
        tibia_link = LinkNames.leg_link(leg_name, "tibia")
        foot_link = LinkNames.leg_link(leg_name, "foot")
        # coxa link: bracket + the femur servo at its outer end
        m_coxa = m["coxa"]
        parts.append(f'<link name="{coxa_link}">'
                     + _inertial(m_coxa, (robot.coxa * 0.75, 0, 0),
                                 _box_inertia(m_coxa, robot.coxa, 0.035, 0.035))
                     + _both(_box(robot.coxa, 0.032, 0.032), (robot.coxa / 2, 0, 0))
                     + "</link>")
        parts.append(_joint(f"{leg_name}_coxa", "base_link", coxa_link, (leg.x, leg.y, 0.0),
                            f"0 0 {leg.yaw:.6f}", "0 0 1", lim["coxa"], effort, velocity))
        # femur link: bracket + the tibia servo near the knee
        m_femur = m["femur"]
        parts.append(f'<link name="{femur_link}">'
                     + _inertial(m_femur, (robot.femur * 0.7, 0, 0),
                                 _cyl_inertia_x(m_femur, 0.02, robot.femur))
                     + _both(_cylinder(femur_r, robot.femur - 0.01), (robot.femur / 2, 0, 0),
                             rpy=f"0 {math.pi / 2:.6f} 0")
                     + "</link>")
        parts.append(_joint(f"{leg_name}_femur", coxa_link, femur_link, (robot.coxa, 0.0, 0.0),
                            "0 0 0", "0 -1 0", lim["femur"], effort, velocity))
        # tibia link: a shin straight down at zero, ending where the foot sphere starts
        m_tibia = m["tibia"]
        shin = robot.tibia - 2 * foot_r
        ix, iy, _ = _cyl_inertia_x(m_tibia, shin_r, shin)
        parts.append(f'<link name="{tibia_link}">'
                     + _inertial(m_tibia, (0, 0, -shin / 2), (iy, iy, ix))
                     + _both(_cylinder(shin_r, shin), (0, 0, -shin / 2), colour="orange")
                     + "</link>")
        parts.append(_joint(f"{leg_name}_tibia", femur_link, tibia_link, (robot.femur, 0.0, 0.0),
                            "0 0 0", "0 -1 0", lim["tibia"], effort, velocity))
        r = foot_r
        parts.append(f'<link name="{foot_link}">'
                     + _inertial(FOOT_MASS, (0, 0, 0), (2 * FOOT_MASS * r * r / 5,) * 3)
                     + _both(f'<sphere radius="{r}"/>', (0, 0, 0), colour="dark") + "</link>"
                     + f'<joint name="{leg_name}_foot" type="fixed"><parent link="{tibia_link}"/>'
                     + f'<child link="{foot_link}"/><origin xyz="0 0 {-(robot.tibia - r):.5f}"/>'
                     + "</joint>")
    parts.append("</robot>\n")
    return "\n".join(parts)


def _joint(name: str, parent: str, child: str, xyz: tuple[float, float, float], rpy: str,
           axis: str, limits: tuple[float, float], effort: float, velocity: float) -> str:
    lo, hi = limits
    return (f'<joint name="{name}" type="revolute"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{xyz[0]:.5f} {xyz[1]:.5f} {xyz[2]:.5f}" '
            f'rpy="{rpy}"/><axis xyz="{axis}"/>'
            f'<limit lower="{lo:.6f}" upper="{hi:.6f}" effort="{effort}" '
            f'velocity="{velocity:.4f}"/>'
            f'<dynamics damping="0.0" friction="0.0"/></joint>')


__all__ = ["BODY_SIZE", "FOOT_RADIUS", "LinkNames", "body_size", "leg_radii", "masses",
           "robot_urdf", "total_mass"]
