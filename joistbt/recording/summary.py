"""What a run did, from its recording alone: ``joistbt record summary FILE.rrd``."""

from __future__ import annotations

import json
import math
from typing import Any

from joistbt.recording import entities as E
from joistbt.recording.reader import EntityRows, Recording


def _json(rows: EntityRows, column: str = "TextDocument:text", static: bool = False
          ) -> dict[str, Any] | None:
    value = rows.static.get(column) if static else rows.last(column)
    if not value:
        return None
    try:
        return json.loads(value[0])
    except (json.JSONDecodeError, TypeError, IndexError):
        return None


def _by_time(rows: EntityRows, column: str) -> list[tuple[float, Any]]:
    return sorted((t, v) for t, v in zip(rows.times, rows.column(column), strict=True)
                  if v is not None)


def _yaw_deg(q: list[float]) -> float:
    x, y, z, w = q
    return math.degrees(math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


def _pose(rec: Recording, path: str) -> str | None:
    rows = rec.get(path)
    trans = _by_time(rows, "Transform3D:translation")
    quat = _by_time(rows, "Transform3D:quaternion")
    if not trans:
        return None
    (t, p), q = trans[-1], quat[-1][1] if quat else None
    p = p[0] if p and isinstance(p[0], list) else p
    yaw = f", yaw {_yaw_deg(q[0] if isinstance(q[0], list) else q):+.1f} deg" if q else ""
    return f"x {p[0]:.3f} m, y {p[1]:.3f} m{yaw} (t {t:.1f} s)"


def _estimate(t: float, v: list[float]) -> str:
    return (f"captured at t {t:.1f} s: distance {v[0]:.3f} m, yaw {v[1]:+.1f} deg, "
            f"height {v[2]:.3f} m")


def summary_lines(rec: Recording) -> list[str]:
    """A few lines a person reads: the run, what it recorded, outcome, estimates, faults."""
    info = _json(rec.get(E.INFO), static=True) or {}
    result = _json(rec.get(E.RESULT))
    lines = [f"recording: {rec.path} ({rec.path.stat().st_size / 1e6:.1f} MB)"]
    if info:
        lines.append(f"run: mission {info.get('mission')} in world {info.get('world')} on "
                     f"backend {info.get('backend')}")
    ticks = rec.get(E.TREE_GRAPH)
    start = min(ticks.times) if ticks.times else None
    end = rec.end_time
    frames, paired = rec.get(E.DEPTH).count, rec.get(E.GRID_RAW).count
    estimates = _by_time(rec.get(E.ESTIMATE), "Scalars:scalars")
    span = (f"t {start:.1f}-{end:.1f} s" if start is not None and end is not None
            else "no ticks")
    lines.append(f"recorded: {span} on the backend's clock, {ticks.count} ticks, "
                 f"{frames} depth frames ({paired} paired with a pose), {len(estimates)} "
                 f"joist estimates, {rec.get(E.FOOTHOLDS).count} planned motions")
    if result is not None:
        lines.append(f"outcome: {result.get('outcome')} ({result.get('status')})")
        if result.get("reason"):
            lines.append(f"reason: {result['reason']}")
    else:
        lines.append(f"outcome: none recorded; the recording ends at t "
                     f"{end if end is not None else 0.0:.1f} s without a result (the run was "
                     "killed, or is still being written)")
    if estimates:
        lines.append("first estimate: " + _estimate(*estimates[0]))
        lines.append("last estimate: " + _estimate(*estimates[-1]))
    else:
        lines.append("estimates: none")
    events = rec.get(E.EVENTS)
    problems = [(t, lvl[0], txt[0]) for t, lvl, txt in sorted(zip(
        events.times, events.column("TextLog:level"), events.column("TextLog:text"),
        strict=True), key=lambda r: r[0]) if lvl and lvl[0] in ("ERROR", "WARN")]
    faults = result.get("faults") if result is not None else None
    if faults is None:
        faults = [txt for _, lvl, txt in problems if lvl == "ERROR"]
    lines.append("faults: " + ("; ".join(faults) if faults else "none"))
    for t, lvl, txt in problems:
        lines.append(f"  {lvl.lower()} at t {t:.1f} s: {txt}")
    for label, path in (("estimated", E.EST), ("true", E.TRUE)):
        pose = _pose(rec, path)
        if pose:
            lines.append(f"final {label} pose: {pose}")
    for j in (result or {}).get("joists", []):
        lines.append(f"joist {j['index']}: {'crossed' if j['crossed'] else 'not crossed'}, "
                     f"body {'TOUCHED' if j['touched_by_body'] else 'never touched'} it, "
                     f"{j['shin_contacts']} shin contacts")
    return lines


def entity_lines(rec: Recording) -> list[str]:
    """Every entity with its number of rows on the clock (and whether it has static data)."""
    width = max((len(p) for p in rec.entities), default=10)
    out = [f"{'entity':<{width}}  {'rows':>6}  static"]
    for path in sorted(rec.entities):
        e = rec.entities[path]
        out.append(f"{path:<{width}}  {e.count:>6}  {'yes' if e.static else ''}")
    return out
