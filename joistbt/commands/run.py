"""``joistbt run``: tick a mission against a backend and say what the robot did.

Exit 0 when the tree ends SUCCESS, 1 on FAILURE (the reason is printed), 2 on bad
input (a located message, no traceback, nothing written), 128 + the signal when stopped
by one: 130 Ctrl-C (SIGINT), 143 SIGTERM, 129 SIGHUP (the result is still written,
status INVALID). Arguments and output paths are checked before anything runs. On a
terminal a live one-line status shows sim time, the running leaf and the latest
estimate; otherwise one plain line per change of leaf.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any, TextIO

from joistbt.commands._missionargs import add_set_argument, overrides
from joistbt.commands._outputs import existing_folder, probe
from joistbt.errors import JoistbtError
from joistbt.mission.shipped import mission_file
from joistbt.recording import options as recording_options

TIME_LIMIT_MAX_S = 86_400.0  # a day of backend time: longer is a typo, not an attic
SEED_MAX = 2**32 - 1  # numpy's and PyBullet's seeds are unsigned 32-bit
CAMERA_X = 0.25  # m ahead of the body centre: the report's camera offset (CameraMount.x)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from joistbt.runtime.session import DEFAULT_BACKEND, DEFAULT_MISSION, DEFAULT_WORLD

    parser = sub.add_parser("run", help="run a mission against a backend (simulator by default)",
                            description="Run a mission file against a backend and world.")
    parser.add_argument("mission", nargs="?", default=DEFAULT_MISSION, metavar="MISSION",
                        help="a shipped mission's name (joistbt missions) or a mission file "
                             f"(default {DEFAULT_MISSION})")
    parser.add_argument("--world", default=DEFAULT_WORLD,
                        help=f"built-in world name or world file (default {DEFAULT_WORLD})")
    parser.add_argument("--backend", default=DEFAULT_BACKEND,
                        help=f"backend name (default {DEFAULT_BACKEND})")
    parser.add_argument("--gui", action="store_true", help="open the simulator's window")
    add_set_argument(parser)
    parser.add_argument("--result", type=Path, metavar="FILE", help="write the result JSON here")
    parser.add_argument("--record", type=Path, metavar="FILE.rrd|DIR",
                        help="FILE.rrd: one rerun recording of the run (joistbt replay, "
                             "joistbt record summary); DIR: a folder with run.rrd, the tick "
                             "log, the result and the tree picture")
    recording_options.add_arguments(parser)
    parser.add_argument("--force", action="store_true",
                        help="let --record replace an existing record or file")
    parser.add_argument("--seed", type=int, default=0,
                        help=f"simulator seed, 0 to {SEED_MAX} (default 0)")
    parser.add_argument("--time-limit", type=float, default=400.0, metavar="S",
                        help="stop after this much backend time, 0 < S <= "
                             f"{TIME_LIMIT_MAX_S:.0f} (default 400 s)")
    parser.add_argument("--port", help="serial port (hardware backends)")
    parser.add_argument("--camera", help="camera of a hardware backend (e.g. realsense)")
    parser.add_argument("--speed-scale", type=float, metavar="S",
                        help="hardware backends: multiply the speeds of the start-up stand "
                             "and of the sit-down on a stop signal (0 < S <= 4; default 1)")
    parser.set_defaults(func=main)


def last_running_leaf(root: Any) -> Any:
    """``joistbt.runtime.execution.running_leaf``: the last RUNNING leaf in the tree's order
    other than the every-tick perception update, searched from the right with a stack (this
    runs every tick; the nested generators of ``iterate`` cost more than the whole search)."""
    from py_trees.common import Status

    stack = [root]
    while stack:
        node = stack.pop()
        if node.children:
            stack.extend(node.children)  # popped last child first
        elif node.status == Status.RUNNING and type(node).__name__ != "UpdatePerception":
            return node
    return None


class StatusLine:
    """Live status: one rewritten line on a terminal, plain lines on a pipe or file."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.tty = stream.isatty()
        self._last_leaf: str | None = None
        self._last_draw = 0.0
        self._width = 0

    def __call__(self, executor: Any) -> None:
        leaf = last_running_leaf(executor.root)
        name = leaf.name if leaf is not None else "-"
        t = executor.context.now()
        if self.tty:
            now = time.perf_counter()
            if now - self._last_draw < 0.1 and name == self._last_leaf:
                return
            self._last_draw = now
            state = executor.context.perception.state
            est = state.joist if state is not None else None
            joist = ("no joist" if est is None else
                     f"joist {est.distance:.2f} m {est.yaw_deg:+.1f} deg h {est.height:.3f} m")
            text = f"t {t:6.1f} s  {name:<18} {joist}"
            pad = max(0, self._width - len(text))
            self._width = len(text)
            self.stream.write("\r" + text + " " * pad)
            self.stream.flush()
        elif name != self._last_leaf:
            msg = leaf.feedback_message if leaf is not None else ""
            self.stream.write(f"t {t:6.1f} s  {name}" + (f": {msg}" if msg else "") + "\n")
            self.stream.flush()
        self._last_leaf = name

    def close(self) -> None:
        if self.tty and self._width:
            self.stream.write("\n")
            self.stream.flush()


def camera_distance(estimate: dict[str, Any], camera_x: float) -> float | None:
    """An estimate's near edge line from the camera's ground point (the approach rule's
    reference), perpendicular, m; None when the estimate has no edge points."""
    p0, p1 = estimate.get("p0"), estimate.get("p1")
    if not p0 or not p1:
        return None
    dx, dy = p1[0] - p0[0], p1[1] - p0[1]
    length = math.hypot(dx, dy)
    if length < 1e-6:
        return float(estimate["distance"]) - camera_x
    return abs((camera_x - p0[0]) * dy - (0.0 - p0[1]) * dx) / length


def _distances(estimate: dict[str, Any], camera_x: float) -> str:
    """'0.80 m from the body centre, 0.55 m from the camera'."""
    text = f"{estimate['distance']:.2f} m from the body centre"
    cam = camera_distance(estimate, camera_x)
    return text if cam is None else f"{text}, {cam:.2f} m from the camera"


def climb_lines(motions: list[dict[str, Any]]) -> list[str]:
    """'climb from t 40.2 s: front 10.9 s, middle 13.5 s, back 27.3 s, 51.7 s in all', one
    line per climb the runner played (a stage that did not end normally says how it ended)."""
    climbs: list[list[dict[str, Any]]] = []
    for m in motions:
        if m["name"] == "climb_front" or (m["name"].startswith("climb_") and not climbs):
            climbs.append([])
        if m["name"].startswith("climb_"):
            climbs[-1].append(m)
    lines = []
    for stages in climbs:
        parts = [f"{m['name'].removeprefix('climb_')} {m['played_s']:.1f} s"
                 + ("" if m["how"] == "done" else f" ({m['how']})")
                 for m in stages if m["played_s"] is not None]
        total = sum(m["played_s"] for m in stages if m["played_s"] is not None)
        lines.append(f"climb from t {stages[0]['start_s']:.1f} s: {', '.join(parts)}, "
                     f"{total:.1f} s in all")
    return lines


def summary(result: dict[str, Any], camera_x: float = CAMERA_X) -> list[str]:
    """A few lines a person reads: outcome, times, estimates, ground truth. Every distance
    names its reference: the body centre (base_footprint) or the camera (``camera_x`` m
    ahead of it, where the approach rule measures from)."""
    from joistbt.record import joist_line

    lines = [f"outcome: {result['outcome']} ({result['status']})"]
    if result.get("reason"):
        lines.append(f"reason: {result['reason']}")
    sim, wall = result["sim_time_s"] or 0.0, result["wall_time_s"] or 0.0
    ratio = f", {sim / wall:.1f}x real time" if wall else ""
    clock = "simulated" if result.get("fell") is not None else "on the backend's clock"
    lines.append(f"time: {sim:.1f} s {clock}, {wall:.1f} s wall{ratio}")
    est = result.get("estimates") or []
    if est:
        first, last = est[0], est[-1]
        lines.append(f"first estimate at t {first['t']:.1f} s: near edge "
                     f"{_distances(first, camera_x)}; yaw {first['yaw_deg']:+.1f} deg, "
                     f"height {first['height']:.3f} m")
        lines.append(f"last of {len(est)} estimates at t {last['t']:.1f} s: near edge "
                     f"{_distances(last, camera_x)}; yaw {last['yaw_deg']:+.1f} deg, "
                     f"height {last['height']:.3f} m")
    else:
        lines.append("estimates: none")
    lines += [joist_line(j) for j in result.get("joists", [])]
    lines += climb_lines(result.get("motions") or [])
    peaks = result.get("torque_peaks_nm")
    if peaks:
        lines.append("torque peaks: " + ", ".join(f"{k} {v:.2f}" for k, v in peaks.items())
                     + " N m (the AX-18A stalls at 1.8 N m)")
    if result.get("attic_m") is not None:
        speed = result.get("attic_m_per_min")
        lines.append(f"attic: {result['attic_m']:.2f} m along the path in {sim:.1f} s"
                     + (f", {speed:.2f} m per minute" if speed is not None else ""))
    pose = result.get("final_pose") or {}
    if result.get("fell") is not None:
        lines.append(f"fell: {'YES' if result['fell'] else 'no'}; final pose of the body centre "
                     f"(world frame, ground truth): x {pose.get('x')} m, y {pose.get('y')} m, "
                     f"yaw {pose.get('yaw_deg')} deg")
        errors = result.get("estimator") or {}
        if errors.get("final_position_m") is not None:
            lines.append(f"estimator error against ground truth: final "
                         f"{errors['final_position_m']:.3f} m, {errors['final_heading_deg']:.1f} "
                         f"deg; worst {errors['worst_position_m']:.3f} m, "
                         f"{errors['worst_heading_deg']:.1f} deg")
    elif pose:
        lines.append(f"final pose of the body centre (world frame, estimated): x {pose.get('x')} "
                     f"m, y {pose.get('y')} m, yaw {pose.get('yaw_deg')} deg")
    return lines


def check_arguments(args: argparse.Namespace) -> None:
    """Refuse numbers the run cannot honour, before anything starts (one line each)."""
    limit = args.time_limit
    if not (math.isfinite(limit) and 0.0 < limit <= TIME_LIMIT_MAX_S):
        raise JoistbtError(f"--time-limit: expected seconds, a finite number > 0 and <= "
                           f"{TIME_LIMIT_MAX_S:.0f}, found {limit:g}")
    if not 0 <= args.seed <= SEED_MAX:
        raise JoistbtError(f"--seed: expected a whole number from 0 to {SEED_MAX}, "
                           f"found {args.seed}")
    mission = mission_file(args.mission)
    if not mission.exists():
        raise JoistbtError(f"no mission file '{args.mission}'")
    if not mission.is_file():
        raise JoistbtError(f"mission '{args.mission}' is not a regular file")
    args.mission = str(mission)


def _camera_x(world: Any) -> float:
    """How far the world's camera sits ahead of the body centre (m), for the summary."""
    from joistbt.world import load_world

    try:
        return float(load_world(world).camera.forward)
    except JoistbtError:
        return CAMERA_X


def check_result_path(path: Path) -> None:
    """``--result FILE``: a regular file (or none yet) in a folder that can be written."""
    option = "--result"
    if path.is_dir():
        raise JoistbtError(f"{option} {path}: is a folder; give a file name")
    if path.exists() and not path.is_file():
        raise JoistbtError(f"{option} {path}: is not a regular file (a device, FIFO or "
                           "socket); give a file name")
    probe(existing_folder(path, option), path, option)


def check_record_path(path: Path, force: bool) -> None:
    """``--record DIR``: a new or empty folder, or with ``--force`` one replaced."""
    option = "--record"
    if path.exists() and not path.is_dir():
        if not force:
            raise JoistbtError(f"{option} {path}: is an existing file; give a folder, or "
                               "--force to replace it")
        if not path.is_file():
            raise JoistbtError(f"{option} {path}: is not a regular file or folder")
    elif path.is_dir() and any(path.iterdir()) and not force:
        raise JoistbtError(f"{option} {path}: folder is not empty (a previous record?); "
                           "give another, or --force to write over it")
    probe(path if path.is_dir() else existing_folder(path, option), path, option)


def check_inputs(settings: Any) -> None:
    """Load the mission and the world and check the detector's parameters, as the run does
    first: each problem raises its located error."""
    from joistbt.mission.loader import load_mission
    from joistbt.runtime.session import detector_config
    from joistbt.world import load_world

    mission = load_mission(settings.mission, dict(settings.overrides))
    world = load_world(settings.world)
    detector_config(mission.parameters, world.camera.forward,
                    marks={n: d.mark for n, d in mission.declarations.items()},
                    from_set=tuple(settings.overrides))


def main(args: argparse.Namespace) -> int:
    from joistbt.commands.pose import scaled_pose_params
    from joistbt.runtime.session import (
        ResultNotWritten,
        RunSettings,
        interrupted_run,
        run_mission,
    )
    from joistbt.signals import Interrupted

    check_arguments(args)
    options: dict[str, Any] = {k: v for k, v in (("port", args.port), ("camera", args.camera))
                               if v}
    pose_params = (scaled_pose_params(args.speed_scale) if args.speed_scale is not None
                   else None)
    if args.result:
        check_result_path(args.result)
        inputs = [Path(args.mission), Path(args.world)]
        if any(p.exists() and p.resolve() == args.result.resolve() for p in inputs):
            raise JoistbtError(f"--result {args.result}: is an input of the run (the mission "
                               "or the world file); give another file")
    if recording_options.is_recording_file(args.record):
        recording_options.check_recording_path(args.record, args.force)
    elif args.record:
        check_record_path(args.record, args.force)
    settings = RunSettings(mission=Path(args.mission), world=args.world, backend=args.backend,
                           gui=args.gui, overrides=overrides(args), seed=args.seed,
                           time_limit_s=args.time_limit, result_path=args.result,
                           backend_options=options, pose_params=pose_params,
                           **recording_options.settings_fields(args))
    if args.record and args.force and args.record.is_file():
        check_inputs(settings)  # nothing is replaced for a run that bad input would stop
        args.record.unlink()  # replaced by the record folder
    status = StatusLine(sys.stderr if not sys.stdout.isatty() and sys.stderr.isatty()
                        else sys.stdout)
    failure: JoistbtError | None = None
    try:
        run = run_mission(settings, on_tick=status)
    except Interrupted as exc:  # a run a stop signal ended, safely and written
        stopped = interrupted_run(exc)
        if stopped is None:
            raise
        run = stopped
    except ResultNotWritten as exc:
        if exc.run is None:
            raise
        run, failure = exc.run, exc
    finally:
        status.close()
    for line in summary(run.result, _camera_x(settings.world)):
        print(line)
    if failure is not None:  # nothing lost: the result goes to stdout instead
        from joistbt.record import finite_json

        print(json.dumps(finite_json(run.result), indent=2, allow_nan=False))
        raise failure
    if args.result:
        print(f"result: {args.result}")
    if args.record:
        print(recording_options.written(args))
    from joistbt import signals

    stopped_by = run.report.signal or next(iter(signals.received()), None)
    if stopped_by:
        return 128 + stopped_by
    status_name = run.result["status"]
    if status_name == "SUCCESS":
        return 0
    if status_name == "INVALID":
        return 130
    return 1
