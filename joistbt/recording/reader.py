"""Reading a run recording back with rerun's own reader (``rerun.chunk.RrdReader``): per
entity, its rows on the simulation clock and its columns, for tests and ``record summary``.

A recording cut short (the run was killed) has no footer; rerun reads it up to its last
complete message, and so does this.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from joistbt.errors import JoistbtError
from joistbt.recording.entities import LOG_TIME, SIM_TIME, TICK


@dataclass
class EntityRows:
    """One entity's temporal rows (in the order logged) and its static row, if any."""

    path: str
    times: list[float] = field(default_factory=list)  # sim_time (s) of each row
    ticks: list[int | None] = field(default_factory=list)
    log_times: list[float | None] = field(default_factory=list)  # wall clock (s since epoch)
    static: dict[str, Any] = field(default_factory=dict)
    # "Archetype:component" -> the file's arrays of it, and the row each starts at; turned
    # into Python values on first use (a run's depth images are millions of them)
    _arrays: dict[str, list[tuple[int, Any]]] = field(default_factory=dict, repr=False)
    _values: dict[str, list[Any]] = field(default_factory=dict, repr=False)

    @property
    def count(self) -> int:
        return len(self.times)

    def column(self, name: str) -> list[Any]:
        """Rows of one component column (None where a row did not log it)."""
        values = self._values.get(name)
        if values is None:
            values = [None] * self.count
            for start, array in self._arrays.get(name, ()):
                values[start:start + len(array)] = array.to_pylist()
            self._values[name] = values
        return values

    def last(self, name: str) -> Any:
        values = [v for v in self.column(name) if v is not None]
        return values[-1] if values else None


@dataclass
class Recording:
    """A recording's entities by path (paths without the leading slash)."""

    path: Path
    application_id: str
    recording_id: str
    entities: dict[str, EntityRows]

    def __contains__(self, path: str) -> bool:
        return path in self.entities

    def __getitem__(self, path: str) -> EntityRows:
        return self.entities[path]

    def get(self, path: str) -> EntityRows:
        """The entity, or an empty one when it was never logged."""
        return self.entities.get(path, EntityRows(path))

    def under(self, prefix: str) -> dict[str, EntityRows]:
        """Entities at or below ``prefix``."""
        return {p: e for p, e in self.entities.items()
                if p == prefix or p.startswith(prefix + "/")}

    @property
    def end_time(self) -> float | None:
        """The latest sim_time of any row (None when nothing temporal was logged)."""
        ends = [max(e.times) for e in self.entities.values() if e.times]
        return max(ends) if ends else None


def _seconds(value: Any) -> float:
    return value.total_seconds() if hasattr(value, "total_seconds") else float(value) * 1e-9


def read_recording(path: str | Path) -> Recording:
    """Every row of the file's recording store; a missing or unreadable file is a JoistbtError."""
    p = Path(path)
    if not p.is_file():
        raise JoistbtError(f"{p}: no such recording")
    try:
        from rerun.chunk import RrdReader
    except ImportError as exc:
        raise JoistbtError("reading a recording needs the rerun SDK: "
                           "pip install 'joistbt[viewer]'") from exc
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a killed run's file has no footer: it says so
            reader = RrdReader(p)
            stores = reader.recordings()
            if not stores:
                raise JoistbtError(f"{p}: expected a rerun recording (.rrd), found no "
                                   "recording in it")
            chunks = list(reader.stream(store=stores[0]))
    except JoistbtError:
        raise
    except Exception as exc:  # rerun's reader raises its own errors for non-rrd bytes
        raise JoistbtError(f"{p}: expected a rerun recording (.rrd), could not read it "
                           f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})"
                           ) from exc
    entities: dict[str, EntityRows] = {}
    for chunk in chunks:
        path_ = chunk.entity_path.lstrip("/")
        rows = entities.setdefault(path_, EntityRows(path_))
        batch = chunk.to_record_batch()
        names = [n for n in batch.schema.names if ":" in n]
        if chunk.is_static:
            for n in names:
                values = batch.column(n).to_pylist()
                if values:
                    rows.static[n] = values[-1]
            continue
        if SIM_TIME not in batch.schema.names:
            continue
        times = [_seconds(v) for v in batch.column(SIM_TIME).to_pylist()]
        ticks = (batch.column(TICK).to_pylist() if TICK in batch.schema.names
                 else [None] * len(times))
        walls = ([None if v is None else v * 1e-9 for v in
                  batch.column(LOG_TIME).cast("int64").to_pylist()]
                 if LOG_TIME in batch.schema.names else [None] * len(times))
        for n in names:
            rows._arrays.setdefault(n, []).append((rows.count, batch.column(n)))
        rows.times.extend(times)
        rows.ticks.extend(ticks)
        rows.log_times.extend(walls)
    store = stores[0]
    return Recording(p, store.application_id, store.recording_id, entities)
