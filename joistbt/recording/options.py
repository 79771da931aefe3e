"""``joistbt run``'s recording options (``--record``, ``--view``, ``--gif``, ``--frames``) as
RunSettings fields, checked before anything runs."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from joistbt.errors import JoistbtError
from joistbt.recording.stream import live_view


def is_recording_file(path: Path | None) -> bool:
    """``--record FILE.rrd`` is one rerun recording; any other path is a record folder."""
    return path is not None and path.suffix.lower() == ".rrd"


def positive_int(text: str) -> int:
    """argparse type for ``--frames N``: a whole number >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, found '{text}'") \
            from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, found {value}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``--view [URL]``, ``--gif`` and ``--frames N`` (``--record`` is the run's own)."""
    parser.add_argument("--view", nargs="?", const="", default=None, metavar="URL",
                        help="stream the run to a live rerun viewer: spawned here with a "
                             "display, served on rerun+http://127.0.0.1:9876/proxy without "
                             "one, or sent to the viewer at URL (rerun+http://HOST:PORT/proxy)")
    parser.add_argument("--gif", action="store_true",
                        help="with --record: also a GIF from a third-person camera "
                             "(DIR/run.gif, or FILE.gif beside FILE.rrd)")
    parser.add_argument("--frames", type=positive_int, metavar="N",
                        help="with --record: also the detector's figures of every Nth frame "
                             "(DIR/frames/, or FILE-frames/ beside FILE.rrd)")


def check_recording_path(path: Path, force: bool) -> None:
    """``--record FILE.rrd``: a new file, or an existing one with ``--force``, in a folder
    that exists or can be made."""
    if path.is_dir():
        raise JoistbtError(f"--record {path}: is a folder; a .rrd path is one recording file")
    if path.exists() and not path.is_file():
        raise JoistbtError(f"--record {path}: is not a regular file (a device, FIFO or "
                           "socket); give a file name")
    if path.exists() and not force:
        raise JoistbtError(f"--record {path}: exists; give another name, or --force to "
                           "replace it")
    folder = path.parent
    while not folder.exists():
        folder = folder.parent
    if not folder.is_dir():
        raise JoistbtError(f"--record {path}: {folder} is not a folder")


def settings_fields(args: argparse.Namespace) -> dict[str, Any]:
    """RunSettings fields for the recording options; ``--gif``/``--frames`` need ``--record``."""
    record: Path | None = args.record
    gif, frames = bool(getattr(args, "gif", False)), getattr(args, "frames", None)
    if record is None and (gif or frames):
        raise JoistbtError(f"{'--gif' if gif else '--frames'}: needs --record FILE.rrd or "
                           "--record DIR (where to write it)")
    view = getattr(args, "view", None)
    live_view(view)  # a bad URL is refused before anything runs
    out: dict[str, Any] = {"view": view, "record_frames": bool(frames),
                           "record_gif": gif, "frames_every": frames or 1}
    if is_recording_file(record):
        assert record is not None
        out["rrd_path"] = record
        out["record_dir"] = None
        if frames:
            out["frames_dir"] = record.with_name(record.stem + "-frames")
        if gif:
            out["gif_path"] = record.with_suffix(".gif")
    else:
        out["record_dir"] = record
    return out


def written(args: argparse.Namespace) -> str | None:
    """The line ``joistbt run`` prints about what it recorded (None when nothing)."""
    record: Path | None = args.record
    if record is None:
        return None
    extras = []
    if is_recording_file(record):
        if args.frames:
            extras.append(f"{record.with_name(record.stem + '-frames')}/")
        if args.gif:
            extras.append(str(record.with_suffix(".gif")))
        return (f"recording: {record} (joistbt replay {record}; joistbt record summary "
                f"{record})" + (f"; also {', '.join(extras)}" if extras else ""))
    parts = ["run.rrd", "ticks.jsonl", "result.json", "tree.png"]
    if args.frames:
        parts.append("frames/")
    if args.gif:
        parts.append("run.gif")
    return f"record: {record}/ ({', '.join(parts)})"
