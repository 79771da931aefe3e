"""Worlds: the joists, clutter, sensors and noise a simulated run happens in.

The world file contract is docs/design.md section 3.

A world file is YAML read through ``joistbt.yamlsource``, so every problem is
reported as ``file:line:col: message``; unknown keys are errors with a
did-you-mean hint, never silently ignored. Every number is finite and within a
physical range (positions on the simulated 30 m x 30 m floor, sizes up to a few
metres, at most ``MAX_JOISTS`` joists and ``MAX_CLUTTER`` clutter objects); a world
file's obstacles may not stand inside one another nor the standing robot start on one
(``joistbt.world_check``, each problem with the move that fixes it). Built-in worlds live
in ``joistbt/worlds/`` (the report's Table 2.5 as ``paper-test-1`` .. ``paper-test-7``,
attics); ``joistbt.world_text`` writes a World back out as a file.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from joistbt import world_check as check
from joistbt import world_layout as layout
from joistbt.errors import JoistbtError, Mark, Problem, SourceError, did_you_mean
from joistbt.perception.camera import L515_HFOV_DEG, L515_VFOV_DEG
from joistbt.yamlreader import Reader, finite
from joistbt.yamlsource import YMap, YNode, kind_name, load, parse

RESOLUTIONS: tuple[tuple[int, int], ...] = ((320, 240), (640, 480), (1024, 768))
HALF_SIZE_M = 15.0  # positions (m) lie on the simulated floor, 30 m x 30 m about the origin
MAX_CLUTTER_SIZE_M = 5.0  # a box's side; cylinders up to 2 m radius and 3 m high
MAX_JOISTS = 100
MAX_CLUTTER = 500  # each is a body the simulator collides with the robot every step
MAX_SECONDS = 86_400.0  # fault times (s): a day
# A world file's size and parsed values: 100 joists and 500 clutter objects take some 60 kB
# written out one a line, so a larger file is refused before it is parsed (parsing costs
# about 13 ms a kB); the value count reaches the count checks and bounds an alias bomb.
MAX_FILE_BYTES = 128 * 1024
MAX_NODES = 100_000


@dataclass(frozen=True)
class RobotStart:
    """Start pose of ``base_footprint`` in ``world`` (m, rad)."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0


@dataclass(frozen=True)
class Joist:
    """A joist lying on the floor: footprint centre (m), yaw (rad, 0 = long axis along world Y)."""

    x: float
    y: float
    yaw: float
    height: float
    width: float
    length: float

    def axes(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """Unit vectors (across, along) of the joist in ``world``: across is its width direction."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return (c, s), (-s, c)


@dataclass(frozen=True)
class Clutter:
    """An obstacle that is not a joist: a box (``size`` x, y, z) or an upright cylinder."""

    shape: str
    x: float
    y: float
    yaw: float = 0.0
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.0
    height: float = 0.0


@dataclass(frozen=True)
class CameraSettings:
    """The simulated L515's mount on ``base_link`` and its output.

    ``forward``/``above_body``: offset of the camera from ``base_link`` (the
    report's fixed 0.25 m ahead, 0.20 m above; at a 0.15 m body height the camera
    is the design's 0.35 m above the floor). ``drop_rate`` loses that fraction of
    frames on the way (a seeded draw per capture), as a stalled pipeline would.
    ``mount_pitch_error``/``mount_roll_error`` (rad) are how far the camera really sits
    off its nominal ``pitch`` and off level about its view axis: the simulator renders
    depth and moves the IMU with them, while the robot knows only the nominal mount.
    """

    forward: float = 0.25
    above_body: float = 0.20
    pitch: float = math.radians(75.0)
    width: int = 320
    height: int = 240
    rate_hz: float = 3.0
    hfov_deg: float = L515_HFOV_DEG
    vfov_deg: float = L515_VFOV_DEG
    enabled: bool = True
    drop_rate: float = 0.0  # fraction of captured frames never delivered (seeded)
    mount_pitch_error: float = 0.0  # rad, unknown to the robot
    mount_roll_error: float = 0.0  # rad about the optical axis, unknown to the robot


@dataclass(frozen=True)
class NoiseSettings:
    """Depth noise: std grows linearly with range (L515: about 2.5 mm at 1 m), pixel
    dropouts (fraction), specular reflections on the floor in front of joists
    (fraction of the floor pixels whose mirror ray hits a joist), constant range bias, and
    flying pixels (fraction of the pixels within 2 px of a depth edge that return a range
    between the two sides, as the L515's beam straddling a joist's edge does)."""

    depth_std_at_1m: float = 0.0025
    dropout: float = 0.0
    reflections: float = 0.0
    bias: float = 0.0
    flying_pixels: float = 0.0


# BMI085 datasheet (BST-BMI085-DS001): gyro noise density 0.014 deg/s/sqrt(Hz), accelerometer
# 160 ug/sqrt(Hz), zero-g offset 20 mg typical. The gyro's zero-rate offset is up to 1 deg/s
# untrimmed; 0.1 deg/s is what is left after the device's IMU calibration. The datasheet gives
# no bias instability: the walks are typical of consumer MEMS IMUs (about 2e-5 rad/s^2/sqrt(Hz)
# and 3e-3 m/s^3/sqrt(Hz), the order visual-inertial calibrations find for such parts).
MG = 9.80665e-3  # m/s^2 per milli-g
UG = 9.80665e-6  # m/s^2 per micro-g


@dataclass(frozen=True)
class ImuSettings:
    """The camera IMU (the L515's Bosch BMI085) as simulated, SI units.

    Noise densities are per sqrt(Hz) (a sample's std is density x sqrt(rate_hz)); the
    biases are each axis's fixed per-run offset std; the walks are how fast the biases
    wander, per sqrt(s). ``stall_after``: no samples after this time (s, None = never);
    ``nan_after``: samples after this time carry NaN (None = never). ``enabled`` false is
    a robot with no IMU: no samples at all.
    """

    enabled: bool = True
    rate_hz: float = 200.0
    gyro_noise_density: float = math.radians(0.014)  # rad/s/sqrt(Hz)
    gyro_bias: float = math.radians(0.1)  # rad/s
    gyro_bias_walk: float = math.radians(0.001)  # rad/s/sqrt(s)
    accel_noise_density: float = 160.0 * UG  # m/s^2/sqrt(Hz)
    accel_bias: float = 20.0 * MG  # m/s^2
    accel_bias_walk: float = 0.3 * MG  # m/s^2/sqrt(s)
    stall_after: float | None = None
    nan_after: float | None = None


@dataclass(frozen=True)
class JointSettings:
    """Joint-feedback faults: after ``stop_updating_after`` (s, None = never) the servos'
    reported state stops changing, stamp included, as a bus that no longer answers."""

    stop_updating_after: float | None = None


@dataclass(frozen=True)
class FrictionSettings:
    """Lateral friction coefficients; contact friction is their product (PyBullet's rule)."""

    floor: float = 1.0
    joist: float = 1.0
    foot: float = 0.9


@dataclass(frozen=True)
class World:
    """Everything a simulated run needs besides the robot."""

    name: str
    joists: tuple[Joist, ...]
    robot: RobotStart = RobotStart()
    clutter: tuple[Clutter, ...] = ()
    goal_x: float | None = None
    camera: CameraSettings = CameraSettings()
    noise: NoiseSettings = NoiseSettings()
    latency_s: float = 0.0
    imu: ImuSettings = ImuSettings()
    joints: JointSettings = JointSettings()
    friction: FrictionSettings = FrictionSettings()
    source: str = "<memory>"
    description: str = ""


# -- reading -------------------------------------------------------------------------------

class _Reader(Reader):
    """A world file's reader: positions on the simulated floor and yaw angles besides."""

    def position(self, m: YMap, key: str, where: str, default: float = 0.0) -> float:
        """A coordinate (m) on the simulated floor."""
        return self.number(m, key, where, default, low=-HALF_SIZE_M, high=HALF_SIZE_M)

    def yaw(self, m: YMap, where: str, joist: bool = False) -> float:
        deg = self.number(m, "yaw_deg", where, 0.0, low=None if joist else -360.0,
                          high=None if joist else 360.0)
        node = m.get("yaw_deg")
        if joist and node is not None and not -90.0 < deg <= 90.0:
            self.fail(node.mark, f"{where}.yaw_deg: expected an angle in (-90, 90], "
                      f"found {node.plain()}")
        return math.radians(deg)


_TOP = ("name", "description", "robot", "joists", "clutter", "goal", "camera", "noise",
        "latency_s", "imu", "joints", "friction")
_RETIRED = {"odometry": "'odometry' is no longer a world setting: the robot estimates its own "
            "motion from its sensors (joistbt.estimation); set sensor imperfections under "
            "'imu:', 'joints:', 'camera:' (mount_pitch_error_deg) and 'noise:' instead"}
_JOIST = ("x", "y", "yaw_deg", "height", "width", "length")


def _read_joist(r: _Reader, node: YNode, where: str) -> Joist | None:
    m = r.mapping(node, where, _JOIST, required=("x", "height"))
    if m is None:
        return None
    return Joist(x=r.position(m, "x", where), y=r.position(m, "y", where),
                 yaw=r.yaw(m, where, joist=True),
                 height=r.number(m, "height", where, 0.10, low=0.0, high=1.0, open_low=True),
                 width=r.number(m, "width", where, 0.04, low=0.0, high=1.0, open_low=True),
                 length=r.number(m, "length", where, 0.83, low=0.0, high=20.0, open_low=True))


def _read_clutter(r: _Reader, node: YNode, where: str) -> Clutter | None:
    if not isinstance(node, YMap):
        r.fail(node.mark, f"{where}: expected a mapping, found {kind_name(node)}")
        return None
    shape_node = node.get("shape")
    shape = shape_node.plain() if shape_node is not None else None
    if shape not in ("box", "cylinder"):
        mark = shape_node.mark if shape_node is not None else node.mark
        found = kind_name(shape_node) if shape_node is not None else "nothing"
        hint = did_you_mean(shape, ("box", "cylinder")) if isinstance(shape, str) else ""
        r.fail(mark, f"{where}.shape: expected box or cylinder, found {found}{hint}")
        return None
    if shape == "box":
        m = r.mapping(node, where, ("shape", "x", "y", "yaw_deg", "size"), ("x", "size"))
        if m is None:
            return None
        size_node = m.get("size")
        size = size_node.plain() if size_node is not None else None
        if (not isinstance(size, list) or len(size) != 3
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                           and finite(v) and 0 < v <= MAX_CLUTTER_SIZE_M for v in size)):
            if size_node is not None:
                found = (f"[{', '.join(_shown(v) for v in size)}]"
                         if isinstance(size, list) and len(size) <= 3 else kind_name(size_node))
                r.fail(size_node.mark, f"{where}.size: expected [x, y, z] in metres, each > 0 "
                       f"and <= {MAX_CLUTTER_SIZE_M}, found {found}")
            return None
        return Clutter("box", r.position(m, "x", where), r.position(m, "y", where),
                       r.yaw(m, where), size=(float(size[0]), float(size[1]), float(size[2])))
    m = r.mapping(node, where, ("shape", "x", "y", "yaw_deg", "radius", "height"),
                  ("x", "radius", "height"))
    if m is None:
        return None
    return Clutter("cylinder", r.position(m, "x", where), r.position(m, "y", where),
                   r.yaw(m, where),
                   radius=r.number(m, "radius", where, 0.05, low=0.0, high=2.0, open_low=True),
                   height=r.number(m, "height", where, 0.05, low=0.0, high=3.0, open_low=True))


def _read_camera(r: _Reader, node: YNode) -> CameraSettings:
    keys = ("forward", "above_body", "pitch_deg", "resolution", "rate_hz", "hfov_deg",
            "vfov_deg", "enabled", "drop_rate", "mount_pitch_error_deg",
            "mount_roll_error_deg")
    m = r.mapping(node, "camera", keys)
    d = CameraSettings()
    if m is None:
        return d
    width, height = d.width, d.height
    res_node = m.get("resolution")
    if res_node is not None:
        res = res_node.plain()
        options = ", ".join(f"[{w}, {h}]" for w, h in RESOLUTIONS)
        if not isinstance(res, list) or tuple(res) not in RESOLUTIONS:
            found = f"{res}" if isinstance(res, list) else kind_name(res_node)
            r.fail(res_node.mark, f"camera.resolution: expected one of {options}, found {found}")
        else:
            width, height = int(res[0]), int(res[1])
    return CameraSettings(
        forward=r.number(m, "forward", "camera", d.forward, low=-0.5, high=0.5),
        above_body=r.number(m, "above_body", "camera", d.above_body, low=-0.2, high=1.0),
        pitch=math.radians(r.number(m, "pitch_deg", "camera", math.degrees(d.pitch),
                                    low=0.0, high=120.0)),
        width=width, height=height,
        rate_hz=r.number(m, "rate_hz", "camera", d.rate_hz, low=0.0, high=60.0, open_low=True),
        hfov_deg=r.number(m, "hfov_deg", "camera", d.hfov_deg, low=10.0, high=150.0),
        vfov_deg=r.number(m, "vfov_deg", "camera", d.vfov_deg, low=10.0, high=150.0),
        enabled=r.boolean(m, "enabled", "camera", d.enabled),
        drop_rate=r.number(m, "drop_rate", "camera", d.drop_rate, low=0.0, high=1.0),
        mount_pitch_error=math.radians(r.number(m, "mount_pitch_error_deg", "camera", 0.0,
                                                low=-30.0, high=30.0)),
        mount_roll_error=math.radians(r.number(m, "mount_roll_error_deg", "camera", 0.0,
                                               low=-30.0, high=30.0)))


def _read_noise(r: _Reader, node: YNode) -> NoiseSettings:
    m = r.mapping(node, "noise", tuple(NoiseSettings.__dataclass_fields__))
    d = NoiseSettings()
    if m is None:
        return d
    return NoiseSettings(
        depth_std_at_1m=r.number(m, "depth_std_at_1m", "noise", d.depth_std_at_1m,
                                 low=0.0, high=0.5),
        dropout=r.number(m, "dropout", "noise", d.dropout, low=0.0, high=1.0),
        reflections=r.number(m, "reflections", "noise", d.reflections, low=0.0, high=1.0),
        bias=r.number(m, "bias", "noise", d.bias, low=-0.5, high=0.5),
        flying_pixels=r.number(m, "flying_pixels", "noise", d.flying_pixels, low=0.0, high=1.0))


_IMU = ("enabled", "rate_hz", "gyro_noise_density_dps", "gyro_bias_dps", "gyro_bias_walk_dps",
        "accel_noise_density_ug", "accel_bias_mg", "accel_bias_walk_mg", "stall_after_s",
        "nan_after_s")


def _read_imu(r: _Reader, node: YNode) -> ImuSettings:
    m = r.mapping(node, "imu", _IMU)
    d = ImuSettings()
    if m is None:
        return d

    def scaled(key: str, default: float, unit: float, high: float) -> float:
        """``key`` given in ``unit`` (SI per YAML unit), in SI; ``default`` when absent."""
        if key not in m:
            return default
        return r.number(m, key, "imu", default / unit, low=0.0, high=high) * unit

    def dps(key: str, default: float) -> float:
        return scaled(key, default, math.pi / 180.0, 100.0)

    return ImuSettings(
        enabled=r.boolean(m, "enabled", "imu", d.enabled),
        rate_hz=r.number(m, "rate_hz", "imu", d.rate_hz, low=0.0, high=1000.0, open_low=True),
        gyro_noise_density=dps("gyro_noise_density_dps", d.gyro_noise_density),
        gyro_bias=dps("gyro_bias_dps", d.gyro_bias),
        gyro_bias_walk=dps("gyro_bias_walk_dps", d.gyro_bias_walk),
        accel_noise_density=scaled("accel_noise_density_ug", d.accel_noise_density, UG, 1e5),
        accel_bias=scaled("accel_bias_mg", d.accel_bias, MG, 1000.0),
        accel_bias_walk=scaled("accel_bias_walk_mg", d.accel_bias_walk, MG, 1000.0),
        stall_after=r.optional_number(m, "stall_after_s", "imu", low=0.0, high=MAX_SECONDS),
        nan_after=r.optional_number(m, "nan_after_s", "imu", low=0.0, high=MAX_SECONDS))


def _read_joints(r: _Reader, node: YNode) -> JointSettings:
    m = r.mapping(node, "joints", ("stop_updating_after_s",))
    if m is None:
        return JointSettings()
    return JointSettings(r.optional_number(m, "stop_updating_after_s", "joints", low=0.0,
                                           high=MAX_SECONDS))


def _read_friction(r: _Reader, node: YNode) -> FrictionSettings:
    m = r.mapping(node, "friction", tuple(FrictionSettings.__dataclass_fields__))
    d = FrictionSettings()
    if m is None:
        return d
    return FrictionSettings(*(r.number(m, k, "friction", getattr(d, k), low=0.0, high=5.0)
                              for k in FrictionSettings.__dataclass_fields__))


def _shown(v: object) -> str:
    """A size entry as a message shows it."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return repr(v) if isinstance(v, str) and len(v) <= 20 else type(v).__name__
    return f"{v:g}" if finite(v) or isinstance(v, float) else "a huge number"


def _count(r: _Reader, nodes: list[YNode], seq: YNode | None, what: str, most: int,
           why: str) -> list[YNode]:
    """The items of a list, or none when there are more than ``most`` (a located problem)."""
    if len(nodes) > most and seq is not None:
        r.fail(seq.mark, f"{what}: expected at most {most} objects, found {len(nodes)} ({why})")
        return []
    return nodes


def world_from_yaml(root: YNode, source: str, check_layout: bool = True) -> World:
    """Build a World from parsed, located YAML; all problems raise one ``SourceError``.

    ``check_layout`` refuses obstacles inside one another or around the robot's start."""
    r = _Reader()
    top = r.mapping(root, "world", _TOP, required=("joists",), retired=_RETIRED)
    if top is None:
        raise SourceError(r.problems)
    start = RobotStart()
    before = len(r.problems)
    if (node := top.get("robot")) is not None and (m := r.mapping(node, "robot",
                                                                   ("x", "y", "yaw_deg"))):
        start = RobotStart(r.position(m, "x", "robot"), r.position(m, "y", "robot"),
                           r.yaw(m, "robot"))
    robot_ok = len(r.problems) == before
    placed: list[check.Placed] = []  # the obstacles read without a problem
    joists: list[Joist] = []
    joist_nodes = _count(r, r.sequence(top.get("joists"), "joists"), top.get("joists"),
                         "joists", MAX_JOISTS, "an attic of joists 0.4 m apart fills 40 m")
    for i, item in enumerate(joist_nodes):
        before = len(r.problems)
        if (j := _read_joist(r, item, f"joists[{i}]")) is not None:
            joists.append(j)
            if len(r.problems) == before:
                placed.append(check.Placed(_joist_footprint(f"joists[{i}]", j), item.mark))
    clutter: list[Clutter] = []
    clutter_nodes = _count(r, r.sequence(top.get("clutter"), "clutter"), top.get("clutter"),
                           "clutter", MAX_CLUTTER, "each object is a body the simulator "
                           "collides with the robot at every step")
    for i, item in enumerate(clutter_nodes):
        before = len(r.problems)
        if (c := _read_clutter(r, item, f"clutter[{i}]")) is not None:
            clutter.append(c)
            if len(r.problems) == before:
                placed.append(check.Placed(_clutter_footprint(f"clutter[{i}]", c), item.mark))
    goal_x = None
    if (node := top.get("goal")) is not None and (m := r.mapping(node, "goal", ("x",), ("x",))):
        goal_x = r.position(m, "x", "goal")
    extra: dict[str, Any] = {}
    if (node := top.get("camera")) is not None:
        extra["camera"] = _read_camera(r, node)
    if (node := top.get("noise")) is not None:
        extra["noise"] = _read_noise(r, node)
    if (node := top.get("imu")) is not None:
        extra["imu"] = _read_imu(r, node)
    if (node := top.get("joints")) is not None:
        extra["joints"] = _read_joints(r, node)
    if (node := top.get("friction")) is not None:
        extra["friction"] = _read_friction(r, node)
    latency = r.number(top, "latency_s", "world", 0.0, low=0.0, high=30.0)
    name = r.string(top, "name", "world", Path(source).stem)
    description = r.string(top, "description", "world", "")
    robot_node = top.get("robot")
    if check_layout:  # on what was read well; other problems are reported beside
        _check_layout(r, placed, start if robot_ok else None,
                      robot_node.mark if robot_node else None)
    if r.problems:
        raise SourceError(r.problems)
    return World(name=name, joists=tuple(joists), robot=start, clutter=tuple(clutter),
                 goal_x=goal_x, latency_s=latency, source=source, description=description,
                 **extra)


def _joist_footprint(label: str, j: Joist) -> layout.Footprint:
    return layout.rectangle(label, j.x, j.y, j.yaw, j.width / 2, j.length / 2, j.height)


def _clutter_footprint(label: str, c: Clutter) -> layout.Footprint:
    if c.shape == "box":
        return layout.rectangle(label, c.x, c.y, c.yaw, c.size[0] / 2, c.size[1] / 2,
                                c.size[2])
    return layout.circle(label, c.x, c.y, c.radius, c.height)


@functools.cache
def _standing_robot() -> tuple[float, float]:
    """The default robot standing: how far it reaches from its centre (its farthest foot's
    edge, or its torso's corner if that is farther) and its torso's top (m)."""
    from joistbt.locomotion import load_robot
    from joistbt.locomotion.stance import stand_feet

    robot = load_robot()
    reach = max(math.hypot(float(f[0]), float(f[1])) for f in stand_feet(robot))
    torso = math.hypot(robot.body.length / 2, robot.body.width / 2)
    return (max(reach + robot.collision.foot_radius, torso),
            robot.stance.height + robot.body.thickness / 2)


def standing_radius() -> float:
    """How far (m) the default robot standing at its start reaches from its centre."""
    return _standing_robot()[0]


def _standing(start: RobotStart) -> layout.Footprint:
    """The robot standing at ``start``: the circle its torso and feet stand within, as high
    as the torso's top."""
    radius, top = _standing_robot()
    return layout.circle("the standing robot", start.x, start.y, radius, top)


def _check_layout(r: _Reader, obstacles: list[check.Placed], start: RobotStart | None,
                  robot_mark: Mark | None) -> None:
    """Obstacles side by side, never one in another; the robot's start clear of them all."""
    where = None if start is None else check.Start(_standing(start), robot_mark,
                                                   default=robot_mark is None)
    for problem in check.layout_problems(obstacles, where):
        if problem.mark is not None:  # always: every obstacle of a file has its mark
            r.fail(problem.mark, problem.message)


def layout_problems(world: World) -> list[str]:
    """The layout problems of a world built in code (a generated one), as messages: what a
    file of it would be refused for (``world_text``)."""
    placed = [check.Placed(_joist_footprint(f"joists[{i}]", j))
              for i, j in enumerate(world.joists)]
    placed += [check.Placed(_clutter_footprint(f"clutter[{i}]", c))
               for i, c in enumerate(world.clutter)]
    start = check.Start(_standing(world.robot))
    return [p.message for p in check.layout_problems(placed, start)]


def parse_world(text: str, name: str = "<string>", check_layout: bool = False) -> World:
    """A World from YAML text (for tests and generated worlds). The layout check is off by
    default: simulator tests put a joist under the body or against a shin on purpose."""
    return world_from_yaml(parse(text, name, max_nodes=MAX_NODES), name,
                           check_layout=check_layout)


def _builtin_folder() -> Path:
    return Path(str(resources.files("joistbt") / "worlds"))


def builtin_worlds() -> list[str]:
    """Names of the worlds shipped in ``joistbt/worlds/``, in natural order."""
    names = [p.stem for p in _builtin_folder().glob("*.yaml")]

    def key(n: str) -> tuple[str, int]:
        head, _, tail = n.rpartition("-")
        return (head, int(tail)) if tail.isdigit() else (n, -1)

    return sorted(names, key=key)


def load_world(name_or_path: str | Path | World) -> World:
    """A built-in world by name (``paper-test-1``) or a world file by path."""
    if isinstance(name_or_path, World):
        return name_or_path
    p = Path(name_or_path)
    if p.suffix not in (".yaml", ".yml"):
        builtin = _builtin_folder() / f"{name_or_path}.yaml"
        if not builtin.exists():
            names = builtin_worlds()
            raise JoistbtError(f"no built-in world '{name_or_path}'"
                               f"{did_you_mean(str(name_or_path), names)} "
                               f"(built-in: {', '.join(names)}; or give a .yaml path)")
        p = builtin
    elif not p.exists():
        raise JoistbtError(f"no world file '{name_or_path}'")
    if not p.is_file():
        raise JoistbtError(f"world file '{name_or_path}' is not a regular file")
    size = p.stat().st_size
    if size > MAX_FILE_BYTES:
        raise SourceError([Problem(Mark(str(p), 1, 1), (
            f"expected a world file under {MAX_FILE_BYTES // 1024} KiB, found {size} bytes: "
            f"a world holds at most {MAX_JOISTS} joists and {MAX_CLUTTER} clutter objects"))])
    return world_from_yaml(load(p, max_nodes=MAX_NODES), str(p))


__all__ = [
    "CameraSettings", "Clutter", "FrictionSettings", "ImuSettings", "JointSettings", "Joist",
    "NoiseSettings", "RobotStart", "World", "builtin_worlds", "layout_problems", "load_world",
    "parse_world", "standing_radius", "world_from_yaml",
]
