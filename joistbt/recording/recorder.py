"""``RerunRecorder``: one run logged to rerun on the simulation clock, as it happens.

The mission run calls ``start`` before the first tick, ``on_tick`` after every tick, ``on_frame``
for every processed depth frame (logged at its capture stamp), ``finish`` with the result,
and ``close`` in every case. The recording is flushed to its sinks at least every
``flush_every_s`` of wall time, so a killed run leaves a file rerun opens up to then.
Ground truth is read here only to draw the true robot; nothing here steers the robot.
"""

from __future__ import annotations

import json
import math
import re
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
import py_trees

from joistbt.backend import ground_truth_of
from joistbt.pose import Pose2D
from joistbt.recording import entities as E
from joistbt.recording.columns import ColumnBuffer
from joistbt.recording.scene import (
    height_colours,
    leg_strips,
    motion_plan,
    quaternion_rpy,
    subsampled_cloud,
)
from joistbt.recording.tree import (
    STATUS_RGB,
    BlackboardTable,
    TextTree,
    layout,
    leaf_reads,
)

PATH_PERIOD_S = 1.0  # s of the run's clock between points of the paths
# wall seconds between flushes to the file and the viewer: a row reaches the file at most
# this long after it was made (sent columns are written at once), so within a second
FLUSH_EVERY_S = 0.75
KEPT_CAMERA_POSES = 32
_BLUE, _RED, _GREEN = (60, 110, 255), (230, 50, 50), (0, 200, 0)


class CameraPoseTap:
    """The estimator as the perception pipeline sees it, keeping the camera pose each frame
    was turned into points with (the recorder draws the frame from the same pose)."""

    def __init__(self, estimator: Any) -> None:
        self._estimator = estimator
        self.poses: dict[float, np.ndarray] = {}

    def __getattr__(self, name: str) -> Any:
        return getattr(self._estimator, name)

    def camera_pose(self, frame: Any) -> np.ndarray:
        pose = self._estimator.camera_pose(frame)
        self.poses[float(frame.stamp)] = np.array(pose, dtype=float)
        while len(self.poses) > KEPT_CAMERA_POSES:
            self.poses.pop(next(iter(self.poses)))
        return pose


def node_entity(index: int, label: str) -> str:
    return f"{E.TREE_NODES}/{index:02d}_{re.sub(r'[^A-Za-z0-9_-]', '_', label)}"


def _rgb(status: str) -> tuple[int, int, int]:
    return STATUS_RGB.get(status, (255, 255, 255))


_RGB = {s: _rgb(s) for s in STATUS_RGB}
_ORIGIN = np.zeros(3)


def depth_mm(image: np.ndarray) -> np.ndarray:
    """A depth frame (m, NaN where unknown) as uint16 mm: 0 where not finite, clipped to
    0-65535."""
    mm = np.asarray(image, dtype=np.float32) * np.float32(1000.0)
    mm[~np.isfinite(mm)] = 0.0
    return np.clip(mm, 0, 65535, out=mm).astype(np.uint16)


class RerunRecorder:
    """Logs a run to a RecordingStream (see ``entities.ENTITIES`` for what and how often)."""

    def __init__(self, stream: Any, *, world: Any, robot: Any, root: py_trees.behaviour.Behaviour,
                 backend: Any, info: dict[str, Any], tap: CameraPoseTap | None = None,
                 flush_every_s: float = FLUSH_EVERY_S) -> None:
        import rerun as rr

        self.rr = rr
        self.stream = stream
        self.world = world
        self.robot = robot
        self.root = root
        self.backend = backend
        self.info = info
        self.tap = tap
        self.flush_every_s = flush_every_s
        self.nodes = layout(root)
        self.reads = leaf_reads(self.nodes)
        self._status = [""] * len(self.nodes)  # each node's status at the last change
        self._leaf: str | None = None
        self._text = TextTree(self.nodes)
        self._colour_key: list[str] = []
        self._colours = np.zeros((0, 3), dtype=np.uint8)
        self._board = BlackboardTable(self.nodes, self.reads)
        self._motion: Any = None
        self._path: dict[str, tuple[np.ndarray, int]] = {}
        self._next_path = 0.0
        self._last_flush = self._last_tick = time.perf_counter()
        self._tick_wall = 0.0  # wall seconds between the last two ticks
        self._tick = 0
        self._now = (0.0, 0)  # the time of the rows logged one by one (``_log``)
        self._timed: tuple[float, int] | None = None  # the stream's time, once set
        self._closed = False
        self.columns = ColumnBuffer(stream, legs=lambda q: leg_strips(robot, q))
        self._stance = np.array([0.0, 0.0, robot.stance.height])
        self._labels = [n.label for n in self.nodes]
        self._behaviours = [n.node for n in self.nodes]
        self._leaves = [not n.node.children and type(n.node).__name__ != "UpdatePerception"
                        for n in self.nodes]  # the leaves running_leaf would name
        self._intrinsics: Any = None

    # -- time -------------------------------------------------------------------------------
    def _at(self, t: float, tick: int | None = None) -> None:
        """Rows logged one by one from now on are at ``t`` (and ``tick``, or this tick's)."""
        self._now = (float(t), int(self._tick if tick is None else tick))

    def _log(self, path: str, *items: Any, static: bool = False) -> None:
        """One row through rerun's ``log``; the stream's time is set only when it changed
        (most ticks log nothing this way)."""
        if not static and self._timed != self._now:
            self._timed = t, tick = self._now
            self.stream.set_time(E.SIM_TIME, duration=t)
            self.stream.set_time(E.TICK, sequence=tick)
        self.stream.log(path, *items, static=static)

    # -- before the first tick ----------------------------------------------------------------
    def start(self) -> None:
        """The static scene: world, bodies, the tree's edges, the run's description."""
        rr, w = self.rr, self.world
        self._log(E.WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._log(E.INFO, rr.TextDocument(json.dumps(self.info, indent=2, default=str)),
                  static=True)
        joists = list(getattr(w, "joists", ()))
        self._log(E.JOISTS, rr.Boxes3D(
            centers=[[j.x, j.y, j.height / 2] for j in joists],
            sizes=[[j.width, j.length, j.height] for j in joists],
            quaternions=[quaternion_rpy(0.0, 0.0, j.yaw) for j in joists],
            colors=[(190, 140, 80)] * len(joists), fill_mode="solid",
            labels=[f"joist {i}: {j.height * 100:.0f} cm" for i, j in enumerate(joists)]),
            static=True)
        clutter = list(getattr(w, "clutter", ()))
        sizes = [list(c.size) if c.shape == "box" else [2 * c.radius, 2 * c.radius, c.height]
                 for c in clutter]
        self._log(E.CLUTTER, rr.Boxes3D(
            centers=[[c.x, c.y, s[2] / 2] for c, s in zip(clutter, sizes, strict=True)],
            sizes=sizes, quaternions=[quaternion_rpy(0.0, 0.0, c.yaw) for c in clutter],
            colors=[(120, 120, 130)] * len(clutter), fill_mode="solid",
            labels=[c.shape for c in clutter]), static=True)
        if getattr(w, "goal_x", None) is not None:
            self._log(E.GOAL, rr.LineStrips3D([[[w.goal_x, -1.0, 0.0], [w.goal_x, 1.0, 0.0]]],
                                              colors=[_GREEN], labels=["goal"]), static=True)
        body = self.robot.body
        box = rr.Boxes3D(half_sizes=[[body.length / 2, body.width / 2, body.thickness / 2]],
                         colors=[(200, 200, 205)], fill_mode="solid")
        self._log(E.TRUE_BODY, box, static=True)
        self._log(E.EST_BODY, rr.Boxes3D(
            centers=[[0.0, 0.0, self.robot.stance.height]],
            half_sizes=[[body.length / 2, body.width / 2, body.thickness / 2]],
            colors=[(70, 140, 230, 90)]), static=True)
        self._log(E.TREE_GRAPH, rr.GraphEdges([(n.parent, n.label) for n in self.nodes
                                               if n.parent is not None], graph_type="directed"),
                  static=True)
        config = rr.StateConfiguration(values=list(STATUS_RGB),
                                       colors=[_rgb(s) for s in STATUS_RGB])
        for i, n in enumerate(self.nodes):
            self._log(node_entity(i, n.label), config, static=True)
        for path, colour, radius in ((E.EST_LEGS, (70, 140, 230), 0.004),
                                     (E.TRUE_LEGS, (235, 235, 235), 0.005),
                                     (E.EST_JOIST, (255, 170, 0), 0.008),
                                     (E.DETECTED, (255, 120, 0), 0.006),
                                     (E.LINES_3D, None, 0.003)):
            style = (rr.LineStrips3D.from_fields(radii=[radius]) if colour is None else
                     rr.LineStrips3D.from_fields(colors=[colour], radii=[radius]))
            self._log(path, style, static=True)
        self._log(E.CLOUD, rr.Points3D.from_fields(radii=[0.004]), static=True)
        self._log(E.TREE_GRAPH, rr.GraphNodes.from_fields(  # per tick: ids and colours
            positions=[(n.x, n.y) for n in self.nodes], labels=[n.label for n in self.nodes],
            show_labels=True), static=True)
        names = list(self.robot.joint_names)
        self._log(E.TORQUE, rr.SeriesLines(names=names), static=True)
        self._log(E.TEMPERATURE, rr.SeriesLines(names=names), static=True)
        self._log(E.ESTIMATE, rr.SeriesPoints(names=list(E.ESTIMATE_SERIES)), static=True)

    # -- every tick ---------------------------------------------------------------------------
    def on_tick(self, executor: Any) -> None:
        """The tick's rows, buffered; sent as columns at least every ``flush_every_s``."""
        ctx, add = executor.context, self.columns.add
        t = float(self.backend.now())
        tick = self._tick = int(executor.ticks)
        self._at(t)
        est = ctx.world_pose(ctx.estimator.latest()) if ctx.estimator is not None else None
        joints = ctx.backend.joint_state()
        if est is not None:
            add(E.EST, "transform", t, tick,
                ((est.x, est.y, 0.0), quaternion_rpy(0.0, 0.0, est.yaw)))
        true = true_body_pose(self.backend)
        q = np.array(joints.positions, dtype=float)  # a copy: the legs are drawn at the flush
        if true is not None:  # the legs once: on the true body, or else on the estimated one
            add(E.TRUE, "transform", t, tick, true)
            add(E.TRUE_LEGS, "legs", t, tick, (q, _ORIGIN))
        elif est is not None:
            add(E.EST_LEGS, "legs", t, tick, (q, self._stance))
        add(E.TORQUE, "scalars", t, tick, np.array(joints.efforts, dtype=float))
        temps = servo_temperatures(self.backend, self.robot)
        if temps is not None:
            add(E.TEMPERATURE, "scalars", t, tick, temps)
        state = getattr(ctx.perception, "state", None)
        joist = state.joist if state is not None else None
        add(E.EST_JOIST, "strips", t, tick, [edge_strip(joist)] if joist is not None else [])
        self._log_tree(t, tick)
        self._log_motion(ctx, est)
        if t >= self._next_path:
            self._next_path = t + PATH_PERIOD_S
            self._log_path(E.PATH_EST, est, 0.0, (70, 140, 230))
            if true is not None:
                x, y = float(true[0][0]), float(true[0][1])
                self._log_path(E.PATH_TRUE, Pose2D(x, y, 0.0), 0.0, (235, 235, 235))
        now = time.perf_counter()
        self._tick_wall, self._last_tick = now - self._last_tick, now
        # a tick early rather than late: the next flush would come a tick after the deadline
        if now - self._last_flush + self._tick_wall >= self.flush_every_s:
            self.flush()

    def flush(self) -> None:
        """Send the buffered rows (columns go to the sinks at once; rows logged one by one
        follow within ``stream.BATCHER_TICK_S``, rerun's batcher's tick)."""
        self._last_flush = time.perf_counter()
        self.columns.flush()

    def _log_path(self, path: str, pose: Pose2D | None, z: float, colour: tuple[int, ...]) -> None:
        """The path so far, one point more (kept in a growing array: converting a slice of
        it costs microseconds, a list of points grew with the run)."""
        if pose is None:
            return
        buf, n = self._path.get(path, (np.empty((64, 3), dtype=np.float32), 0))
        if n == len(buf):
            buf = np.concatenate([buf, np.empty_like(buf)])
        buf[n] = (pose.x, pose.y, z)
        self._path[path] = (buf, n + 1)
        t, tick = self._now
        # buf[: n + 1] stays as it is when the buffer grows or gets more points
        self.columns.add(path, "path", t, tick, (buf[: n + 1], colour, 0.003))

    def _log_tree(self, t: float, tick: int) -> None:
        rr, add = self.rr, self.columns.add
        statuses = [b.status._name_ for b in self._behaviours]  # status_names
        if statuses != self._colour_key:  # a new colours array only when a status changed
            self._colour_key = statuses
            self._colours = np.array([_RGB[s] for s in statuses], dtype=np.uint8)
        add(E.TREE_GRAPH, "graph", t, tick, (self._labels, self._colours))
        # the texts are made at the flush, for all its ticks at once, from the tick's values
        add(E.TREE_TEXT, "text", t, tick,
            (self._text.text, self._text.snapshot(statuses), "text/plain"))
        add(E.BLACKBOARD, "text", t, tick,
            (self._board.table, self._board.snapshot(statuses), "text/markdown"))
        if statuses != self._status:
            for i, (n, s) in enumerate(zip(self.nodes, statuses, strict=True)):
                if self._status[i] != s:
                    self._log(node_entity(i, n.label), rr.StateChange(state=s))
            self._status = statuses
        leaf = next((self.nodes[i].node for i in range(len(statuses) - 1, -1, -1)
                     if statuses[i] == "RUNNING" and self._leaves[i]), None)  # running_leaf's
        name = leaf.name if leaf is not None else None
        if leaf is not None and name != self._leaf:
            msg = leaf.feedback_message
            self._log(E.EVENTS, rr.TextLog(leaf.name + (f": {msg}" if msg else ""), level="INFO"))
        self._leaf = name

    def _log_motion(self, ctx: Any, est: Pose2D | None) -> None:
        motion = getattr(ctx.runner, "current", None)
        if motion is None or motion is self._motion or est is None:
            if motion is not None:
                self._motion = motion
            return
        self._motion = motion
        plan = motion_plan(motion, est)
        rr = self.rr
        self._log(E.FOOTHOLDS, rr.Points3D(plan.footholds, colors=[(255, 120, 0)], radii=[0.012],
                                           labels=None))
        self._log(E.SWINGS, rr.LineStrips3D(plan.swings, colors=[(255, 160, 60)],
                                            radii=[0.002]))
        self._log(E.EVENTS, rr.TextLog(f"motion {motion.name}: {len(plan.footholds)} footholds, "
                                       f"{motion.duration:.1f} s", level="DEBUG"))

    # -- every processed frame, at its capture stamp ------------------------------------------
    def on_frame(self, frame: Any, analysis: Any, pose: Any) -> None:
        """The frame's rows, at its capture stamp, buffered with the tick's."""
        rr = self.rr
        cam = self.tap.poses.get(float(frame.stamp)) if self.tap is not None else None
        if cam is None:
            cam = np.asarray(self._estimator_prior(frame.stamp), dtype=float)
        intr = frame.intrinsics
        if intr != self._intrinsics:  # the camera's intrinsics: static, once
            self._intrinsics = intr
            self._log(E.CAMERA, rr.Pinhole(
                focal_length=[intr.fx, intr.fy], principal_point=[intr.cx, intr.cy],
                width=intr.width, height=intr.height, camera_xyz=rr.ViewCoordinates.RDF,
                image_plane_distance=0.15), static=True)
        tick, add, stamp = self._tick, self.columns.add, float(frame.stamp)
        add(E.CAMERA, "matrix", stamp, tick, (cam[:3, 3], cam[:3, :3]))
        add(E.DEPTH, "depth", stamp, tick, (depth_mm(frame.image()), 1000.0))
        points = subsampled_cloud(frame, cam)
        add(E.CLOUD, "points", stamp, tick, (points, height_colours(points)))
        if analysis is not None:
            self._log_analysis(analysis, stamp)

    def _estimator_prior(self, stamp: float) -> np.ndarray:
        est = self.tap if self.tap is not None else None
        if est is not None and hasattr(est, "prior_camera_pose"):
            return est.prior_camera_pose(stamp)
        from joistbt.perception.camera import CameraMount

        return CameraMount().transform()

    def _log_analysis(self, analysis: Any, stamp: float) -> None:
        grid = analysis.grid
        spec = grid.spec
        top = spec.max_height
        raw = grid.heights
        add, tick = self.columns.add, self._tick
        grey = (60 + np.clip(np.nan_to_num(raw, nan=0.0) / top, 0, 1) * 195).astype(np.uint8)
        grey[np.isnan(raw)] = 0  # unknown cells black: the floor is grey
        add(E.GRID_RAW, "image", stamp, tick, grey)
        filled = (60 + np.clip(np.nan_to_num(analysis.filled, nan=0.0) / top, 0, 1) * 195)
        add(E.GRID_FILLED, "image", stamp, tick, filled.astype(np.uint8))

        lines = list(analysis.lines)
        est = analysis.estimate
        ends = [p for ln in lines for p in (ln.p0, ln.p1)]
        if est is not None:
            ends += [est.p0, est.p1]
        xy = np.asarray(ends, dtype=float).reshape(-1, 2)
        rows, cols = spec.xy_to_cell(xy[:, 0], xy[:, 1])
        strips = (np.stack([cols, rows], axis=-1) + 0.5).reshape(-1, 2, 2)
        colours = [_BLUE if ln.kept else _RED for ln in lines]
        radii = [0.6] * len(lines)
        if est is not None:
            colours.append((255, 170, 0))
            radii.append(1.5)
        add(E.GRID_LINES, "strips2d", stamp, tick, (strips, colours, radii))
        add(E.LINES_3D, "coloured strips", stamp, self._tick,
            ([[[*ln.p0, ln.top], [*ln.p1, ln.top]] for ln in lines], colours[:len(lines)]))
        if est is not None:
            add(E.DETECTED, "strips", stamp, self._tick, [edge_strip(est)])
            add(E.ESTIMATE, "scalars", stamp, self._tick, [est.distance, est.yaw_deg, est.height])

    # -- at the end ---------------------------------------------------------------------------
    def finish(self, result: dict[str, Any]) -> None:
        """The result, the outcome and any faults, at the backend's time now."""
        rr = self.rr
        self.columns.flush()
        self._at(float(self.backend.now()))
        for fault in result.get("faults") or []:
            self._log(E.EVENTS, rr.TextLog(f"fault: {fault}", level="ERROR"))
        level = "INFO" if result.get("status") == "SUCCESS" else "WARN"
        reason = f": {result['reason']}" if result.get("reason") else ""
        self._log(E.EVENTS, rr.TextLog(f"outcome {result.get('outcome')} "
                                       f"({result.get('status')}){reason}", level=level))
        self._log(E.RESULT, rr.TextDocument(json.dumps(result, default=str)))

    def close(self) -> None:
        """Flush and end the stream (the file gets its footer); safe to call twice."""
        if self._closed:
            return
        self._closed = True
        self.flush()
        self.stream.flush()  # everything to the file before its footer
        self.stream.disconnect()


def edge_strip(est: Any) -> list[list[float]]:
    """A joist estimate's near edge at its height, with the face down to the floor at both ends."""
    h = float(est.height)
    (x0, y0), (x1, y1) = est.p0, est.p1
    return [[x0, y0, 0.0], [x0, y0, h], [x1, y1, h], [x1, y1, 0.0]]


def true_body_pose(backend: Any) -> tuple[Sequence[float], Sequence[float]] | None:
    """The simulator's true base_link pose in the world: (translation, quaternion xyzw), from
    its ``true_pose`` (one physics-engine query) or its ground truth; None on hardware."""
    true_pose = getattr(backend, "true_pose", None)
    if callable(true_pose) and getattr(backend, "client", None) is not None:
        pos, quat = true_pose()
        return pos, quat
    gt = ground_truth_of(backend)
    if gt is None:
        return None
    p = gt.pose
    return (p.x, p.y, gt.body_height), quaternion_rpy(gt.roll, gt.pitch, p.yaw)


def servo_temperatures(backend: Any, robot: Any) -> list[float] | None:
    """The servos' last reported temperatures (deg C) in joint order, from a backend that reads
    them (``readings`` by servo id with ``temperature_c``); None when it reports none."""
    readings = getattr(backend, "readings", None)
    if not isinstance(readings, dict) or not readings:
        return None
    out = []
    for name in robot.joint_names:
        r = readings.get(robot.servos[name].id)
        if r is None or getattr(r, "health_stamp", 0.0) < 0:
            out.append(math.nan)
        else:
            out.append(float(r.temperature_c))
    return None if all(math.isnan(v) for v in out) else out
