"""Where commands write: every output path is checked before the work that fills it, and
written so that nothing else is lost.

- A file to write (``-o``, ``--gif``) may be new or an existing regular file; a
  folder, a block device or a file inside something that is not a folder is refused in
  one line naming the option. Its folder (or the nearest one that exists) must take a
  new file, with 1 MiB free: a file is made there and removed.
- ``write_output`` writes a regular file whole (its folder made if missing; a temporary
  file in that folder, renamed over it, through a symlink to the file it names); a
  character device or a named pipe that exists (``/dev/null``, ``/dev/stdout``) is
  written in place, never replaced by a regular file.
- A folder to write in (``--out``) may be new or an existing folder, never a file.
"""

from __future__ import annotations

import os
import shutil
import stat
import tempfile
from collections.abc import Sequence
from pathlib import Path

from joistbt.errors import JoistbtError

MIN_FREE_BYTES = 1 << 20  # the result (tens of kB) and a record's first lines need this


def existing_folder(path: Path, option: str) -> Path:
    """The nearest folder that exists on the way to ``path`` (where it would be made)."""
    folder = path.parent
    while not folder.exists():
        folder = folder.parent
    if not folder.is_dir():
        raise JoistbtError(f"{option} {path}: cannot write there ({folder} is not a folder)")
    return folder


def probe(folder: Path, path: Path, option: str) -> None:
    """Create and remove a file in ``folder``: writable, and with room on its disk."""
    try:
        fd, made = tempfile.mkstemp(prefix=".joistbt-probe-", dir=folder)
        os.close(fd)
        os.unlink(made)
    except OSError as exc:
        raise JoistbtError(f"{option} {path}: cannot write in {folder}: "
                           f"{exc.strerror or exc}") from None
    free = shutil.disk_usage(folder).free
    if free < MIN_FREE_BYTES:
        raise JoistbtError(f"{option} {path}: only {free} bytes free on the disk of {folder}")


def _kind(path: Path) -> str | None:
    """What an existing non-regular path is ("a folder", "a named pipe", ...), else None."""
    try:
        mode = path.stat().st_mode
    except OSError:
        return None
    for test, what in ((stat.S_ISDIR, "a folder"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISFIFO, "a named pipe"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return what
    return None


def check_output_file(option: str, path: str | Path, suffixes: Sequence[str] = (),
                      devices: bool = False) -> None:
    """``path`` can take a file: a regular file or none yet (or, with ``devices``, a
    character device or named pipe to write in place), with one of ``suffixes`` when
    given, in a folder that takes a new file. Raises ``JoistbtError`` naming ``option``."""
    p = Path(path)
    kind = _kind(p)
    if kind == "a folder":
        raise JoistbtError(f"{option} {path}: is a folder; give a file name")
    if str(path).endswith(os.sep):  # Path() drops the slash: out/ would become the file out
        raise JoistbtError(f"{option} {path}: names a folder (it ends in {os.sep}); give a "
                           "file name")
    in_place = devices and kind in ("a character device", "a named pipe")
    if kind is not None and not in_place:
        raise JoistbtError(f"{option} {path}: is {kind}, not a regular file; give a file name")
    if kind is not None:
        return  # a device or pipe: written in place
    if suffixes and p.suffix.lower() not in suffixes:
        raise JoistbtError(f"{option} {path}: expected a {' or '.join(suffixes)} file name")
    target = p.resolve() if p.is_symlink() else p
    probe(existing_folder(target, option), p, option)


def check_output_folder(option: str, path: str | Path) -> None:
    """``path`` is a folder, or can be made: never an existing file."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise JoistbtError(f"{option} {path}: is an existing file; give a folder")
    probe(p if p.is_dir() else existing_folder(p, option), p, option)


def write_output(data: str | bytes, out: str, option: str = "-o") -> None:
    """``data`` into the file ``out``: a regular file written whole (a temporary file and a
    rename); an existing character device or named pipe written in place."""
    raw = data if isinstance(data, bytes) else data.encode()
    check_output_file(option, out, devices=True)
    target = Path(out)
    if _kind(target) is not None:
        _write_in_place(raw, target, option)
        return
    if target.is_symlink():
        target = target.resolve()  # the file it names is replaced, not the link
    try:
        target.parent.mkdir(parents=True, exist_ok=True)  # -o .vscode/x.json in a fresh checkout
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    except OSError as exc:
        raise JoistbtError(f"{option} {out}: cannot write there ({exc.strerror})") from None
    try:
        umask = os.umask(0)
        os.umask(umask)
        mode = target.stat().st_mode & 0o7777 if target.exists() else 0o666 & ~umask
        os.fchmod(fd, mode)  # as open() would have made it, not mkstemp's 0600
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
        os.replace(tmp, target)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise JoistbtError(f"{option} {out}: cannot write there ({exc.strerror})") from None


def _write_in_place(raw: bytes, target: Path, option: str) -> None:
    """Into a device or a pipe that exists; a pipe nobody reads is refused, not waited on."""
    try:
        fd = os.open(target, os.O_WRONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0))
    except OSError as exc:
        why = "a named pipe that nobody reads" if exc.errno == 6 else exc.strerror  # ENXIO
        raise JoistbtError(f"{option} {target}: cannot write there ({why})") from None
    try:
        os.set_blocking(fd, True)
        view = memoryview(raw)
        while view:
            view = view[os.write(fd, view):]
    except OSError as exc:
        raise JoistbtError(f"{option} {target}: cannot write there ({exc.strerror})") from None
    finally:
        os.close(fd)
