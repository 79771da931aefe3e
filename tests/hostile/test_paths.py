"""Hostile output paths: `--result` and `--record` where nothing can or may be written, all
refused at start in one line, with nothing made and nothing replaced; and the result file
itself: strict JSON, written whole or not at all."""

from __future__ import annotations

import math
import os
import stat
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


# -- the other commands' outputs ---------------------------------------------------------
def _still_a_device(path: str) -> bool:
    return stat.S_ISCHR(os.stat(path).st_mode)


@pytest.mark.parametrize("argv", [["dump", "walk.yaml"], ["dump", "walk.yaml", "-f", "png"],
                                  ["schema"], ["behaviours"]], ids=lambda a: " ".join(a))
def test_a_full_device_is_refused_and_stays_a_device(hostile, argv):
    """Written in place, never renamed over: /dev/full stays a device (a rename would put a
    regular file in its place, which root may do)."""
    o = hostile(*argv, "-o", "/dev/full")
    assert_refused(o, 2, "-o /dev/full: cannot write there (No space left on device)")
    assert _still_a_device("/dev/full")


@pytest.mark.parametrize("argv", [["dump", "walk.yaml"], ["schema"], ["behaviours"]],
                         ids=lambda a: a[0])
def test_dev_null_takes_the_output_and_stays_a_device(hostile, argv):
    o = hostile(*argv, "-o", "/dev/null")
    assert (o.code, o.err, o.created) == (0, "", [])
    assert _still_a_device("/dev/null")


def test_a_pipe_nobody_reads_is_refused_not_waited_on(hostile, tmp_path):
    os.mkfifo(tmp_path / "p")
    o = hostile("schema", "-o", "p")
    assert_refused(o, 2, "-o p: cannot write there (a named pipe that nobody reads)")
    assert stat.S_ISFIFO(os.stat(tmp_path / "p").st_mode)


def test_a_link_is_written_through(hostile, tmp_path):
    (tmp_path / "real.txt").write_text("old\n")
    (tmp_path / "link.txt").symlink_to("real.txt")
    assert hostile("schema", "-o", "link.txt").code == 0
    assert (tmp_path / "link.txt").is_symlink()
    assert (tmp_path / "real.txt").read_text().startswith("{")


@pytest.mark.parametrize("argv", [["convert", "walk.yaml", "walk.yaml"],
                                  ["convert", "walk.yaml", "./sub/../walk.yaml"],
                                  ["dump", "walk.yaml", "-f", "yaml", "-o", "walk.yaml"],
                                  ["dump", "inc.yaml", "-f", "yaml", "-o", "lib.yaml"]],
                         ids=lambda a: " ".join(a))
def test_an_output_that_is_an_input_is_refused(hostile, tmp_path, argv):
    (tmp_path / "sub").mkdir()
    (tmp_path / "lib.yaml").write_text("subtrees:\n  s: UpdatePerception\n")
    (tmp_path / "inc.yaml").write_text("include: [lib.yaml]\ntree: {subtree: s}\n")
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    option = "OUT" if argv[0] == "convert" else "-o"
    assert_refused(hostile(*argv), 2, f"{option} {argv[-1]}: is an input (the mission or "
                                      "one of its includes)")
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()} == before


OTHER_OUTPUTS = [
    (["convert", "walk.yaml", "/proc/joistbt.xml"], "OUT /proc/joistbt.xml: cannot write in "
                                                    "/proc"),
    (["convert", "walk.yaml", "out.yaml/"], "OUT out.yaml/: names a folder"),
    (["schema", "-o", "new/"], "-o new/: names a folder"),
    (["dump", "walk.yaml", "-o", "/proc/joistbt.txt"], "-o /proc/joistbt.txt: cannot write"),
    (["dump", "walk.yaml", "-o", "."], "-o .: is a folder"),
    (["dump", "walk.yaml", "-o", "walk.yaml/x.txt"], "walk.yaml is not a folder"),
    (["schema", "-o", "/sys/joistbt.json"], "-o /sys/joistbt.json: cannot write in /sys"),
    (["perceive", "--out", "walk.yaml"], "--out walk.yaml: is an existing file"),
    (["perceive", "--out", "/proc/joistbt"], "--out /proc/joistbt: cannot write in /proc"),
    (["perceive", "--cloud", "/dev/zero"], "--cloud /dev/zero: is not a regular file"),
    (["perceive", "--cloud", "walk.yaml"], "--cloud walk.yaml: not a .npy/.npz file"),
    (["plot-climb", "-o", "."], "-o .: is a folder"),
    (["plot-climb", "-o", "climb"], "-o climb: expected a .png file name"),
    (["plot-climb", "-o", "/proc/climb.png"], "-o /proc/climb.png: cannot write in /proc"),
    (["plot-climb", "--width", "1e300"], "--width: expected a positive number in m, at most 1"),
    (["plot-climb", "--height", "nan"], "--height: expected a positive number in m"),
    (["plot-climb", "--distance", "-1"], "--distance: expected a positive number in m"),
    (["sim-climb", "--gif", "/proc/climb.gif"], "--gif /proc/climb.gif: cannot write in /proc"),
    (["sim-climb", "--gif", "walk.yaml/c.gif"], "walk.yaml is not a folder"),
    (["sim-climb", "--gif", "climb.png"], "--gif: expected a .gif or .mp4 file name"),
    (["experiments", "detectors", "--out", "walk.yaml"], "--out walk.yaml: is an existing file"),
    (["experiments", "detectors", "--out", "/proc/x"], "--out /proc/x: cannot write in /proc"),
    (["convert", "walk.yaml", "/dev/full"], "/dev/full: expected a .yaml, .yml or .xml file"),
]


@pytest.mark.parametrize(("argv", "named"), OTHER_OUTPUTS,
                         ids=[" ".join(a) for a, _ in OTHER_OUTPUTS])
def test_every_command_checks_its_outputs_before_the_work(hostile, argv, named):
    assert_refused(hostile(*argv), 2, named)


def test_a_recording_file_that_is_a_pipe_is_refused_even_with_force(hostile, tmp_path):
    os.mkfifo(tmp_path / "p.rrd")
    assert_refused(hostile("run", "walk.yaml", "--record", "p.rrd", "--force"), 2,
                   "--record p.rrd: is not a regular file")
    assert stat.S_ISFIFO(os.stat(tmp_path / "p.rrd").st_mode)
