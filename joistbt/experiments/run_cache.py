"""Finished mission runs kept on disk, so a study (or a test) that needs a run another one
already made reads its result instead of simulating it again.

A run is deterministic: the same mission, world, seed, detector overrides, time limit and
code give the same result file. The key is a hash of all of them (the code as the hash of
every source and data file of joistbt and the PyBullet backend), so a cached result can
only stand for the run it came from. Processes sharing a directory take a lock per key:
the second to ask waits for the first to finish, then reads its result.
"""

from __future__ import annotations

import dataclasses
import fcntl
import functools
import hashlib
import json
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import joistbt
from joistbt.world import World, load_world

_SOURCE_SUFFIXES = (".py", ".yaml", ".yml", ".urdf", ".json")


@functools.cache
def code_hash() -> str:
    """Hash of every source and data file of joistbt and of the PyBullet backend."""
    roots = [Path(joistbt.__file__).resolve().parent]
    try:
        import joistbt_pybullet

        roots.append(Path(joistbt_pybullet.__file__).resolve().parent)
    except ImportError:
        pass
    digest = hashlib.sha256()
    for root in roots:
        for path in sorted(root.rglob("*")):
            if path.suffix in _SOURCE_SUFFIXES and "__pycache__" not in path.parts:
                digest.update(str(path.relative_to(root.parent)).encode())
                digest.update(path.read_bytes())
    return digest.hexdigest()


def run_key(mission: str | Path, world: str | World, seed: int,
            detector: Mapping[str, Any], time_limit_s: float) -> str:
    """The key of one run: everything that decides its result, hashed. The world counts by
    its contents, not by the file it was read from (``World.source``, which no run reads):
    a built-in world is the same world read from the checkout or from an installed wheel."""
    w = load_world(world) if isinstance(world, str) else world
    contents = {k: v for k, v in dataclasses.asdict(w).items() if k != "source"}
    fields = {"mission": hashlib.sha256(Path(mission).read_bytes()).hexdigest(),
              "world": repr(contents), "seed": int(seed),
              "detector": repr(sorted(detector.items())), "time_limit_s": float(time_limit_s),
              "code": code_hash()}
    return hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()[:32]


def cached(directory: Path | None, key: str,
           compute: Callable[[], dict[str, Any]]) -> dict[str, Any]:
    """The result stored under ``key`` in ``directory``, else ``compute()`` stored there;
    with no directory, ``compute()``."""
    if directory is None:
        return compute()
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{key}.json"
    with open(directory / f"{key}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if path.exists():
            return json.loads(path.read_text())
        result = compute()
        partial = path.with_suffix(f".{os.getpid()}.tmp")
        partial.write_text(json.dumps(result, allow_nan=False))
        partial.replace(path)
        return result


__all__ = ["cached", "code_hash", "run_key"]
