"""``joistbt replay FILE.rrd``: open a run recording in rerun's viewer.

With a display the native viewer opens the file (``--at S`` puts its time cursor at S s of
the run, paused); ``--web`` serves rerun's web viewer over HTTP on this machine instead;
``--screenshot PNG`` renders the viewer offscreen (no display needed; a software renderer
such as Mesa's lavapipe will do) at ``--at S`` and saves the picture. Without a display,
``joistbt record summary`` reads the file as text.
"""

from __future__ import annotations

import argparse
import subprocess
import time
from pathlib import Path
from typing import Any

from joistbt import arguments as num
from joistbt.errors import JoistbtError
from joistbt.recording.stream import rerun_executable

WEB_PORT = 9090
HEADLESS_PORT = 9877  # the offscreen viewer's gRPC port (loopback)
LOAD_TIMEOUT_S = 300.0
SETTLE_S = 1.0  # s between the pictures compared


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("replay", help="open a run recording (.rrd) in rerun's viewer",
                            description="Open a recording written by "
                                        "`joistbt run --record FILE.rrd` in rerun's viewer.")
    parser.add_argument("file", type=Path, metavar="FILE.rrd", help="the recording")
    parser.add_argument("--at", type=float, metavar="S",
                        help="put the time cursor at S s on the run's clock, paused")
    parser.add_argument("--web", action="store_true",
                        help="serve rerun's web viewer over HTTP instead of opening a window")
    parser.add_argument("--web-port", type=num.port, default=WEB_PORT, metavar="PORT",
                        help=f"port of the web viewer (default {WEB_PORT})")
    parser.add_argument("--screenshot", type=Path, metavar="PNG",
                        help="render the viewer offscreen and save this picture, then quit")
    parser.add_argument("--size", default="1600x950", metavar="WxH",
                        help="the offscreen viewer's size in points (default 1600x950)")
    parser.set_defaults(func=main)


def viewer_command(file: Path, web: bool, web_port: int = WEB_PORT) -> list[str]:
    """The ``rerun`` command line that opens ``file``."""
    cmd = [rerun_executable(), str(file)]
    if web:
        cmd += ["--web-viewer", "--web-viewer-port", str(web_port), "--bind", "127.0.0.1"]
    return cmd


def _retry(call: Any, what: str, until: float) -> Any:
    """A viewer request, again while the viewer is too busy rendering to answer in time."""
    while True:
        try:
            return call()
        except (TimeoutError, RuntimeError) as exc:
            if time.monotonic() > until:
                raise JoistbtError(f"replay: the viewer did not {what} in time ({exc})") from exc
            time.sleep(1.0)


def settled_screenshot(viewer: Any, until: float) -> bytes:
    """The viewer's picture once two taken a second apart are the same: a view still
    fetching the moment's data (its corner dots moving) or laying it out is not done."""
    previous = b""
    while True:
        time.sleep(SETTLE_S)
        png = _retry(viewer.take_screenshot, "take a screenshot", until)
        if png and png == previous:
            return png
        if time.monotonic() > until:
            raise JoistbtError(f"replay: the viewer's picture did not settle within "
                               f"{LOAD_TIMEOUT_S:.0f} s")
        previous = png


def screenshot(file: Path, out: Path, at: float | None, size: str) -> None:
    """Open ``file`` in an offscreen viewer, wait until it has all of it, seek, save ``out``."""
    import rerun as rr

    from joistbt.recording.entities import SIM_TIME

    viewer = rr.Viewer.spawn(headless=True, port=HEADLESS_PORT, hide_welcome_screen=True,
                             executable_path=rerun_executable(),
                             extra_args=["--window-size", size, "--bind", "127.0.0.1"])
    until = time.monotonic() + LOAD_TIMEOUT_S
    try:
        _retry(lambda: viewer.open(str(file.resolve())), "open the file", until)
        while _retry(viewer.get_state, "report its state", until).loading:
            if time.monotonic() > until:
                raise JoistbtError(f"replay: {file} did not load within {LOAD_TIMEOUT_S:.0f} s")
            time.sleep(0.5)
        if at is not None:
            _retry(lambda: viewer.set_time(SIM_TIME, duration=at, play_state="paused"),
                   "seek", until)
        else:
            _retry(lambda: viewer.set_time(play_state="paused"), "pause", until)
        png = settled_screenshot(viewer, until)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(png)
    finally:
        viewer.quit()


def main(args: argparse.Namespace) -> int:
    from joistbt.recording import read_recording
    from joistbt.recording.stream import has_display

    rec = read_recording(args.file)  # a file rerun cannot read is an error here, not there
    end = rec.end_time or 0.0
    if args.at is not None and not 0.0 <= args.at <= end:
        raise JoistbtError(f"--at: expected a time from 0 to {end:.1f} s (the recording's "
                           f"end), found {args.at:g}")
    if args.screenshot is not None:
        screenshot(args.file, args.screenshot, args.at, args.size)
        print(f"screenshot: {args.screenshot} ({args.file} at t "
              f"{args.at if args.at is not None else 0.0:.1f} s)")
        return 0
    if not args.web and not has_display():
        raise JoistbtError(f"replay {args.file}: no display to open a window on (DISPLAY and "
                           f"WAYLAND_DISPLAY are unset); use --web to serve the web viewer, "
                           f"--screenshot PNG for a picture, or `joistbt record summary "
                           f"{args.file}` to read it as text")
    print(f"replay: {args.file} ({len(rec.entities)} entities, t 0-{end:.1f} s)"
          + (f" at http://127.0.0.1:{args.web_port}" if args.web else ""), flush=True)
    if args.at is not None and not args.web:
        import rerun as rr

        from joistbt.recording.entities import SIM_TIME

        viewer = rr.Viewer.spawn(executable_path=rerun_executable(), hide_welcome_screen=True)
        until = time.monotonic() + LOAD_TIMEOUT_S
        _retry(lambda: viewer.open(str(args.file.resolve())), "open the file", until)
        _retry(lambda: viewer.set_time(SIM_TIME, duration=args.at, play_state="paused"),
               "seek", until)
        return 0
    return subprocess.call(viewer_command(args.file, args.web, args.web_port))
