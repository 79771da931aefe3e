"""The missions shipped inside the package (``joistbt/missions/``), found by name.

A mission argument is a shipped mission's name (``cross_joist``, or ``lib/climb`` for the
shipped library, as ``joistbt missions`` lists them) or a path to a file: text with a
``.yaml``, ``.yml`` or ``.xml`` suffix is a path; so is text with a folder separator that
names no shipped file, or that exists here; a suffix-less file that exists is still read as
a path when no shipped mission has that name. The library the shipped missions include
lives in ``joistbt/missions/lib/``.
"""

from __future__ import annotations

import os
import re
from importlib import resources
from pathlib import Path

import yaml

from joistbt.errors import JoistbtError, did_you_mean

MISSION_SUFFIXES = (".yaml", ".yml", ".xml")
DEFAULT_MISSION = "cross_joist"  # the report's mission
SHIPPED_NAME = re.compile(r"(lib/)?\w+")  # a name a shipped file can have


def missions_folder() -> Path:
    """The folder of the shipped missions, wherever the package is installed."""
    return Path(str(resources.files("joistbt") / "missions"))


def library_folder() -> Path:
    """The shipped mission library (``include: [lib/climb.yaml]``)."""
    return missions_folder() / "lib"


def shipped_missions() -> list[str]:
    """Names of the shipped missions (not the library), sorted."""
    return sorted(p.stem for p in missions_folder().glob("*.yaml"))


def is_path(text: str) -> bool:
    """True when a mission argument names a file rather than a shipped mission."""
    seps = [s for s in (os.sep, os.altsep) if s]
    return Path(text).suffix.lower() in MISSION_SUFFIXES or any(s in text for s in seps)


def mission_file(name_or_path: str | Path) -> Path:
    """The file of a shipped mission by name, or the path as given; an unknown name raises
    ``JoistbtError`` naming the shipped missions."""
    text = str(name_or_path)
    if Path(text).suffix.lower() in MISSION_SUFFIXES:
        return Path(text)
    if SHIPPED_NAME.fullmatch(text):  # ``lib/climb`` as ``joistbt missions`` lists it
        shipped = missions_folder() / f"{text}.yaml"
        if shipped.is_file() and not (is_path(text) and Path(text).exists()):
            return shipped
    if is_path(text) or Path(text).exists():
        return Path(text)
    names = shipped_missions()
    raise JoistbtError(f"no shipped mission '{text}'{did_you_mean(text, names)} (shipped: "
                       f"{', '.join(names)}; `joistbt missions` lists them; or give a .yaml "
                       "or .xml file)")


def description(path: Path) -> str:
    """The ``description:`` of a shipped mission file, on one line ("" when it has none)."""
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    text = data.get("description", "") if isinstance(data, dict) else ""
    return " ".join(str(text).split())


__all__ = ["DEFAULT_MISSION", "MISSION_SUFFIXES", "description", "is_path", "library_folder",
           "mission_file", "missions_folder", "shipped_missions"]
