"""The hexapod's geometry and servo facts, loaded from a robot YAML file.

Joint convention (one for IK, the URDF and the servo map):

- Leg frame: origin at the coxa joint, +X along the leg's mount yaw (outward), +Z up.
  Coxa joints lie in the body's horizontal mid-plane (``base_link``).
- coxa ``q0``: rotation about +Z; 0 points the leg along its mount yaw.
- femur ``q1``: 0 is a horizontal femur; positive raises the knee (axis -Y of the coxa link).
- tibia ``q2``: 0 is a tibia at right angles to the femur (straight down when the femur
  is horizontal); positive swings the foot outward (axis -Y of the femur link).

In the leg's vertical plane the foot is at
``r = coxa + femur*cos(q1) + tibia*sin(q1+q2)``, ``z = femur*sin(q1) - tibia*cos(q1+q2)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TypeVar

from joistbt.errors import JoistbtError, SourceError, did_you_mean
from joistbt.yamlreader import Reader
from joistbt.yamlsource import YMap, load

LEG_NAMES: tuple[str, ...] = (
    "left_front", "left_middle", "left_back", "right_front", "right_middle", "right_back",
)
JOINT_KINDS: tuple[str, ...] = ("coxa", "femur", "tibia")
JOINT_NAMES: tuple[str, ...] = tuple(f"{leg}_{j}" for leg in LEG_NAMES for j in JOINT_KINDS)
DEFAULT_ROBOT = "phantomx_ax18"


@dataclass(frozen=True)
class LegMount:
    """Where a leg's coxa joint sits on the body (m from the body centre, yaw in rad)."""

    name: str
    x: float
    y: float
    yaw: float


@dataclass(frozen=True)
class ServoSpec:
    """Facts of the servo model every joint uses (ROBOTIS AX-18A by default)."""

    model: str
    model_number: int
    counts: int
    range_deg: float
    center: int
    no_load_speed_rpm: float
    stall_torque_nm: float
    continuous_torque_nm: float
    speed_unit_rpm: float
    mass_kg: float
    # Compliance registers (AX-18A control table, factory values): within ``compliance_margin``
    # counts of the goal the servo pushes with ``punch`` (of 1023 torque units); beyond it the
    # torque rises linearly to the limit over ``compliance_slope`` counts. The servo is a
    # P-controller, not a rigid lock, and that is what lets six stiff legs share a load.
    compliance_margin: int = 1
    compliance_slope: int = 32
    punch: int = 32

    @property
    def compliance_stiffness(self) -> float:
        """Torque per radian of position error beyond the margin (N m/rad)."""
        return self.stall_torque_nm / (self.compliance_slope * self.rad_per_count)

    @property
    def punch_torque(self) -> float:
        """The least torque (N m) the servo pushes with when off its goal."""
        return self.stall_torque_nm * self.punch / 1023.0

    @property
    def rad_per_count(self) -> float:
        return math.radians(self.range_deg) / (self.counts - 1)

    @property
    def max_speed(self) -> float:
        """No-load speed in rad/s."""
        return self.no_load_speed_rpm * 2.0 * math.pi / 60.0

    def speed_to_units(self, speed: float) -> int:
        """Moving Speed register value for ``speed`` rad/s: 1..1023, never 0 ("no limit")."""
        rpm = abs(speed) * 60.0 / (2.0 * math.pi)
        return int(min(1023, max(1, round(rpm / self.speed_unit_rpm))))


@dataclass(frozen=True)
class ServoChannel:
    """How one joint is wired: its Dynamixel ID, sign and the servo angle at joint zero."""

    joint: str
    id: int
    direction: int
    offset: float

    def to_counts(self, q: float, spec: ServoSpec) -> int:
        """Goal Position register value for joint angle ``q`` (rad)."""
        counts = spec.center + self.direction * (q + self.offset) / spec.rad_per_count
        return round(counts)

    def from_counts(self, counts: int, spec: ServoSpec) -> float:
        """Joint angle (rad) for a Present Position register value."""
        return self.direction * (counts - spec.center) * spec.rad_per_count - self.offset


@dataclass(frozen=True)
class BodySpec:
    """The torso as a box (m) and the masses (kg) that statics and stability use.

    ``mass`` is the torso with battery, electronics, camera and the six coxa
    servos; each leg adds ``coxa_link_mass`` (femur servo and bracket),
    ``femur_link_mass`` (tibia servo and bracket) and ``tibia_link_mass``.
    """

    length: float = 0.26
    width: float = 0.14
    thickness: float = 0.04
    mass: float = 1.20
    coxa_link_mass: float = 0.065
    femur_link_mass: float = 0.065
    tibia_link_mass: float = 0.04

    @property
    def total_mass(self) -> float:
        return self.mass + 6 * (self.coxa_link_mass + self.femur_link_mass + self.tibia_link_mass)


@dataclass(frozen=True)
class CollisionSpec:
    """Collision sizes of the legs (m), shared by the simulator's URDF and the climb planner's
    clearance checks: the foot is a sphere resting on the IK foot point (its bottom), the
    tibia a cylinder and the femur a bar, each measured from its centre line."""

    foot_radius: float = 0.010
    tibia_radius: float = 0.010
    femur_radius: float = 0.017


@dataclass(frozen=True)
class StanceSpec:
    """The nominal standing pose: body height above the floor (m), horizontal distance from
    each coxa joint to its foot along the mount yaw (m), and the sitting body height and foot
    distance (m): wider, so the femurs rise instead of folding over the coxa."""

    height: float = 0.15
    foot_radius: float = 0.13
    sit_height: float = 0.035
    sit_radius: float = 0.19


@dataclass(frozen=True)
class RobotModel:
    """A hexapod: segment lengths (m), leg mounts, joint limits (rad) and servo wiring."""

    name: str
    coxa: float
    femur: float
    tibia: float
    max_body_height: float
    legs: tuple[LegMount, ...]
    limits: dict[str, tuple[float, float]]
    servo: ServoSpec
    servos: dict[str, ServoChannel]
    body: BodySpec = BodySpec()
    stance: StanceSpec = StanceSpec()
    collision: CollisionSpec = CollisionSpec()

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The 18 joints in the order of every joint vector."""
        return JOINT_NAMES

    def leg(self, name: str) -> LegMount:
        for leg in self.legs:
            if leg.name == name:
                return leg
        raise KeyError(name)

    def channel_by_id(self, servo_id: int) -> ServoChannel:
        for channel in self.servos.values():
            if channel.id == servo_id:
                return channel
        raise KeyError(servo_id)


def _robot_path(name_or_path: str | Path) -> Path:
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml"):
        return p
    return Path(str(resources.files("joistbt") / "robots" / f"{name_or_path}.yaml"))


def builtin_robots() -> list[str]:
    folder = resources.files("joistbt") / "robots"
    return sorted(p.name.removesuffix(".yaml") for p in folder.iterdir()
                  if p.name.endswith(".yaml"))


def load_robot(name_or_path: str | Path = DEFAULT_ROBOT) -> RobotModel:
    """Load a robot file (a built-in name such as ``phantomx_ax18``, or a path)."""
    path = _robot_path(name_or_path)
    if not path.exists():
        raise JoistbtError(f"no robot file '{name_or_path}'"
                           f"{did_you_mean(str(name_or_path), builtin_robots())} "
                           f"(built-in: {', '.join(builtin_robots())})")
    root = load(path)
    r = Reader()
    required = ("name", "segments", "max_body_height", "legs", "limits_deg", "servo", "servos")
    top = r.mapping(root, "robot", (*required, "body", "stance", "collision"), required,
                    parent=root.mark)
    if top is None:
        raise SourceError(r.problems)
    body = _optional_spec(r, top, "body", BodySpec)
    stance = _optional_spec(r, top, "stance", StanceSpec)
    collision = _optional_spec(r, top, "collision", CollisionSpec)
    seg = r.mapping(top.get("segments"), "segments", JOINT_KINDS, JOINT_KINDS,
                    parent=top.mark)
    lengths = {k: r.measure(seg, k, "segments", positive=True) for k in JOINT_KINDS} if seg else {}
    legs_node = r.mapping(top.get("legs"), "legs", LEG_NAMES, LEG_NAMES, parent=top.mark)
    legs: list[LegMount] = []
    if legs_node is not None:
        for leg in LEG_NAMES:
            mount = ("x", "y", "yaw_deg")
            m = r.mapping(legs_node.get(leg), f"legs.{leg}", mount, mount, parent=legs_node.mark)
            if m is not None:
                legs.append(LegMount(leg, r.measure(m, "x", leg), r.measure(m, "y", leg),
                                     math.radians(r.measure(m, "yaw_deg", leg))))
    lim_node = r.mapping(top.get("limits_deg"), "limits_deg", JOINT_KINDS, JOINT_KINDS,
                         parent=top.mark)
    limits: dict[str, tuple[float, float]] = {}
    if lim_node is not None:
        for k in JOINT_KINDS:
            pair = lim_node.get(k)
            v = pair.plain() if pair is not None else None
            if (not isinstance(v, list) or len(v) != 2
                    or not all(isinstance(a, (int, float)) for a in v) or v[0] >= v[1]):
                mark = pair.mark if pair is not None else lim_node.mark
                r.fail(mark, f"limits_deg.{k}: expected [low, high] in degrees with low < high")
                continue
            limits[k] = (math.radians(v[0]), math.radians(v[1]))
    compliance_keys = ("compliance_margin", "compliance_slope", "punch")
    servo_keys = tuple(k for k in ServoSpec.__dataclass_fields__ if k not in compliance_keys)
    s = r.mapping(top.get("servo"), "servo", (*servo_keys, *compliance_keys), servo_keys,
                  parent=top.mark)
    spec = None
    if s is not None:
        raw = s.plain()
        try:
            spec = ServoSpec(model=str(raw["model"]), model_number=int(raw["model_number"]),
                             counts=int(raw["counts"]), range_deg=float(raw["range_deg"]),
                             center=int(raw["center"]),
                             no_load_speed_rpm=float(raw["no_load_speed_rpm"]),
                             stall_torque_nm=float(raw["stall_torque_nm"]),
                             continuous_torque_nm=float(raw["continuous_torque_nm"]),
                             speed_unit_rpm=float(raw["speed_unit_rpm"]),
                             mass_kg=float(raw["mass_kg"]),
                             **{k: int(raw[k]) for k in compliance_keys if k in raw})
        except (KeyError, TypeError, ValueError):
            r.fail(s.mark, "servo: expected the servo facts as numbers (see phantomx_ax18.yaml)")
        ranges = {"compliance_margin": (0, 255), "compliance_slope": (1, 254), "punch": (0, 1023)}
        for key, (lo, hi) in ranges.items():
            value = getattr(spec, key, lo)
            if not lo <= value <= hi:
                r.fail(s.keys[key], f"servo.{key}: expected a register value {lo}..{hi} (the "
                                    f"AX-18A control table), found {value}")
    servos_node = r.mapping(top.get("servos"), "servos", JOINT_NAMES, JOINT_NAMES,
                            parent=top.mark)
    servos: dict[str, ServoChannel] = {}
    seen_ids: dict[int, str] = {}
    if servos_node is not None:
        for joint in JOINT_NAMES:
            channel = ("id", "direction", "offset_deg")
            m = r.mapping(servos_node.get(joint), f"servos.{joint}", channel, channel,
                          parent=servos_node.mark)
            if m is None:
                continue
            sid, direction = m.plain().get("id"), m.plain().get("direction")
            if not isinstance(sid, int) or not 0 <= sid <= 253:
                r.fail(m.mark, f"servos.{joint}.id: expected an ID 0..253, found {sid!r}")
                continue
            if sid in seen_ids:
                r.fail(m.mark, f"servos.{joint}.id: ID {sid} is already used by {seen_ids[sid]}")
            seen_ids[sid] = joint
            if direction not in (1, -1):
                r.fail(m.mark, f"servos.{joint}.direction: expected 1 or -1, found {direction!r}")
                continue
            servos[joint] = ServoChannel(joint, sid, direction,
                                         math.radians(r.measure(m, "offset_deg", joint)))
    if r.problems or spec is None:
        raise SourceError(r.problems)
    return RobotModel(
        name=str(top.plain()["name"]), coxa=lengths["coxa"], femur=lengths["femur"],
        tibia=lengths["tibia"], max_body_height=r.measure(top, "max_body_height", "robot", True),
        legs=tuple(legs), limits=limits, servo=spec, servos=servos, body=body, stance=stance,
        collision=collision,
    )


_Spec = TypeVar("_Spec", BodySpec, StanceSpec, CollisionSpec)


def _optional_spec(r: Reader, top: YMap, key: str, cls: type[_Spec]) -> _Spec:
    """Read an optional section of positive numbers into dataclass ``cls`` (defaults if absent)."""
    node = top.get(key)
    if node is None:
        return cls()
    fields = tuple(cls.__dataclass_fields__)
    yaml_keys = tuple(f.replace("mass", "mass_kg") if f.endswith("mass") else f for f in fields)
    m = r.mapping(node, key, yaml_keys, parent=top.mark)
    if m is None:
        return cls()
    given = {f: r.measure(m, k, key, positive=True) for f, k in zip(fields, yaml_keys, strict=True)
             if k in m}
    return cls(**{f: v for f, v in given.items() if not math.isnan(v)})
