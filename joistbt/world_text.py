"""A World written out as a world file (docs/design.md section 3): what a generated world is
saved as, and what ``load_world`` reads back as the same World.

One obstacle a line, as the built-in worlds are written; a settings section only when it
differs from the defaults, and within it only the keys that do. Numbers carry at most ten
significant digits, so a value rounded before it was put in the World reads back exactly.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable
from typing import Any

import numpy as np

from joistbt.world import (
    MG,
    UG,
    CameraSettings,
    Clutter,
    FrictionSettings,
    ImuSettings,
    JointSettings,
    Joist,
    NoiseSettings,
    World,
)

_PLAIN = re.compile(r"[A-Za-z][A-Za-z0-9_.-]*")


def number(v: float) -> str:
    """A number as a world file writes it: positional, ten significant digits at most,
    never "-0.0" (``1.02``, ``0.0``, ``160.0``)."""
    shown = np.format_float_positional(float(f"{v:.10g}") + 0.0, trim="0")
    return str(shown)


def _text(value: str) -> str:
    return value if _PLAIN.fullmatch(value) else json.dumps(value)


def _deg(rad: float) -> str:
    return number(math.degrees(rad))


def _flow(pairs: Iterable[tuple[str, str]]) -> str:
    return "{" + ", ".join(f"{k}: {v}" for k, v in pairs) + "}"


def joist_line(j: Joist) -> str:
    """``{x: 1.02, y: 0.0, yaw_deg: 0.0, height: 0.1, width: 0.04, length: 0.83}``."""
    return _flow([("x", number(j.x)), ("y", number(j.y)), ("yaw_deg", _deg(j.yaw)),
                  ("height", number(j.height)), ("width", number(j.width)),
                  ("length", number(j.length))])


def clutter_line(c: Clutter) -> str:
    """A box or a cylinder, one flow mapping."""
    pairs = [("shape", c.shape), ("x", number(c.x)), ("y", number(c.y))]
    if c.yaw != 0.0 or c.shape == "box":
        pairs.append(("yaw_deg", _deg(c.yaw)))
    if c.shape == "box":
        pairs.append(("size", "[" + ", ".join(number(v) for v in c.size) + "]"))
    else:
        pairs += [("radius", number(c.radius)), ("height", number(c.height))]
    return _flow(pairs)


def _changed(value: Any, default: Any, fields: Iterable[tuple[str, str, Any]]) -> str | None:
    """The flow mapping of ``fields`` (key, attribute, how to write it) whose value differs
    from ``default``'s; None when none does."""
    pairs = [(key, show(getattr(value, attr))) for key, attr, show in fields
             if getattr(value, attr) != getattr(default, attr)]
    return _flow(pairs) if pairs else None


def _optional(v: float | None) -> str:
    return "null" if v is None else number(v)


def _flag(v: bool) -> str:
    return "true" if v else "false"


def _camera(c: CameraSettings) -> str | None:
    d = CameraSettings()
    fields: list[tuple[str, str, Any]] = [
        ("forward", "forward", number), ("above_body", "above_body", number),
        ("pitch_deg", "pitch", _deg), ("rate_hz", "rate_hz", number),
        ("hfov_deg", "hfov_deg", number), ("vfov_deg", "vfov_deg", number),
        ("enabled", "enabled", _flag), ("drop_rate", "drop_rate", number),
        ("mount_pitch_error_deg", "mount_pitch_error", _deg),
        ("mount_roll_error_deg", "mount_roll_error", _deg)]
    text = _changed(c, d, fields)
    if (c.width, c.height) == (d.width, d.height):
        return text
    resolution = f"resolution: [{c.width}, {c.height}]"
    return "{" + resolution + ("" if text is None else ", " + text[1:-1]) + "}"


def _imu(i: ImuSettings) -> str | None:
    def dps(v: float) -> str:
        return number(math.degrees(v))

    return _changed(i, ImuSettings(), [
        ("enabled", "enabled", _flag), ("rate_hz", "rate_hz", number),
        ("gyro_noise_density_dps", "gyro_noise_density", dps),
        ("gyro_bias_dps", "gyro_bias", dps), ("gyro_bias_walk_dps", "gyro_bias_walk", dps),
        ("accel_noise_density_ug", "accel_noise_density", lambda v: number(v / UG)),
        ("accel_bias_mg", "accel_bias", lambda v: number(v / MG)),
        ("accel_bias_walk_mg", "accel_bias_walk", lambda v: number(v / MG)),
        ("stall_after_s", "stall_after", _optional), ("nan_after_s", "nan_after", _optional)])


def _noise(n: NoiseSettings) -> str | None:
    return _changed(n, NoiseSettings(),
                    [(k, k, number) for k in NoiseSettings.__dataclass_fields__])


def _joints(j: JointSettings) -> str | None:
    return _changed(j, JointSettings(), [("stop_updating_after_s", "stop_updating_after",
                                          _optional)])


def _friction(f: FrictionSettings) -> str | None:
    return _changed(f, FrictionSettings(),
                    [(k, k, number) for k in FrictionSettings.__dataclass_fields__])


def world_text(world: World, header: Iterable[str] = ()) -> str:
    """The world file of ``world``, the ``header`` lines first as comments."""
    lines = [f"# {h}".rstrip() for h in header]
    lines.append(f"name: {_text(world.name)}")
    if world.description:
        lines.append(f"description: {json.dumps(world.description)}")
    r = world.robot
    lines.append(f"robot: {{x: {number(r.x)}, y: {number(r.y)}, yaw_deg: {_deg(r.yaw)}}}")
    lines.append("joists:" if world.joists else "joists: []")
    lines += [f"  - {joist_line(j)}" for j in world.joists]
    if world.clutter:
        lines.append("clutter:")
        lines += [f"  - {clutter_line(c)}" for c in world.clutter]
    if world.goal_x is not None:
        lines.append(f"goal: {{x: {number(world.goal_x)}}}")
    for key, text in (("camera", _camera(world.camera)), ("noise", _noise(world.noise))):
        if text is not None:
            lines.append(f"{key}: {text}")
    if world.latency_s != 0.0:
        lines.append(f"latency_s: {number(world.latency_s)}")
    for key, text in (("imu", _imu(world.imu)), ("joints", _joints(world.joints)),
                      ("friction", _friction(world.friction))):
        if text is not None:
            lines.append(f"{key}: {text}")
    return "\n".join(lines) + "\n"
