"""Run records: the result JSON (docs/design.md section 5), the rerun recording (joistbt.recording),
a JSON-lines tick log flushed per line, perception figures of every Nth frame
(joistbt.perception.figures), the tree with its final statuses, and a GIF of the run from a
third-person camera. ``open_recorders`` builds what a run's settings ask for.

The tick log is written and flushed line by line, and the recording at least twice a
second, so a run that is killed still leaves a readable log and recording up to then.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import subprocess
import tempfile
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


def attic_distance(start: Pose2D | None, final: Pose2D | None,
                   goal_x: float | None) -> float | None:
    """Metres of attic the run covered: from the start to the final pose along the path (world
    +x when the world has a goal line, else the start's heading), at most to the goal line;
    None without both poses."""
    if start is None or final is None:
        return None
    if goal_x is None:
        return ((final.x - start.x) * math.cos(start.yaw)
                + (final.y - start.y) * math.sin(start.yaw))
    return min(final.x, goal_x) - start.x


def attic_speed(distance: float | None, sim_time_s: float | None) -> float | None:
    """Metres of attic per minute of the run's clock; None without a distance or a time."""
    if distance is None or sim_time_s is None or not sim_time_s > 0.0:
        return None
    return distance / (sim_time_s / 60.0)


def joist_json(j: Any) -> dict[str, Any]:
    """One joist's ground truth as the result shows it: the contract's keys, then
    ``gone_around`` and ``time_s`` when the truth judges them (``JoistTruth`` does; a
    backend's own truth type without them gives the contract's keys alone)."""
    out: dict[str, Any] = {"index": j.index, "crossed": bool(j.crossed),
                           "touched_by_body": bool(j.touched_by_body),
                           "shin_contacts": int(j.shin_contacts)}
    if hasattr(j, "gone_around"):
        out["gone_around"] = bool(j.gone_around)
    if hasattr(j, "time_s"):
        out["time_s"] = _r(j.time_s, 2) if j.time_s is not None else None
    return out


def joist_line(j: dict[str, Any]) -> str:
    """'joist 0: crossed, body never touched it, 8 shin contacts, 31.4 s with it'."""
    what = ("crossed" if j.get("crossed") else "gone around" if j.get("gone_around")
            else "not crossed")
    line = (f"joist {j['index']}: {what}, body "
            f"{'TOUCHED' if j['touched_by_body'] else 'never touched'} it, "
            f"{j['shin_contacts']} shin contacts")
    if j.get("time_s") is not None:
        line += f", {j['time_s']:.1f} s with it"
    return line


def motions_json(played: list[Any]) -> list[dict[str, Any]]:
    """The motions the runner played (``MotionRunner.played``): name, start and end on the
    backend's clock, planned and played seconds, and how each ended."""
    return [{"name": m.name, "start_s": _r(m.start, 2),
             "end_s": _r(m.end, 2) if m.end is not None else None,
             "planned_s": _r(m.planned_s, 2),
             "played_s": _r(m.end - m.start, 2) if m.end is not None else None,
             "how": m.how or "playing"} for m in played]


def torque_peaks_json(peaks: Any) -> dict[str, float | None] | None:
    """The run's torque peaks (N m) per joint kind (coxa, femur, tibia): the largest |torque|
    any such joint pushed, from the truth's per-joint peaks (None without them)."""
    from joistbt.locomotion.geometry import JOINT_KINDS, JOINT_NAMES

    if peaks is None or len(peaks) != len(JOINT_NAMES):
        return None
    return {kind: _r(max(float(v) for name, v in zip(JOINT_NAMES, peaks, strict=True)
                         if name.endswith(f"_{kind}")), 3) for kind in JOINT_KINDS}


def result_json(*, mission: str, world: str, backend: str, report: Any, detections: list[Any],
                truth: Any, final_pose: Pose2D | None, truths: dict[float, Any] | None = None,
                extras: dict[str, Any] | None = None, start: Pose2D | None = None,
                goal_x: float | None = None) -> dict[str, Any]:
    """The result object of docs/design.md section 5 (its keys first, in its order), plus extras.

    ``truths`` maps a detection's frame stamp to the ground truth at that moment (simulator);
    ``start`` and ``goal_x`` (the world's) give the metres of attic covered and the speed."""
    truths = truths or {}
    attic_m = attic_distance(start, final_pose, goal_x)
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
        "joists": [joist_json(j) for j in truth.joists] if truth is not None else [],
        "fell": bool(truth.fell) if truth is not None else None,
        "final_pose": ({"x": _r(final_pose.x, 3), "y": _r(final_pose.y, 3),
                        "yaw_deg": _r(final_pose.yaw_deg, 1)} if final_pose is not None else None),
        "reason": report.reason,
        "attic_m": _r(attic_m, 3),
        "attic_m_per_min": _r(attic_speed(attic_m, report.sim_time_s), 3),
    }
    peaks = torque_peaks_json(getattr(truth, "torque_peaks", None))
    if peaks is not None:
        out["torque_peaks_nm"] = peaks
    if extras:
        out.update(extras)
    return out


def finite_json(value: Any) -> Any:
    """``value`` with every NaN or infinite float replaced by None (JSON has neither)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_json(v) for v in value]
    if isinstance(value, np.generic):
        return finite_json(value.item())
    return value


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` as strict JSON (no NaN/Infinity), atomically: a temporary file in the
    same folder, flushed to disk, then renamed over ``path``, so a reader never sees half a
    file and a failed write leaves the old one (or none) and no temporary behind."""
    text = json.dumps(finite_json(data), indent=2, allow_nan=False) + "\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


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
    """A record directory's plain files: ticks.jsonl, tree.png (and tree.dot), result.json."""

    def __init__(self, directory: Path, root: py_trees.behaviour.Behaviour) -> None:
        self.dir = Path(directory)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.root = root
        self.log = TickLog(self.dir / "ticks.jsonl")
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

    # -- per frame -------------------------------------------------------------------------
    def on_frame(self, frame: Any, analysis: Any, pose: Any) -> None:
        self.log.write({"event": "frame", "stamp": round(float(frame.stamp), 3),
                        "paired": pose is not None,
                        "estimate": estimate_json(analysis.estimate) if analysis else None})

    # -- at the end ------------------------------------------------------------------------
    def finish(self, result: dict[str, Any]) -> None:
        self.log.write({"event": "end", "status": result.get("status"),
                        "outcome": result.get("outcome"), "reason": result.get("reason")})
        self.log.close()
        write_json(self.dir / "result.json", result)
        save_tree_png(self.root, self._last_final, self.dir / "tree.png")

    def close(self) -> None:
        self.log.close()


class FrameFigures:
    """The detector's figures (raw, filled, lines, panel) of every ``every``-th paired frame."""

    def __init__(self, directory: Path, every: int = 1) -> None:
        if every < 1:
            raise ValueError(f"frames: expected every N >= 1, found {every}")
        self.dir = Path(directory)
        self.every = every
        self.count = 0

    def on_frame(self, frame: Any, analysis: Any, pose: Any) -> None:
        self.count += 1
        if analysis is not None and (self.count - 1) % self.every == 0:
            from joistbt.perception.figures import write_figures

            write_figures(analysis, self.dir, prefix=f"frame_{self.count:04d}_")


class GifRecorder:
    """A third-person view every ``period_s`` of backend time, saved as a GIF at the end."""

    def __init__(self, path: Path, backend: Any, period_s: float = 0.5) -> None:
        self.path = Path(path)
        self.backend = backend
        self.period_s = period_s
        self.on = True
        self._next = 0.0
        self._views: list[np.ndarray] = []

    def on_tick(self, executor: Any) -> None:
        t = executor.context.now()
        if self.on and t >= self._next:
            self._next = t + self.period_s
            view = third_person_view(self.backend)
            if view is None:
                self.on = False
            else:
                self._views.append(view)

    def finish(self, result: dict[str, Any]) -> None:
        if self._views:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            save_gif(self._views, self.path, 1.0 / self.period_s)


class Recorders:
    """Every record a run writes, called together; ``tap`` hands the perception pipeline the
    estimator (wrapped when the rerun recording needs the frames' camera poses)."""

    def __init__(self, parts: list[Any], tap: Any = None) -> None:
        self.parts = parts
        self._tap = tap

    def __bool__(self) -> bool:
        return bool(self.parts)

    def tap(self, estimator: Any) -> Any:
        if self._tap is None:
            return estimator
        self._tap._estimator = estimator
        return self._tap

    def _call(self, method: str, *args: Any) -> None:
        for part in self.parts:
            fn = getattr(part, method, None)
            if fn is not None:
                fn(*args)

    def start(self, info: dict[str, Any]) -> None:
        self._call("start", info)

    def on_tick(self, executor: Any) -> None:
        self._call("on_tick", executor)

    def on_frame(self, frame: Any, analysis: Any, pose: Any) -> None:
        self._call("on_frame", frame, analysis, pose)

    def finish(self, result: dict[str, Any]) -> None:
        self._call("finish", result)

    def __enter__(self) -> Recorders:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """End every record, whatever happened before (each closes once)."""
        for part in self.parts:
            fn = getattr(part, "close", None)
            if fn is not None:
                fn()


class _RerunPart:
    """The rerun recorder behind the Recorders interface (its ``start`` takes the run's info)."""

    def __init__(self, recorder: Any) -> None:
        self.recorder = recorder

    def start(self, info: dict[str, Any]) -> None:
        self.recorder.info.update(info)
        self.recorder.start()

    def __getattr__(self, name: str) -> Any:
        return getattr(self.recorder, name)


def open_recorders(settings: Any, *, root: py_trees.behaviour.Behaviour, backend: Any,
                   world: Any, robot: Any) -> Recorders:
    """What ``settings`` asks for: a record directory (with run.rrd in it), a .rrd file, a
    live view, frame figures, a GIF; empty when nothing is recorded."""
    parts: list[Any] = []
    tap = None
    directory = getattr(settings, "record_dir", None)
    rrd = getattr(settings, "rrd_path", None)
    if directory is not None and rrd is None:
        rrd = Path(directory) / "run.rrd"
    view = getattr(settings, "view", None)
    if rrd is not None or view is not None:
        from joistbt.recording.recorder import CameraPoseTap, RerunRecorder
        from joistbt.recording.stream import live_view, open_stream

        live = live_view(view)
        stream = open_stream(Path(rrd) if rrd is not None else None, live)
        if live is not None and live.mode == "serve":
            print(f"live view: connect a viewer with `rerun --connect {live.url}`", flush=True)
        tap = CameraPoseTap(None)
        parts.append(_RerunPart(RerunRecorder(stream, world=world, robot=robot, root=root,
                                              backend=backend, info={}, tap=tap)))
    if directory is not None:
        parts.append(RunRecorder(directory, root))
        if getattr(settings, "record_frames", False):
            parts.append(FrameFigures(Path(directory) / "frames",
                                      getattr(settings, "frames_every", 1)))
        if getattr(settings, "record_gif", False):
            parts.append(GifRecorder(Path(directory) / "run.gif", backend))
    frames_dir = getattr(settings, "frames_dir", None)
    if frames_dir is not None:
        parts.append(FrameFigures(Path(frames_dir), getattr(settings, "frames_every", 1)))
    gif = getattr(settings, "gif_path", None)
    if gif is not None:
        parts.append(GifRecorder(Path(gif), backend))
    return Recorders(parts, tap)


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
