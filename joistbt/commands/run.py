"""``joistbt run``: tick a mission against a backend and say what the robot did.

Exit 0 when the tree ends SUCCESS, 1 on FAILURE (the reason is printed), 2 on bad
input (a located message, no traceback), 130 when interrupted (the result is still
written, status INVALID). On a terminal a live one-line status shows sim time, the
running leaf and the latest estimate; otherwise one plain line per change of leaf.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any, TextIO

from joistbt.commands._missionargs import add_set_argument, overrides
from joistbt.errors import JoistbtError


def register(sub: argparse._SubParsersAction) -> None:
    from joistbt.session import DEFAULT_BACKEND, DEFAULT_MISSION, DEFAULT_WORLD

    parser = sub.add_parser("run", help="run a mission against a backend (simulator by default)",
                            description="Run a mission file against a backend and world.")
    parser.add_argument("mission", nargs="?", default=DEFAULT_MISSION, metavar="MISSION",
                        help=f"mission file (default {DEFAULT_MISSION})")
    parser.add_argument("--world", default=DEFAULT_WORLD,
                        help=f"built-in world name or world file (default {DEFAULT_WORLD})")
    parser.add_argument("--backend", default=DEFAULT_BACKEND,
                        help=f"backend name (default {DEFAULT_BACKEND})")
    parser.add_argument("--gui", action="store_true", help="open the simulator's window")
    add_set_argument(parser)
    parser.add_argument("--result", type=Path, metavar="FILE", help="write the result JSON here")
    parser.add_argument("--record", type=Path, metavar="DIR",
                        help="write the tick log, result, frame figures, tree PNG and GIF here")
    parser.add_argument("--seed", type=int, default=0, help="simulator seed (default 0)")
    parser.add_argument("--time-limit", type=float, default=400.0, metavar="S",
                        help="stop after this much backend time (default 400 s)")
    parser.add_argument("--port", help="serial port (hardware backends)")
    parser.add_argument("--camera", help="camera of a hardware backend (e.g. realsense)")
    parser.set_defaults(func=main)


class StatusLine:
    """Live status: one rewritten line on a terminal, plain lines on a pipe or file."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.tty = stream.isatty()
        self._last_leaf: str | None = None
        self._last_draw = 0.0
        self._width = 0

    def __call__(self, executor: Any) -> None:
        from joistbt.execution import running_leaf

        leaf = running_leaf(executor.root)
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


def summary(result: dict[str, Any]) -> list[str]:
    """A few lines a person reads: outcome, times, first estimate, ground truth."""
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
        lines.append(f"first estimate at t {first['t']:.1f} s: distance {first['distance']:.2f} m, "
                     f"yaw {first['yaw_deg']:+.1f} deg, height {first['height']:.3f} m"
                     f" ({len(est)} estimates; last: {last['distance']:.2f} m, "
                     f"{last['yaw_deg']:+.1f} deg, {last['height']:.3f} m)")
    else:
        lines.append("estimates: none")
    for j in result.get("joists", []):
        lines.append(f"joist {j['index']}: {'crossed' if j['crossed'] else 'not crossed'}, "
                     f"body {'TOUCHED' if j['touched_by_body'] else 'never touched'} it, "
                     f"{j['shin_contacts']} shin contacts")
    if result.get("fell") is not None:
        pose = result.get("final_pose") or {}
        lines.append(f"fell: {'YES' if result['fell'] else 'no'}; final pose x {pose.get('x')} m, "
                     f"y {pose.get('y')} m, yaw {pose.get('yaw_deg')} deg")
    return lines


def main(args: argparse.Namespace) -> int:
    from joistbt.session import RunSettings, run_mission

    mission = Path(args.mission)
    if not mission.exists():
        raise JoistbtError(f"no mission file '{args.mission}'")
    options = {k: v for k, v in (("port", args.port), ("camera", args.camera)) if v}
    settings = RunSettings(mission=mission, world=args.world, backend=args.backend,
                           gui=args.gui, overrides=overrides(args), seed=args.seed,
                           time_limit_s=args.time_limit, record_dir=args.record,
                           result_path=args.result, backend_options=options)
    status = StatusLine(sys.stderr if not sys.stdout.isatty() and sys.stderr.isatty()
                        else sys.stdout)
    try:
        run = run_mission(settings, on_tick=status)
    finally:
        status.close()
    for line in summary(run.result):
        print(line)
    if args.result:
        print(f"result: {args.result}")
    if args.record:
        print(f"record: {args.record}/ (ticks.jsonl, result.json, tree.png, frames/, run.gif)")
    status_name = run.result["status"]
    if status_name == "SUCCESS":
        return 0
    if status_name == "INVALID":
        return 130
    return 1
