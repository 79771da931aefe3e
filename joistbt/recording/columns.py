"""Per-tick rows kept in memory and sent to rerun as columns (``send_columns``), one chunk per
entity per flush: about a tenth of the cost of one ``log`` call per row. Each row keeps the
wall-clock time it was added at on rerun's ``log_time`` timeline, as a row sent by ``log``
does."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from joistbt.recording.entities import LOG_TIME, SIM_TIME, TICK


@dataclass
class _Rows:
    kind: str  # transform, matrix, points, (coloured) strips, scalars, text, graph
    times: list[float] = field(default_factory=list)
    ticks: list[int] = field(default_factory=list)
    walls: list[float] = field(default_factory=list)  # s since the epoch
    values: list[Any] = field(default_factory=list)


class ColumnBuffer:
    """Rows by entity, appended every tick and sent together by ``flush``."""

    def __init__(self, stream: Any) -> None:
        import rerun as rr

        self.rr = rr
        self.stream = stream
        self._rows: dict[str, _Rows] = {}

    def add(self, path: str, kind: str, t: float, tick: int, value: Any) -> None:
        """One row of ``path``: a transform (translation, quaternion) or a "matrix" one
        (translation, 3x3), points (positions, colours), line strips (k, P, 3), two-point
        strips with colours ((k, 2, 3), (k, 3)), a scalar vector, a text, or graph nodes
        (ids, colours)."""
        rows = self._rows.get(path)
        if rows is None:
            rows = self._rows[path] = _Rows(kind)
        rows.times.append(t)
        rows.ticks.append(tick)
        rows.walls.append(time.time())
        rows.values.append(value)

    def flush(self) -> None:
        """Send every entity's rows as one chunk each, then forget them."""
        for path, rows in self._rows.items():
            if rows.times:
                self._send(path, rows)
                rows.times, rows.ticks, rows.walls, rows.values = [], [], [], []

    def _send(self, path: str, rows: _Rows) -> None:
        rr, v = self.rr, rows.values
        n = len(v)
        index = [rr.TimeColumn(SIM_TIME, duration=np.asarray(rows.times, dtype=float)),
                 rr.TimeColumn(TICK, sequence=np.asarray(rows.ticks, dtype=np.int64)),
                 rr.TimeColumn(LOG_TIME, timestamp=np.asarray(rows.walls, dtype=float))]
        if rows.kind == "transform":
            cols = rr.Transform3D.columns(translation=np.array([r[0] for r in v], dtype=float),
                                          quaternion=np.array([r[1] for r in v], dtype=float))
        elif rows.kind == "matrix":
            cols = rr.Transform3D.columns(translation=np.array([r[0] for r in v], dtype=float),
                                          mat3x3=np.array([r[1] for r in v], dtype=float))
        elif rows.kind == "points":
            lengths = [len(r[0]) for r in v]
            cols = rr.Points3D.columns(
                positions=np.concatenate([np.asarray(r[0], dtype=np.float32) for r in v]),
                colors=np.concatenate([np.asarray(r[1], dtype=np.uint8) for r in v])
            ).partition(lengths)
        elif rows.kind == "strips":
            lengths = [len(r) for r in v]
            strips: Any = [np.asarray(s, dtype=np.float32) for r in v for s in r]
            if strips and len({s.shape for s in strips}) == 1:
                strips = np.stack(strips)  # one (k, P, 3) array converts at numpy speed
            cols = rr.LineStrips3D.columns(strips=strips).partition(lengths)
        elif rows.kind == "coloured strips":
            lengths = [len(r[0]) for r in v]
            pts = [np.asarray(p, dtype=np.float32) for r in v for p in r[0]]
            cols = rr.LineStrips3D.columns(
                strips=np.stack(pts) if pts else np.empty((0, 2, 3), dtype=np.float32),
                colors=np.asarray([c for r in v for c in r[1]], dtype=np.uint8).reshape(-1, 3)
            ).partition(lengths)
        elif rows.kind == "scalars":
            lengths = [len(r) for r in v]
            cols = rr.Scalars.columns(scalars=np.concatenate([np.asarray(r, dtype=float)
                                                              for r in v])).partition(lengths)
        elif rows.kind == "text":
            cols = rr.TextDocument.columns(text=[r[0] for r in v],
                                           media_type=[r[1] for r in v])
        elif rows.kind == "graph":
            lengths = [len(r[0]) for r in v]
            cols = rr.GraphNodes.columns(
                node_ids=[i for r in v for i in r[0]],
                colors=np.concatenate([np.asarray(r[1], dtype=np.uint8) for r in v])
            ).partition(lengths)
        else:
            raise ValueError(f"unknown row kind {rows.kind!r} for {path} ({n} rows)")
        self.stream.send_columns(path, indexes=index, columns=cols)
