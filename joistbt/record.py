"""Run records: the result JSON (DESIGN.md section 5), a JSON-lines tick log flushed per line,
per-frame perception figures (joistbt.perception.figures), the tree with its final statuses,
and a GIF of the run from a third-person camera.

The tick log is written and flushed line by line, so a run that is killed still leaves
a readable log up to its last tick.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
from pathlib import Path
from typing import IO, Any

import numpy as np
import py_trees

from joistbt.pose import Pose2D, wrap_angle

STATUS_COLOURS = {"SUCCESS": "#8fd18f", "FAILURE": "#f08c8c", "RUNNING": "#8cb8f0",
                  "INVALID": "#dddddd"}


# -- values as JSON ------------------------------------------------------------------------
def _r(x: float | None, nd: int = 4) -> float | None:
    return None if x is None or not math.isfinite(x) else round(float(x), nd)


def estimate_json(est: Any) -> dict[str, Any] | None:
    """A JoistEstimate as the result and the log show it (m, deg)."""
    if est is None:
        return None
    return {"distance": _r(est.distance), "yaw_deg": _r(est.yaw_deg, 2), "height": _r(est.height),
            "width": _r(est.width), "p0": [_r(v) for v in est.p0],
            "p1": [_r(v) for v in est.p1], "stamp": _r(est.stamp, 3)}


def true_near_face(world: Any, pose: Pose2D) -> list[dict[str, float]]:
    """Per world joist: the true distance (m) from base_footprint at ``pose`` to the near face's
    line and the joist's yaw seen from the robot (deg), for estimates against ground truth."""
    out = []
    for j in getattr(world, "joists", ()):
        n = np.array([math.cos(j.yaw), math.sin(j.yaw)])
        d_centre = float(np.dot(np.array([j.x - pose.x, j.y - pose.y]), n))
        yaw = wrap_angle(j.yaw - pose.yaw)
        if yaw > math.pi / 2:
            yaw -= math.pi
        elif yaw <= -math.pi / 2:
            yaw += math.pi
        out.append({"distance": abs(d_centre) - j.width / 2.0, "yaw_deg": math.degrees(yaw),
                    "height": j.height})
    return out


def result_json(*, mission: str, world: str, backend: str, report: Any, detections: list,
                truth: Any, final_pose: Pose2D | None, truths: dict[float, Any] | None = None,
                extras: dict[str, Any] | None = None) -> dict[str, Any]:
    """The result object of DESIGN.md section 5 (its keys first, in its order), plus extras.

    ``truths`` maps a detection's frame stamp to the ground truth at that moment (simulator)."""
    truths = truths or {}
    out: dict[str, Any] = {
        "mission": mission, "world": world, "backend": backend,
        "status": report.status.name, "outcome": report.outcome,
        "sim_time_s": _r(report.sim_time_s, 2), "wall_time_s": _r(report.wall_time_s, 2),
        # 0.1 mm: heights are read to better than a millimetre, and 0.1396 m must not read
        # as the 0.14 m threshold
        "estimates": [{"t": _r(d.t, 2), "distance": _r(d.compensated.distance),
                       "yaw_deg": _r(d.compensated.yaw_deg, 1),
                       "height": _r(d.compensated.height),
                       "width": _r(d.compensated.width), "stamp": _r(d.stamp, 2),
                       "distance_at_capture": _r(d.estimate.distance),
                       "p0": [_r(v, 3) for v in d.compensated.p0],
                       "p1": [_r(v, 3) for v in d.compensated.p1],
                       **({"truth": truths[d.stamp]} if d.stamp in truths else {})}
                      for d in detections],
        "joists": [{"index": j.index, "crossed": bool(j.crossed),
                    "touched_by_body": bool(j.touched_by_body),
                    "shin_contacts": int(j.shin_contacts)} for j in truth.joists]
        if truth is not None else [],
        "fell": bool(truth.fell) if truth is not None else None,
        "final_pose": ({"x": _r(final_pose.x, 3), "y": _r(final_pose.y, 3),
                        "yaw_deg": _r(final_pose.yaw_deg, 1)} if final_pose is not None else None),
        "reason": report.reason,
    }
    if extras:
        out.update(extras)
    return out


def write_json(path: Path, data: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")


# -- the tick log --------------------------------------------------------------------------
class TickLog:
    """JSON lines, one per event, each flushed as written."""

    def __init__(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self._file: IO[str] | None = path.open("w", buffering=1)

    def write(self, record: dict[str, Any]) -> None:
        if self._file is None:
            return
        self._file.write(json.dumps(record, separators=(",", ":")) + "\n")
        self._file.flush()

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


def node_key(node: py_trees.behaviour.Behaviour) -> str:
    return f"{node.name}#{str(node.id)[:8]}"


def unique_labels(root: py_trees.behaviour.Behaviour) -> dict[str, str]:
    """Node key -> the name the log uses: the node's name, with [2], [3]... for repeats."""
    seen: dict[str, int] = {}
    out = {}
    for node in root.iterate():
        seen[node.name] = seen.get(node.name, 0) + 1
        n = seen[node.name]
        out[node_key(node)] = node.name if n == 1 else f"{node.name}[{n}]"
    return out


class RunRecorder:
    """Everything ``--record DIR`` writes: ticks.jsonl, frames/, tree.png, run.gif, result.json."""

    def __init__(self, directory: Path, root: py_trees.behaviour.Behaviour,
                 backend: Any = None, frames: bool = True, gif: bool = True,
                 gif_period_s: float = 0.5) -> None:
        self.dir = Path(directory)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.root = root
        self.backend = backend
        self.log = TickLog(self.dir / "ticks.jsonl")
        self.frames_on = frames
        self.frame_count = 0
        self.gif_on = gif
        self.gif_period_s = gif_period_s
        self._next_view = 0.0
        self._views: list[np.ndarray] = []
        self._status: dict[str, str] = {}
        self._last_final: dict[str, str] = {}
        self._last_joist: Any = None
        self._last_motion: str | None = None
        self._labels = unique_labels(root)

    def start(self, info: dict[str, Any]) -> None:
        self.log.write({"event": "start", **info})

    # -- per tick --------------------------------------------------------------------------
    def on_tick(self, executor: Any) -> None:
        ctx = executor.context
        t = ctx.now()
        changes = {}
        for node in self.root.iterate():
            key, status = node_key(node), node.status.name
            if self._status.get(key) != status:
                changes[self._labels[key]] = status
                self._status[key] = status
            self._last_final[key] = status
        record: dict[str, Any] = {"t": round(t, 3)}
        if changes:
            record["changes"] = changes
        state = getattr(ctx.perception, "state", None)
        if state is not None:
            if state.joist is not self._last_joist:
                record["joist"] = estimate_json(state.joist)
                self._last_joist = state.joist
            if state.new_frame:
                record["frame"] = {"stamp": _r(state.stamp, 3), "paired": state.paired}
            if state.pose is not None and state.new_frame:
                p = state.pose.pose
                record["odometry"] = [_r(p.x), _r(p.y), _r(p.yaw_deg, 2)]
        runner = ctx.runner
        motion = getattr(getattr(runner, "current", None), "name", None)
        if motion != self._last_motion:
            record["motion"] = motion
            self._last_motion = motion
        q = getattr(runner, "last_joints", None)
        if q is not None and runner.busy:
            record["command"] = [round(float(v), 4) for v in q]
        self.log.write(record)
        if self.gif_on and t >= self._next_view:
            self._next_view = t + self.gif_period_s
            view = third_person_view(self.backend)
            if view is None:
                self.gif_on = False
            else:
                self._views.append(view)

    # -- per frame -------------------------------------------------------------------------
    def on_frame(self, frame: Any, analysis: Any, pose: Any) -> None:
        self.frame_count += 1
        self.log.write({"event": "frame", "stamp": round(float(frame.stamp), 3),
                        "paired": pose is not None,
                        "estimate": estimate_json(analysis.estimate) if analysis else None})
        if self.frames_on and analysis is not None:
            from joistbt.perception.figures import write_figures

            write_figures(analysis, self.dir / "frames", prefix=f"frame_{self.frame_count:04d}_")

    # -- at the end ------------------------------------------------------------------------
    def finish(self, result: dict[str, Any]) -> None:
        self.log.write({"event": "end", "status": result.get("status"),
                        "outcome": result.get("outcome"), "reason": result.get("reason")})
        self.log.close()
        write_json(self.dir / "result.json", result)
        save_tree_png(self.root, self._last_final, self.dir / "tree.png")
        if self._views:
            save_gif(self._views, self.dir / "run.gif", 1.0 / self.gif_period_s)


# -- figures -------------------------------------------------------------------------------
def tree_dot(root: py_trees.behaviour.Behaviour, statuses: dict[str, str]) -> str:
    """Graphviz text of the tree, each node filled by its last status."""
    lines = ["digraph tree {", '  graph [rankdir=TB, fontname="Helvetica"];',
             '  node [style=filled, fontname="Helvetica", fontsize=11];']
    ids: dict[str, str] = {}
    for i, node in enumerate(root.iterate(direct_descendants=False)):
        ids[str(node.id)] = f"n{i}"
    for node in root.iterate():
        status = statuses.get(node_key(node), node.status.name)
        shape = ("octagon" if isinstance(node, py_trees.composites.Selector) else
                 "box" if isinstance(node, py_trees.composites.Sequence) else
                 "parallelogram" if isinstance(node, py_trees.composites.Parallel) else
                 "ellipse")
        label = f"{node.name}\\n{status}"
        if node.feedback_message and not node.children:
            label += "\\n" + node.feedback_message.replace('"', "'")[:60]
        lines.append(f'  {ids[str(node.id)]} [label="{label}", shape={shape}, '
                     f'fillcolor="{STATUS_COLOURS.get(status, "#ffffff")}"];')
        for child in node.children:
            lines.append(f"  {ids[str(node.id)]} -> {ids[str(child.id)]};")
    lines.append("}")
    return "\n".join(lines) + "\n"


def save_tree_png(root: py_trees.behaviour.Behaviour, statuses: dict[str, str],
                  path: Path) -> Path:
    """tree.png with final statuses (tree.dot beside it; the PNG needs Graphviz's ``dot``)."""
    dot_path = path.with_suffix(".dot")
    dot_path.write_text(tree_dot(root, statuses))
    exe = shutil.which("dot")
    if exe is None:
        return dot_path
    subprocess.run([exe, "-Tpng", str(dot_path), "-o", str(path)], check=True,
                   capture_output=True, timeout=60)
    return path


def third_person_view(backend: Any, width: int = 320, height: int = 240) -> np.ndarray | None:
    """An RGB image of the robot from behind and to its side, if the backend can render one."""
    render = getattr(backend, "render_view", None)
    if callable(render):
        return render(width, height)
    client = getattr(backend, "client", None)
    body = getattr(backend, "body", None)
    if client is None or body is None or body < 0:
        return None
    import pybullet as p

    pos, _ = client.getBasePositionAndOrientation(body)
    view = client.computeViewMatrixFromYawPitchRoll(
        cameraTargetPosition=[pos[0], pos[1], 0.05], distance=1.3, yaw=-135.0, pitch=-30.0,
        roll=0.0, upAxisIndex=2)
    proj = client.computeProjectionMatrixFOV(fov=60.0, aspect=width / height, nearVal=0.05,
                                             farVal=10.0)
    img = client.getCameraImage(width, height, view, proj, renderer=p.ER_TINY_RENDERER)
    rgba = np.reshape(np.asarray(img[2], dtype=np.uint8), (height, width, 4))
    return rgba[:, :, :3].copy()


def save_gif(images: list[np.ndarray], path: Path, fps: float) -> None:
    from PIL import Image

    frames = [Image.fromarray(im) for im in images]
    frames[0].save(path, save_all=True, append_images=frames[1:],
                   duration=int(1000 / max(fps * 4.0, 1.0)), loop=0)
