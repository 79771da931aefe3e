"""The recorder's columns (``joistbt.recording.columns``), built as Arrow arrays without
rerun's archetype helpers, hold what rerun itself makes of the same rows logged one by one:
the same components with the same arrays, row by row; and what it sends reads back."""

from __future__ import annotations

from functools import partial

import numpy as np
import pyarrow as pa
import pytest
import rerun as rr

from joistbt.locomotion import load_robot
from joistbt.recording import read_recording
from joistbt.recording.columns import KINDS, ColumnBuffer, _nanos, rgba32
from joistbt.recording.entities import APP_ID, LOG_TIME, SIM_TIME
from joistbt.recording.scene import leg_strips

RNG = np.random.default_rng(7)
ROBOT = load_robot()


def _rgb(k: int) -> np.ndarray:
    return RNG.integers(0, 256, size=(k, 3), dtype=np.uint8)


def _rows(kind: str) -> list[tuple[object, object]]:
    """(value as the recorder adds it, the archetype rerun's ``log`` would get for it)."""
    out: list[tuple[object, object]] = []
    for k in (3, 0, 1, 5):
        tr, quat = RNG.normal(size=3), RNG.normal(size=4)
        mat = RNG.normal(size=(3, 3))
        pts, rgb = RNG.normal(size=(k, 3)).astype(np.float32), _rgb(k)
        strips = RNG.normal(size=(k, 4, 3))
        two = RNG.normal(size=(k, 2, 3))
        flat = RNG.normal(size=(k, 2, 2))
        radii = RNG.uniform(0.5, 2.0, size=k)
        q, offset = RNG.uniform(-1.0, 1.0, size=18), np.array([0.0, 0.0, 0.1])
        depth = RNG.integers(0, 65535, size=(6, 8), dtype=np.uint16)
        grey = RNG.integers(0, 255, size=(5, 7), dtype=np.uint8)
        text = "| key | value |\n" * k
        value, logged = {
            "transform": ((tuple(tr), tuple(quat)),
                          rr.Transform3D(translation=tr, quaternion=quat)),
            "matrix": ((tr, mat), rr.Transform3D(translation=tr, mat3x3=mat)),
            "points": ((pts, rgb), rr.Points3D(pts, colors=rgb)),
            "strips": ([s.tolist() for s in strips], rr.LineStrips3D(strips)),
            "legs": ((q, offset), rr.LineStrips3D(leg_strips(ROBOT, q) + offset)),
            "coloured strips": ((two.tolist(), [tuple(c) for c in rgb]),
                                rr.LineStrips3D(two, colors=rgb)),
            "path": ((pts, tuple(rgb[0]) if k else (1, 2, 3), 0.003),
                     rr.LineStrips3D([pts], colors=[tuple(rgb[0]) if k else (1, 2, 3)],
                                     radii=[0.003])),
            "strips2d": ((flat, [tuple(c) for c in rgb], list(radii)),
                         rr.LineStrips2D(flat, colors=rgb, radii=radii)),
            "scalars": (list(tr[: k % 3 + 1]), rr.Scalars(tr[: k % 3 + 1])),
            "text": ((text, "text/markdown"), rr.TextDocument(text, media_type="text/markdown")),
            "graph": (([f"n{i}" for i in range(k)], rgb),
                      rr.GraphNodes([f"n{i}" for i in range(k)], colors=rgb)),
            "depth": ((depth, 1000.0), rr.DepthImage(depth, meter=1000.0)),
            "image": (grey, rr.Image(grey, color_model="L")),
        }[kind]
        out.append((value, logged))
    return out


def _logged_columns(archetypes: list[object]) -> dict[str, pa.Array]:
    """Component -> a column of each row's batch, as logging row by row puts them."""
    batches: dict[str, list[pa.Array]] = {}
    for a in archetypes:
        for b in a.as_component_batches():  # type: ignore[attr-defined]
            batches.setdefault(b.component_descriptor().component, []).append(b.as_arrow_array())
    return {name: pa.ListArray.from_arrays(
        pa.array(np.cumsum([0] + [len(x) for x in arrays], dtype=np.int32)),
        pa.concat_arrays(arrays)) for name, arrays in batches.items()}


@pytest.mark.parametrize("kind", KINDS)
def test_each_kind_holds_what_logging_row_by_row_holds(kind):
    buffer = ColumnBuffer(stream=None, legs=partial(leg_strips, ROBOT))
    rows = _rows(kind)
    columns = buffer.columns(kind, [v for v, _ in rows])
    ours = {c.component_descriptor().component: c.as_arrow_array() for c in columns}
    theirs = _logged_columns([a for _, a in rows])
    assert set(ours) <= set(theirs), kind
    for name, array in ours.items():
        assert array.type == theirs[name].type, name
        assert array.to_pylist() == theirs[name].to_pylist(), name  # row by row


def test_time_columns_and_colours_are_rerun_s():
    t = np.array([0.0, 0.04, 1.5, 97.96])
    assert pa.array(_nanos(t), type=pa.duration("ns")).equals(
        rr.TimeColumn(SIM_TIME, duration=t).as_arrow_array())
    assert pa.array(_nanos(t + 1.7e9), type=pa.timestamp("ns")).equals(
        rr.TimeColumn(LOG_TIME, timestamp=t + 1.7e9).as_arrow_array())
    rgb = _rgb(4)
    assert rgba32(rgb).tolist() == rr.components.ColorBatch(rgb).as_arrow_array().to_pylist()


def test_sent_rows_read_back(tmp_path):
    path = tmp_path / "columns.rrd"
    stream = rr.RecordingStream(APP_ID)
    stream.save(str(path))
    buffer = ColumnBuffer(stream, legs=partial(leg_strips, ROBOT))
    for kind in KINDS:
        for i, (value, _) in enumerate(_rows(kind)):
            buffer.add(f"k/{kind.replace(' ', '_')}", kind, 0.04 * (i + 1), i + 1, value)
    assert buffer.pending() == 4 * len(KINDS)
    buffer.flush()
    assert buffer.pending() == 0
    stream.flush()
    stream.disconnect()
    rec = read_recording(path)
    for kind in KINDS:
        rows = rec.get(f"k/{kind.replace(' ', '_')}")
        assert rows.ticks == [1, 2, 3, 4], kind
        assert rows.times == pytest.approx([0.04, 0.08, 0.12, 0.16]), kind
        assert None not in rows.log_times, kind


def test_strips_of_different_lengths_are_kept_apart():
    buffer = ColumnBuffer(stream=None)
    rows = [[RNG.normal(size=(2, 3)).tolist(), RNG.normal(size=(5, 3)).tolist()], [],
            [RNG.normal(size=(3, 3))]]
    (column,) = buffer.columns("strips", rows)
    theirs = _logged_columns([rr.LineStrips3D(r) for r in rows])["LineStrips3D:strips"]
    assert column.as_arrow_array().to_pylist() == theirs.to_pylist()
