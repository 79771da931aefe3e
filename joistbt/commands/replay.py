"""``joistbt replay FILE.rrd``: open a run recording in rerun's viewer.

With a display the native viewer opens the file; ``--web`` serves rerun's web viewer over
HTTP on this machine instead (open the printed address in a browser); without a display
and without ``--web`` it says so, and ``joistbt record summary`` reads the file as text.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

from joistbt.errors import JoistbtError

WEB_PORT = 9090


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("replay", help="open a run recording (.rrd) in rerun's viewer",
                            description="Open a recording written by "
                                        "`joistbt run --record FILE.rrd` in rerun's viewer.")
    parser.add_argument("file", type=Path, metavar="FILE.rrd", help="the recording")
    parser.add_argument("--web", action="store_true",
                        help="serve rerun's web viewer over HTTP instead of opening a window")
    parser.add_argument("--web-port", type=int, default=WEB_PORT, metavar="PORT",
                        help=f"port of the web viewer (default {WEB_PORT})")
    parser.set_defaults(func=main)


def viewer_command(file: Path, web: bool, web_port: int = WEB_PORT) -> list[str]:
    """The ``rerun`` command line that opens ``file`` (the SDK's own viewer executable)."""
    exe = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    if not Path(exe).exists():
        raise JoistbtError("replay needs rerun's viewer: pip install 'joistbt[viewer]'")
    cmd = [exe, str(file)]
    if web:
        cmd += ["--web-viewer", "--web-viewer-port", str(web_port), "--bind", "127.0.0.1"]
    return cmd


def main(args: argparse.Namespace) -> int:
    from joistbt.recording import read_recording
    from joistbt.recording.stream import has_display

    rec = read_recording(args.file)  # a file rerun cannot read is an error here, not there
    if not args.web and not has_display():
        raise JoistbtError(f"replay {args.file}: no display to open a window on (DISPLAY and "
                           f"WAYLAND_DISPLAY are unset); use --web to serve the web viewer, or "
                           f"`joistbt record summary {args.file}` to read it as text")
    end = rec.end_time or 0.0
    print(f"replay: {args.file} ({len(rec.entities)} entities, t 0-{end:.1f} s)"
          + (f" at http://127.0.0.1:{args.web_port}" if args.web else ""), flush=True)
    return subprocess.call(viewer_command(args.file, args.web, args.web_port))
