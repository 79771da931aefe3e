"""Hostile arguments: numbers the run cannot honour, `--set` values the detector cannot take,
names that are nothing, and the hardware commands' own options; each refused in one line
naming the argument, before anything starts or is written."""

from __future__ import annotations

import os

import pytest
from hostile_harness import assert_refused

from joistbt.errors import JoistbtError, Mark, SourceError
from joistbt.runtime.session import detector_config

RUN = ("run", "walk.yaml", "--result", "r.json", "--record", "rec")

RUN_NUMBERS = [
    ("--time-limit", "inf"), ("--time-limit", "nan"), ("--time-limit", "-inf"),
    ("--time-limit", "-5"), ("--time-limit", "0"), ("--time-limit", "1e9"),
    ("--seed", "-1"), ("--seed", "4294967296"), ("--seed", str(10**30)),
    ("--speed-scale", "0"), ("--speed-scale", "-1"), ("--speed-scale", "nan"),
    ("--speed-scale", "inf"), ("--speed-scale", "5"),
]


@pytest.mark.parametrize(("option", "value"), RUN_NUMBERS,
                         ids=[f"{o}={v}" for o, v in RUN_NUMBERS])
def test_run_refuses_numbers_it_cannot_honour(hostile, option, value):
    assert_refused(hostile(*RUN, f"{option}={value}"), 2, f"joistbt run: error: {option}")


NOT_NUMBERS = [("--time-limit", "soon"), ("--time-limit", ""), ("--seed", "1.5"),
               ("--seed", "abc"), ("--speed-scale", "fast"), ("--seed", "0x10")]


@pytest.mark.parametrize(("option", "value"), NOT_NUMBERS,
                         ids=[f"{o}={v}" for o, v in NOT_NUMBERS])
def test_run_refuses_words_for_numbers_in_one_line(hostile, option, value):
    line = assert_refused(hostile(*RUN, f"{option}={value}"), 2, f"argument {option}")
    assert line.startswith("joistbt run: error:") and "--help" in line


SETS = [("crop_forward", v) for v in ("nan", "inf", "-inf", "-2.0", "far", "1.0e+6", "0.05",
                                      "10", "true", "")] + \
       [("min_line_height", v) for v in ("nan", ".inf", "-1", "0.5", "far", "1e400")]


@pytest.mark.parametrize(("name", "value"), SETS, ids=[f"{n}={v}" for n, v in SETS])
def test_set_values_the_detector_cannot_take(hostile, name, value):
    line = assert_refused(hostile(*RUN, "--set", f"{name}={value}"), 2, name)
    assert "walk.yaml" in line or "--set" in line


@pytest.mark.parametrize("text", ["crop_forward", "=0.5", " =1", "nosuch=1", "crop_forwrd=1"])
def test_malformed_or_unknown_set(hostile, text):
    assert_refused(hostile(*RUN, "--set", text), 2, "--set")


@pytest.mark.parametrize(("args", "named"), [
    (["--backend", "pybulet"], "pybulet"),
    (["--backend", ""], "unknown backend"),
    (["--world", "paper-test-99"], "paper-test-99"),
    (["--world", "../../etc/passwd"], "../../etc/passwd"),
    (["--world", "nope.yaml"], "nope.yaml"),
    (["--world", "/dev/zero.yaml"], "/dev/zero.yaml"),
])
def test_names_that_are_nothing(hostile, args, named):
    assert_refused(hostile(*RUN, *args), 2, named)


@pytest.mark.parametrize("kind", ["missing", "folder", "fifo", "device"])
def test_a_mission_that_is_no_file(hostile, tmp_path, kind):
    name = {"missing": "gone.yaml", "folder": "m.yaml", "fifo": "p.yaml",
            "device": "/dev/zero"}[kind]
    if kind == "folder":
        (tmp_path / name).mkdir()
    elif kind == "fifo":
        os.mkfifo(tmp_path / name)
    o = hostile("run", name, "--result", "r.json")
    o.created = [c for c in o.created if c != name]
    assert_refused(o, 2, name)


@pytest.mark.parametrize(("value", "found"), [
    ("1.0e+6", "<= 9.0"), ("-2.0", ">= 0.1"), ("far", "the string 'far'"),
    ("true", "the boolean true"), ("0", ">= 0.1")])
def test_a_short_form_detector_parameter_is_refused_at_its_line(hostile, tmp_path, value,
                                                                found):
    (tmp_path / "short.yaml").write_text(
        f"name: s\nparameters:\n  crop_forward: {value}\ntree:\n  sequence:\n"
        "    memory: false\n    children: [UpdatePerception, WalkStraight]\n")
    o = hostile("run", "short.yaml", "--result", "r.json")
    o.created = [c for c in o.created if c != "short.yaml"]
    assert_refused(o, 2, "short.yaml:3:", "crop_forward", found)


HARDWARE = [
    (["pose", "stand", "--port", "/dev/ttyUSB97", "--speed-scale", "nan"], "--speed-scale"),
    (["pose", "stand", "--port", "/dev/ttyUSB97", "--speed-scale", "9"], "--speed-scale"),
    (["pose", "stand", "--port", "/dev/ttyUSB97", "--rate", "nan"], "--rate"),
    (["pose", "stand", "--port", "/dev/ttyUSB97", "--rate", "1000"], "--rate"),
    (["pose", "stand", "--port", "/dev/ttyUSB97", "--drill-hang", "-1"], "--drill-hang"),
    (["pose", "stand", "--port", "/dev/ttyUSB97"], "port /dev/ttyUSB97 does not exist"),
    (["pose", "stand", "--port", "/dev/null"], "port /dev/null cannot be opened"),
    (["pose", "lie", "--port", "/dev/null"], "argument pose"),
    (["servos", "--port", "/dev/ttyUSB97"], "port /dev/ttyUSB97"),
    (["servos", "--port", "/dev/null", "--baud", "fast"], "argument --baud"),
    (["calibrate", "--port", "/dev/ttyUSB97", "--watch", "nan"], "--watch"),
    (["calibrate", "--port", "/dev/ttyUSB97", "--watch", "-1"], "--watch"),
    (["virtual-bus", "--baud", "12345"], "--baud 12345"),
    (["virtual-bus", "--ids", "x"], "IDs 'x'"),
    (["virtual-bus", "--ids", "1-99999999"], "IDs '1-99999999'"),
    (["virtual-bus", "--missing", "1-18"], "no servo left"),
    (["virtual-bus", "--fault", "melt:3"], "fault 'melt:3'"),
    (["virtual-bus", "--start", "1:5000"], "--start '1:5000'"),
    (["virtual-bus", "--model", "3:x"], "--model '3:x'"),
    (["virtual-bus", "--close-after", "nan"], "--close-after"),
    (["virtual-bus", "--close-after", "-1"], "--close-after"),
    (["run", "walk.yaml", "--backend", "dynamixel", "--port", "/dev/ttyUSB97", "--result",
      "r.json"], "port /dev/ttyUSB97 does not exist"),
]


@pytest.mark.parametrize(("argv", "named"), HARDWARE, ids=[" ".join(a) for a, _ in HARDWARE])
def test_hardware_command_arguments(hostile, argv, named):
    assert_refused(hostile(*argv), 2, named)


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -2.0, "far", 1.0e6, True,
                                   None, [1.0]])
def test_the_run_checks_detector_values_itself(value):
    """Behind the loader's check, the run's own: located at the declaration, or naming --set."""
    mark = Mark("m.yaml", 7, 3)
    with pytest.raises(SourceError, match=r"m\.yaml:7:3: crop_forward: the run's joist "
                                          r"detector takes a number from 0\.1 to 9\.0 m"):
        detector_config({"crop_forward": value}, 0.25, marks={"crop_forward": mark})
    with pytest.raises(JoistbtError, match=r"^--set min_line_height: "):
        detector_config({"min_line_height": value}, 0.25, from_set=("min_line_height",))
    assert detector_config({"crop_forward": 3.0}, 0.25).forward == 3.0
