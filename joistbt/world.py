"""Worlds: the joists, clutter, sensors and noise a simulated run happens in (DESIGN.md section 3).

A world file is YAML read through ``joistbt.yamlsource``, so every problem is
reported as ``file:line:col: message``; unknown keys are errors with a
did-you-mean hint, never silently ignored. Built-in worlds live in
``joistbt/worlds/`` (the report's Table 2.5 as ``paper-test-1`` .. ``paper-test-7``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from joistbt.errors import JoistbtError, Mark, Problem, SourceError, did_you_mean
from joistbt.perception.camera import L515_HFOV_DEG, L515_VFOV_DEG
from joistbt.yamlsource import YMap, YNode, YSeq, kind_name, load, parse

RESOLUTIONS: tuple[tuple[int, int], ...] = ((320, 240), (640, 480), (1024, 768))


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


@dataclass(frozen=True)
class NoiseSettings:
    """Depth noise: std grows linearly with range (L515: about 2.5 mm at 1 m), pixel
    dropouts (fraction), specular reflections on the floor in front of joists
    (fraction of the floor pixels whose mirror ray hits a joist), constant range bias."""

    depth_std_at_1m: float = 0.0025
    dropout: float = 0.0
    reflections: float = 0.0
    bias: float = 0.0


@dataclass(frozen=True)
class OdometrySettings:
    """Odometry rate and drift: a scale error on distance, heading drift per metre
    travelled, and white noise per sample on position (m) and heading (rad)."""

    rate_hz: float = 5.0
    scale_error: float = 0.0
    yaw_drift_per_m: float = 0.0
    position_noise: float = 0.0
    yaw_noise: float = 0.0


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
    odometry: OdometrySettings = OdometrySettings()
    friction: FrictionSettings = FrictionSettings()
    source: str = "<memory>"
    description: str = ""


# -- reading -------------------------------------------------------------------------------

class _Reader:
    """Collects every located problem of one file, so all are reported together."""

    def __init__(self) -> None:
        self.problems: list[Problem] = []

    def fail(self, mark: Mark, message: str) -> None:
        self.problems.append(Problem(mark, message))

    def mapping(self, node: YNode, where: str, allowed: tuple[str, ...],
                required: tuple[str, ...] = ()) -> YMap | None:
        if not isinstance(node, YMap):
            self.fail(node.mark, f"{where}: expected a mapping, found {kind_name(node)}")
            return None
        for key in node:
            if key not in allowed:
                self.fail(node.keys[key], f"{where}: unknown key '{key}'"
                          f"{did_you_mean(key, allowed)} (expected one of: {', '.join(allowed)})")
        for key in required:
            if key not in node:
                self.fail(node.mark, f"{where}: missing key '{key}'")
        return node

    def number(self, m: YMap, key: str, where: str, default: float, *, low: float | None = None,
               high: float | None = None, open_low: bool = False) -> float:
        node = m.get(key)
        if node is None:
            return default
        v = node.plain()
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            self.fail(node.mark, f"{where}.{key}: expected a number, found {kind_name(node)}")
            return default
        if low is not None and (v < low or (open_low and v == low)):
            rel = ">" if open_low else ">="
            self.fail(node.mark, f"{where}.{key}: expected a number {rel} {low}, found {v}")
        if high is not None and v > high:
            self.fail(node.mark, f"{where}.{key}: expected a number <= {high}, found {v}")
        return float(v)

    def boolean(self, m: YMap, key: str, where: str, default: bool) -> bool:
        node = m.get(key)
        if node is None:
            return default
        v = node.plain()
        if not isinstance(v, bool):
            self.fail(node.mark, f"{where}.{key}: expected true or false, found {kind_name(node)}")
            return default
        return v

    def string(self, m: YMap, key: str, where: str, default: str) -> str:
        node = m.get(key)
        if node is None:
            return default
        v = node.plain()
        if not isinstance(v, str) or not v:
            self.fail(node.mark, f"{where}.{key}: expected a name, found {kind_name(node)}")
            return default
        return v

    def yaw(self, m: YMap, where: str, joist: bool = False) -> float:
        deg = self.number(m, "yaw_deg", where, 0.0)
        node = m.get("yaw_deg")
        if joist and node is not None and not -90.0 < deg <= 90.0:
            self.fail(node.mark, f"{where}.yaw_deg: expected an angle in (-90, 90], "
                      f"found {node.plain()}")
        return math.radians(deg)

    def sequence(self, node: YNode | None, where: str) -> list[YNode]:
        if node is None:
            return []
        if not isinstance(node, YSeq):
            self.fail(node.mark, f"{where}: expected a list, found {kind_name(node)}")
            return []
        return list(node)


_TOP = ("name", "description", "robot", "joists", "clutter", "goal", "camera", "noise",
        "latency_s", "odometry", "friction")
_JOIST = ("x", "y", "yaw_deg", "height", "width", "length")


def _read_joist(r: _Reader, node: YNode, where: str) -> Joist | None:
    m = r.mapping(node, where, _JOIST, required=("x", "height"))
    if m is None:
        return None
    return Joist(x=r.number(m, "x", where, 0.0), y=r.number(m, "y", where, 0.0),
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
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0
                           for v in size)):
            if size_node is not None:
                r.fail(size_node.mark, f"{where}.size: expected [x, y, z] in metres, all > 0, "
                       f"found {kind_name(size_node)}")
            return None
        return Clutter("box", r.number(m, "x", where, 0.0), r.number(m, "y", where, 0.0),
                       r.yaw(m, where), size=(float(size[0]), float(size[1]), float(size[2])))
    m = r.mapping(node, where, ("shape", "x", "y", "yaw_deg", "radius", "height"),
                  ("x", "radius", "height"))
    if m is None:
        return None
    return Clutter("cylinder", r.number(m, "x", where, 0.0), r.number(m, "y", where, 0.0),
                   r.yaw(m, where),
                   radius=r.number(m, "radius", where, 0.05, low=0.0, open_low=True),
                   height=r.number(m, "height", where, 0.05, low=0.0, open_low=True))


def _read_camera(r: _Reader, node: YNode) -> CameraSettings:
    keys = ("forward", "above_body", "pitch_deg", "resolution", "rate_hz", "hfov_deg",
            "vfov_deg", "enabled", "drop_rate")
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
        drop_rate=r.number(m, "drop_rate", "camera", d.drop_rate, low=0.0, high=1.0))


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
        bias=r.number(m, "bias", "noise", d.bias, low=-0.5, high=0.5))


def _read_odometry(r: _Reader, node: YNode) -> OdometrySettings:
    m = r.mapping(node, "odometry", ("rate_hz", "scale_error", "yaw_drift_deg_per_m",
                                     "position_noise", "yaw_noise_deg"))
    d = OdometrySettings()
    if m is None:
        return d
    return OdometrySettings(
        rate_hz=r.number(m, "rate_hz", "odometry", d.rate_hz, low=0.0, high=240.0, open_low=True),
        scale_error=r.number(m, "scale_error", "odometry", 0.0, low=-0.5, high=0.5),
        yaw_drift_per_m=math.radians(r.number(m, "yaw_drift_deg_per_m", "odometry", 0.0,
                                              low=-90.0, high=90.0)),
        position_noise=r.number(m, "position_noise", "odometry", 0.0, low=0.0, high=1.0),
        yaw_noise=math.radians(r.number(m, "yaw_noise_deg", "odometry", 0.0, low=0.0,
                                        high=90.0)))


def _read_friction(r: _Reader, node: YNode) -> FrictionSettings:
    m = r.mapping(node, "friction", tuple(FrictionSettings.__dataclass_fields__))
    d = FrictionSettings()
    if m is None:
        return d
    return FrictionSettings(*(r.number(m, k, "friction", getattr(d, k), low=0.0, high=5.0)
                              for k in FrictionSettings.__dataclass_fields__))


def world_from_yaml(root: YNode, source: str) -> World:
    """Build a World from parsed, located YAML; all problems raise one ``SourceError``."""
    r = _Reader()
    top = r.mapping(root, "world", _TOP, required=("joists",))
    if top is None:
        raise SourceError(r.problems)
    start = RobotStart()
    if (node := top.get("robot")) is not None and (m := r.mapping(node, "robot",
                                                                   ("x", "y", "yaw_deg"))):
        start = RobotStart(r.number(m, "x", "robot", 0.0), r.number(m, "y", "robot", 0.0),
                           r.yaw(m, "robot"))
    joists = []
    joist_nodes = r.sequence(top.get("joists"), "joists")
    for i, item in enumerate(joist_nodes):
        if (j := _read_joist(r, item, f"joists[{i}]")) is not None:
            joists.append(j)
    clutter = []
    for i, item in enumerate(r.sequence(top.get("clutter"), "clutter")):
        if (c := _read_clutter(r, item, f"clutter[{i}]")) is not None:
            clutter.append(c)
    goal_x = None
    if (node := top.get("goal")) is not None and (m := r.mapping(node, "goal", ("x",), ("x",))):
        goal_x = r.number(m, "x", "goal", 0.0)
    extra: dict[str, Any] = {}
    if (node := top.get("camera")) is not None:
        extra["camera"] = _read_camera(r, node)
    if (node := top.get("noise")) is not None:
        extra["noise"] = _read_noise(r, node)
    if (node := top.get("odometry")) is not None:
        extra["odometry"] = _read_odometry(r, node)
    if (node := top.get("friction")) is not None:
        extra["friction"] = _read_friction(r, node)
    latency = r.number(top, "latency_s", "world", 0.0, low=0.0, high=30.0)
    name = r.string(top, "name", "world", Path(source).stem)
    description = r.string(top, "description", "world", "")
    if r.problems:
        raise SourceError(r.problems)
    return World(name=name, joists=tuple(joists), robot=start, clutter=tuple(clutter),
                 goal_x=goal_x, latency_s=latency, source=source, description=description,
                 **extra)


def parse_world(text: str, name: str = "<string>") -> World:
    """A World from YAML text (for tests and generated worlds)."""
    return world_from_yaml(parse(text, name), name)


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
    return world_from_yaml(load(p), str(p))


__all__ = [
    "CameraSettings", "Clutter", "FrictionSettings", "Joist", "NoiseSettings",
    "OdometrySettings", "RobotStart", "World", "builtin_worlds", "load_world", "parse_world",
    "world_from_yaml",
]
