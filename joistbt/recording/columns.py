"""Rows kept in memory and sent to rerun as columns (``send_columns``), one chunk per entity
per flush. The columns are built here as Arrow arrays of the types rerun's archetypes use:
rerun's own ``Archetype.columns`` helpers cost about a millisecond a call whatever the number
of rows. Each row keeps the wall-clock time it was added at on rerun's ``log_time`` timeline,
as a row sent by ``log`` does; the rows of one tick (or one frame) share the time of its first,
and so the entities of a flush mostly share their time columns.

``tests/records/test_recording_columns.py`` checks every kind against the arrays rerun's own
helpers build from the same values.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from joistbt.recording.entities import LOG_TIME, SIM_TIME, TICK

# a row's value, by kind:
#   transform        (translation (3,), quaternion xyzw (4,))
#   matrix           (translation (3,), rotation (3, 3))
#   points           (positions (k, 3), colours (k, 3) uint8)
#   strips           line strips: a (k, P, 3) array or a list of (P, 3)
#   legs             (joint angles (18,), offset (3,)): strips from ``ColumnBuffer.legs``
#   coloured strips  (two-point strips (k, 2, 3), colours (k, 3))
#   path             (points (P, 3), colour, radius): one strip
#   strips2d         (strips (k, 2, 2), colours (k, 3), radii (k,))
#   scalars          a vector
#   text             (text, media type), or (make, snapshot, media type): make(snapshot) at
#                    the flush, row after row in their order
#   graph            (node ids, colours (k, 3))
#   depth            (image (h, w) uint16, meter)
#   image            image (h, w) uint8, one channel (colour model L)
KINDS = ("transform", "matrix", "points", "strips", "legs", "coloured strips", "path",
         "strips2d", "scalars", "text", "graph", "depth", "image")


@dataclass
class _Rows:
    kind: str
    rows: list[tuple[float, int, float, Any]] = field(default_factory=list)  # t, tick, wall, value


class _Column:
    """One component's rows (an Arrow list array: a batch per row) as rerun's
    ComponentColumn hands them to ``send_columns``."""

    __slots__ = ("array", "descriptor")

    def __init__(self, descriptor: Any, array: Any) -> None:
        self.descriptor, self.array = descriptor, array

    def component_descriptor(self) -> Any:
        return self.descriptor

    def as_arrow_array(self) -> Any:
        return self.array


class _Times:
    """An Arrow array of one timeline as rerun's TimeColumnLike."""

    __slots__ = ("array", "name")

    def __init__(self, name: str, array: Any) -> None:
        self.name, self.array = name, array

    def timeline_name(self) -> str:
        return self.name

    def as_arrow_array(self) -> Any:
        return self.array


def _nanos(seconds: Sequence[float]) -> np.ndarray:
    """Seconds as int64 nanoseconds, rounded as rerun's ``TimeColumn`` rounds them."""
    return np.round(np.asarray(seconds, dtype=np.float64) * 1e9).astype(np.int64)


def _offsets(lengths: Sequence[int] | np.ndarray) -> np.ndarray:
    out = np.empty(len(lengths) + 1, dtype=np.int32)
    out[0] = 0
    np.cumsum(np.asarray(lengths, dtype=np.int32), out=out[1:])
    return out


def rgba32(rgb: Any) -> np.ndarray:
    """(k, 3) or (k, 4) colours as rerun's packed 0xRRGGBBAA (opaque when no alpha)."""
    c = np.asarray(rgb, dtype=np.uint8).reshape(len(rgb), -1).astype(np.uint32)
    alpha = c[:, 3] if c.shape[1] == 4 else np.uint32(255)
    return (c[:, 0] << 24) | (c[:, 1] << 16) | (c[:, 2] << 8) | alpha


class ColumnBuffer:
    """Rows by entity, appended every tick or frame and sent together by ``flush``; ``legs``
    turns (N, 18) joint angles into (N, 6, 4, 3) leg polylines (needed for "legs" rows)."""

    def __init__(self, stream: Any,
                 legs: Callable[[np.ndarray], np.ndarray] | None = None) -> None:
        import pyarrow as pa  # type: ignore[import-untyped]  # rerun's own dependency
        import rerun as rr

        self.rr, self.pa = rr, pa
        self.stream = stream
        self.legs = legs
        self._rows: dict[str, _Rows] = {}
        self._made: tuple[float, int, float] = (math.nan, -1, 0.0)  # last rows: t, tick, wall
        f32 = pa.field("item", pa.float32(), nullable=False)
        self._fixed = {n: pa.list_(f32, n) for n in (2, 3, 4, 9)}
        self._strip = {n: pa.list_(pa.field("item", self._fixed[n], nullable=False))
                       for n in (2, 3)}
        self._blob = pa.list_(pa.field("item", pa.uint8(), nullable=False))
        self._formats: dict[tuple[str, int, int], Any] = {}
        self._duration, self._timestamp = pa.duration("ns"), pa.timestamp("ns")
        self._sequence = pa.int64()
        self._last: dict[str, tuple[Any, Any]] = {}  # a graph's last ids and colours, as Arrow
        self._units: dict[int, Any] = {}  # offsets of n one-item rows, as Arrow
        self._send_kind: dict[str, Callable[[list[Any]], list[Any]]] = {
            "transform": self._transform, "matrix": self._matrix, "points": self._points,
            "strips": self._strips3d, "legs": self._legs, "coloured strips": self._coloured,
            "path": self._path, "strips2d": self._strips2d, "scalars": self._scalars,
            "text": self._text, "graph": self._graph, "depth": self._depth,
            "image": self._image}

    def add(self, path: str, kind: str, t: float, tick: int, value: Any) -> None:
        """One row of ``path`` at sim time ``t`` and tick ``tick`` (see KINDS for values)."""
        rows = self._rows.get(path)
        if rows is None:
            if kind not in self._send_kind:
                raise ValueError(f"unknown row kind {kind!r} for {path}")
            rows = self._rows[path] = _Rows(kind)
        if t != self._made[0] or tick != self._made[1]:  # a tick's (or frame's) rows share
            self._made = (t, tick, time.time())        # one wall time, and so their index
        rows.rows.append((*self._made, value))

    def pending(self) -> int:
        """Rows added since the last flush."""
        return sum(len(r.rows) for r in self._rows.values())

    def flush(self) -> None:
        """Send every entity's rows as one chunk each, then forget them."""
        indexes: dict[tuple[Any, ...], list[_Times]] = {}  # entities on the same rows share
        for path, rows in self._rows.items():
            if rows.rows:
                times, ticks, walls, values = zip(*rows.rows, strict=True)
                rows.rows = []
                key = (times, ticks, walls)
                index = indexes.get(key)
                if index is None:
                    index = indexes[key] = self.index(times, ticks, walls)
                self.send(path, rows.kind, index, list(values))

    def index(self, times: Sequence[float], ticks: Sequence[int],
              walls: Sequence[float]) -> list[_Times]:
        """The three timelines of a chunk's rows."""
        return [_Times(SIM_TIME, self._int64(_nanos(times), self._duration)),
                _Times(TICK, self._int64(np.asarray(ticks, dtype=np.int64), self._sequence)),
                _Times(LOG_TIME, self._int64(_nanos(walls), self._timestamp))]

    def send(self, path: str, kind: str, index: list[_Times], values: list[Any]) -> None:
        """One chunk of ``values`` (all of ``kind``) on the timelines ``index``."""
        self.stream.send_columns(path, indexes=index, columns=self.columns(kind, values))

    def columns(self, kind: str, values: list[Any]) -> list[Any]:
        """The component columns of rows ``values`` of ``kind``, as ``send_columns`` takes
        them (each with ``component_descriptor()`` and ``as_arrow_array()``)."""
        return self._send_kind[kind](values)

    def _int64(self, values: np.ndarray, type_: Any) -> Any:
        """int64 values as an Arrow array of ``type_`` (a tenth of ``pa.array(..., type=)``'s
        cost for durations and timestamps)."""
        return self.pa.Array.from_buffers(type_, len(values), [None, self.pa.py_buffer(values)])

    # -- columns by kind: each a few array calls, whatever the rows ---------------------------
    def _cuts(self, lengths: Any) -> Any:
        """Arrow int32 offsets of rows of ``lengths`` items (an int: that many one-item rows)."""
        if isinstance(lengths, int):
            cuts = self._units.get(lengths)
            if cuts is None:
                cuts = self._units[lengths] = self.pa.array(
                    np.arange(lengths + 1, dtype=np.int32))
            return cuts
        return self.pa.array(_offsets(lengths))

    def _column(self, descriptor: Any, array: Any, cuts: Any) -> _Column:
        """A component column: ``array`` cut into rows at ``cuts`` (see ``_cuts``)."""
        return _Column(descriptor, self.pa.ListArray.from_arrays(cuts, array))

    def _vec(self, values: Any, n: int) -> Any:
        """(k, n) floats as Arrow fixed-size lists of n float32."""
        flat = np.asarray(values, dtype=np.float32).reshape(-1)
        return self.pa.FixedSizeListArray.from_arrays(self.pa.array(flat), type=self._fixed[n])

    def _strip_array(self, strips: list[np.ndarray] | np.ndarray, n: int = 3) -> Any:
        """Line strips (each (P, n), or a (k, P, n) array of them) as one Arrow list of points
        per strip."""
        if isinstance(strips, np.ndarray):
            k, p = strips.shape[:2]
            offsets = np.arange(0, k * p + 1, p, dtype=np.int32)
            pts = strips
        else:
            offsets = _offsets([len(s) for s in strips])
            pts = np.concatenate(strips) if strips else np.empty((0, n), dtype=np.float32)
        return self.pa.ListArray.from_arrays(self.pa.array(offsets), self._vec(pts, n),
                                             type=self._strip[n])

    def _strips_of(self, strips: list[Any], n: int = 3) -> Any:
        """Strips given as nested lists or arrays: one array call when they are all alike."""
        if strips:
            try:
                same = np.asarray(strips, dtype=np.float32)
            except ValueError:  # ragged: strips of different lengths
                same = None
            if same is not None and same.ndim == 3:
                return self._strip_array(same, n)
        return self._strip_array([np.asarray(x, dtype=np.float32).reshape(-1, n)
                                  for x in strips], n)

    def _colours(self, rgb: Any) -> Any:
        return self.pa.array(rgba32(rgb) if len(rgb) else np.empty(0, dtype=np.uint32))

    def _transform(self, v: list[Any]) -> list[Any]:
        T, cuts = self.rr.Transform3D, self._cuts(len(v))
        return [self._column(T.descriptor_translation(), self._vec([r[0] for r in v], 3), cuts),
                self._column(T.descriptor_quaternion(), self._vec([r[1] for r in v], 4), cuts)]

    def _matrix(self, v: list[Any]) -> list[Any]:
        T, cuts = self.rr.Transform3D, self._cuts(len(v))
        mats = np.asarray([r[1] for r in v], dtype=np.float32).transpose(0, 2, 1)  # columns
        return [self._column(T.descriptor_translation(), self._vec([r[0] for r in v], 3), cuts),
                self._column(T.descriptor_mat3x3(), self._vec(mats, 9), cuts)]

    def _points(self, v: list[Any]) -> list[Any]:
        P = self.rr.Points3D
        cuts = self._cuts([len(r[0]) for r in v])
        pos = np.concatenate([np.asarray(r[0], dtype=np.float32).reshape(-1, 3) for r in v])
        rgb = np.concatenate([np.asarray(r[1], dtype=np.uint8).reshape(-1, 3) for r in v])
        return [self._column(P.descriptor_positions(), self._vec(pos, 3), cuts),
                self._column(P.descriptor_colors(), self._colours(rgb), cuts)]

    def _strips3d(self, v: list[Any]) -> list[Any]:
        strips = [x for r in v for x in r]
        return [self._column(self.rr.LineStrips3D.descriptor_strips(),
                             self._strips_of(strips), self._cuts([len(r) for r in v]))]

    def _legs(self, v: list[Any]) -> list[Any]:
        if self.legs is None:
            raise ValueError("legs rows need ColumnBuffer(legs=...)")
        q = np.asarray([r[0] for r in v], dtype=float)
        strips = self.legs(q) + np.asarray([r[1] for r in v], dtype=float)[:, None, None, :]
        n, k = strips.shape[:2]
        return [self._column(self.rr.LineStrips3D.descriptor_strips(),
                             self._strip_array(strips.reshape(n * k, *strips.shape[2:])),
                             self.pa.array(np.arange(0, n * k + 1, k, dtype=np.int32)))]

    def _coloured(self, v: list[Any]) -> list[Any]:
        L = self.rr.LineStrips3D
        cuts = self._cuts([len(r[0]) for r in v])
        rgb = [c for r in v for c in r[1]]
        return [self._column(L.descriptor_strips(), self._strips_of([x for r in v for x in r[0]]),
                             cuts),
                self._column(L.descriptor_colors(), self._colours(rgb), cuts)]

    def _path(self, v: list[Any]) -> list[Any]:
        L, pa, cuts = self.rr.LineStrips3D, self.pa, self._cuts(len(v))
        strips = [np.asarray(r[0], dtype=np.float32) for r in v]
        return [self._column(L.descriptor_strips(), self._strip_array(strips), cuts),
                self._column(L.descriptor_colors(), self._colours([r[1] for r in v]), cuts),
                self._column(L.descriptor_radii(),
                             pa.array(np.asarray([r[2] for r in v], dtype=np.float32)), cuts)]

    def _strips2d(self, v: list[Any]) -> list[Any]:
        L, pa = self.rr.LineStrips2D, self.pa
        cuts = self._cuts([len(r[0]) for r in v])
        strips = [x for r in v for x in r[0]]
        rgb = [c for r in v for c in r[1]]
        radii = np.asarray([x for r in v for x in r[2]], dtype=np.float32)
        return [self._column(L.descriptor_strips(), self._strips_of(strips, 2), cuts),
                self._column(L.descriptor_colors(), self._colours(rgb), cuts),
                self._column(L.descriptor_radii(), pa.array(radii), cuts)]

    def _scalars(self, v: list[Any]) -> list[Any]:
        lengths = [len(r) for r in v]
        values = np.concatenate(v, dtype=np.float64) if v else np.empty(0)
        return [self._column(self.rr.Scalars.descriptor_scalars(), self.pa.array(values),
                             self._cuts(lengths))]

    def _text(self, v: list[Any]) -> list[Any]:
        D, pa, cuts = self.rr.TextDocument, self.pa, self._cuts(len(v))
        texts = [r[0] if len(r) == 2 else r[0](r[1]) for r in v]  # made now, in row order
        return [self._column(D.descriptor_text(), pa.array(texts, type=pa.utf8()), cuts),
                self._column(D.descriptor_media_type(),
                             pa.array([r[-1] for r in v], type=pa.utf8()), cuts)]

    def _graph(self, v: list[Any]) -> list[Any]:
        G, pa = self.rr.GraphNodes, self.pa
        cuts = self._cuts([len(r[0]) for r in v])
        ids = pa.concat_arrays([self._same("ids", r[0], self._utf8) for r in v])
        rgb = pa.concat_arrays([self._same("rgb", r[1], self._colours) for r in v])
        return [self._column(G.descriptor_node_ids(), ids, cuts),
                self._column(G.descriptor_colors(), rgb, cuts)]

    def _utf8(self, texts: list[str]) -> Any:
        return self.pa.array(texts, type=self.pa.utf8())

    def _same(self, slot: str, value: Any, convert: Callable[[Any], Any]) -> Any:
        """``convert(value)``, kept while rows hand over the very same object (a tree's ids,
        its colours until a status changes); the rows must not change it in place."""
        last = self._last.get(slot)
        if last is None or last[0] is not value:
            last = self._last[slot] = (value, convert(value))
        return last[1]

    def _blobs(self, images: list[np.ndarray]) -> Any:
        data = [np.ascontiguousarray(im).reshape(-1).view(np.uint8) for im in images]
        return self.pa.ListArray.from_arrays(self.pa.array(_offsets([len(d) for d in data])),
                                             self.pa.array(np.concatenate(data)),
                                             type=self._blob)

    def _format(self, kind: str, shape: tuple[int, ...]) -> Any:
        """One row's image format, as rerun's own ImageFormat converts it (kept per size)."""
        key = (kind, int(shape[0]), int(shape[1]))
        fmt = self._formats.get(key)
        if fmt is None:
            rr = self.rr
            image = (rr.DepthImage(np.zeros(shape, dtype=np.uint16), meter=1000.0)
                     if kind == "depth" else
                     rr.Image(np.zeros(shape, dtype=np.uint8), color_model="L"))
            fmt = self._formats[key] = next(
                b.as_arrow_array() for b in image.as_component_batches()
                if b.component_descriptor().component.endswith(":format"))
        return fmt

    def _formats_of(self, kind: str, images: list[np.ndarray]) -> Any:
        return self.pa.concat_arrays([self._format(kind, im.shape) for im in images])

    def _depth(self, v: list[Any]) -> list[Any]:
        D, pa, cuts = self.rr.DepthImage, self.pa, self._cuts(len(v))
        images = [r[0] for r in v]
        return [self._column(D.descriptor_buffer(), self._blobs(images), cuts),
                self._column(D.descriptor_format(), self._formats_of("depth", images), cuts),
                self._column(D.descriptor_meter(),
                             pa.array(np.asarray([r[1] for r in v], dtype=np.float32)), cuts)]

    def _image(self, v: list[Any]) -> list[Any]:
        Im, cuts = self.rr.Image, self._cuts(len(v))
        return [self._column(Im.descriptor_buffer(), self._blobs(v), cuts),
                self._column(Im.descriptor_format(), self._formats_of("image", v), cuts)]
