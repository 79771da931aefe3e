"""Hostile output paths: `--result` and `--record` where nothing can or may be written, all
refused at start in one line, with nothing made and nothing replaced; and the result file
itself: strict JSON, written whole or not at all."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest
from hostile_harness import assert_refused
from run_files import strict_json

from joistbt.record import write_json


def _prepare(tmp_path: Path, kind: str) -> str:
    """Make what the case needs in the run's folder; return the path to give."""
    if kind == "folder":
        (tmp_path / "out").mkdir()
        return "out"
    if kind == "fifo":
        os.mkfifo(tmp_path / "r.json")
        return "r.json"
    if kind == "under a file":
        (tmp_path / "notes.txt").write_text("mine\n")
        return "notes.txt/r.json"
    if kind == "the mission":
        return "walk.yaml"
    return {"a device": "/dev/full", "read-only": "/proc/joistbt-result.json",
            "sysfs": "/sys/joistbt/r.json"}[kind]


RESULT_CASES = {"folder": "is a folder", "fifo": "is not a regular file",
                "under a file": "is not a folder", "the mission": "is an input of the run",
                "a device": "is not a regular file", "read-only": "cannot write in /proc",
                "sysfs": "cannot write in /sys"}


@pytest.mark.parametrize("kind", list(RESULT_CASES))
def test_result_paths_that_cannot_be_written(hostile, tmp_path, kind):
    path = _prepare(tmp_path, kind)
    before = {p.name: p.stat().st_mtime_ns for p in tmp_path.iterdir()}
    o = hostile("run", "walk.yaml", "--result", path)
    assert_refused(o, 2, f"--result {path}", RESULT_CASES[kind])
    assert {p.name: p.stat().st_mtime_ns for p in tmp_path.iterdir()} == before


RECORD_CASES = {"an existing file": "is an existing file", "a full folder": "is not empty",
                "read-only": "cannot write in /proc", "a device": "--force to replace it"}


@pytest.mark.parametrize("kind", list(RECORD_CASES))
def test_record_paths_refused_without_force(hostile, tmp_path, kind):
    if kind == "an existing file":
        (tmp_path / "rec").write_text("precious\n")
        path = "rec"
    elif kind == "a full folder":
        (tmp_path / "rec").mkdir()
        (tmp_path / "rec" / "ticks.jsonl").write_text("{}\n")
        path = "rec"
    else:
        path = "/proc/joistbt-record" if kind == "read-only" else "/dev/null"
    o = hostile("run", "walk.yaml", "--record", path, "--result", "r.json")
    assert_refused(o, 2, f"--record {path}", RECORD_CASES[kind])
    if kind == "an existing file":
        assert (tmp_path / "rec").read_text() == "precious\n"


@pytest.mark.parametrize("bad", [["--world", "paper-test-99"], ["--set", "crop_forward=nan"],
                                 ["--time-limit=nan"]])
def test_force_replaces_nothing_when_the_input_is_bad(hostile, tmp_path, bad):
    (tmp_path / "rec").write_text("precious\n")
    o = hostile("run", "walk.yaml", "--record", "rec", "--force", "--result", "r.json", *bad)
    assert_refused(o, 2)
    assert (tmp_path / "rec").read_text() == "precious\n"


def test_force_refuses_a_device_it_would_replace(hostile):
    assert_refused(hostile("run", "walk.yaml", "--record", "/dev/null", "--force"), 2,
                   "--record /dev/null", "not a regular file or folder")


def test_the_result_is_strict_json_even_from_nan_and_numpy(tmp_path):
    data = {"a": math.nan, "b": [math.inf, -math.inf, 1.5], "c": {"d": np.float64("nan")},
            "e": np.float32(2.5), "f": (1, math.nan), "g": "nan"}
    write_json(tmp_path / "r.json", data)
    assert strict_json((tmp_path / "r.json").read_text()) == {
        "a": None, "b": [None, None, 1.5], "c": {"d": None}, "e": 2.5, "f": [1, None],
        "g": "nan"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.json"]  # no temporary left


def test_a_failed_result_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    (tmp_path / "r.json").write_text('{"old": 1}\n')
    with pytest.raises(TypeError):
        write_json(tmp_path / "r.json", {"bad": object()})  # fails while encoding
    with pytest.raises(OSError):
        write_json(Path("/proc/joistbt/r.json"), {"a": 1})  # fails while creating
    (tmp_path / "d.json").mkdir()
    with pytest.raises(OSError):
        write_json(tmp_path / "d.json", {"a": 1})  # fails at the rename
    assert (tmp_path / "r.json").read_text() == '{"old": 1}\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.json", "r.json"]
