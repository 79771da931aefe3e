"""One exit-code rule for every command (0 done, 1 failed, 2 bad input or usage), printed by
``joistbt --help``: an invalid file is 2 from every command that reads it, numbers out of
their range are refused in one line, and binary output refuses a terminal."""

from __future__ import annotations

import io
import sys
import time

import pytest
from hostile_harness import LIMIT_S, assert_refused

from joistbt.cli import EXIT_CODES, main

# A mission with a problem (an unknown behaviour), as each command reads it.
BAD = "tree:\n  sequence:\n    memory: true\n    children: [Stnd]\n"
INVALID_FILE = [
    ["validate", "bad.yaml"],
    ["dump", "bad.yaml"],
    ["convert", "bad.yaml", "bad.xml"],
    ["run", "bad.yaml"],
]


def test_the_rule_is_in_the_help(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert EXIT_CODES in out
    for line in ("  0      done:", "  1      a mission or a check failed:",
                 "  2      bad input or usage:", "  128+N  stopped by signal N"):
        assert line in out


@pytest.mark.parametrize("argv", INVALID_FILE, ids=lambda a: a[0])
def test_an_invalid_mission_is_bad_input_everywhere(hostile, tmp_path, argv):
    (tmp_path / "bad.yaml").write_text(BAD)
    o = hostile(*argv)
    line = assert_refused(o, 2, stream="out" if argv[0] == "validate" else "err")
    assert line == ("bad.yaml:4:16: at tree/sequence/Stnd: unknown behaviour 'Stnd'; did "
                    "you mean 'Stand'? (`joistbt behaviours` lists them)")


@pytest.mark.parametrize("argv", [["worlds", "w.yaml"], ["run", "walk.yaml", "--world",
                                                          "w.yaml", "--result", "r.json"]],
                         ids=lambda a: a[0])
def test_an_invalid_world_is_bad_input_too(hostile, tmp_path, argv):
    (tmp_path / "w.yaml").write_text("joists: 3\n")
    o = hostile(*argv)
    assert_refused(o, 2, "w.yaml:1:9: joists: expected a list")


NUMBERS = [
    (["run", "walk.yaml", "--time-limit", "-5"], "--time-limit"),
    (["sim-climb", "--seed", "-1"], "argument --seed"),
    (["sim-climb", "--approach", "0"], "argument --approach"),
    (["sim-climb", "--press", "nan"], "argument --press"),
    (["experiments", "--seed", "-3", "--list"], "argument --seed"),
    (["perceive", "--x", "inf"], "argument --x"),
    (["perceive", "--height", "2"], "argument --height"),
    (["bench", "perception", "--repeat", "0"], "argument --repeat"),
    (["bench", "sim", "--physics-hz", "0"], "argument --physics-hz"),
    (["bench", "bus", "--latency-ms", "-1"], "argument --latency-ms"),
    (["replay", "x.rrd", "--web-port", "70000"], "argument --web-port"),
    (["servos", "--port", "/dev/null", "--baud", "1"], "argument --baud"),
]


@pytest.mark.parametrize(("argv", "named"), NUMBERS, ids=[" ".join(a) for a, _ in NUMBERS])
def test_numbers_out_of_range_are_refused_in_one_line(hostile, argv, named):
    assert_refused(hostile(*argv), 2, named)


def test_a_seed_says_its_range(hostile):
    line = assert_refused(hostile("sim-climb", "--seed", "-1"), 2)
    assert line == ("joistbt sim-climb: error: argument --seed: expected a whole number from 0 "
                    "to 4294967295, found -1 (see joistbt sim-climb --help)")
    line = assert_refused(hostile("perceive", "--x", "inf"), 2)
    assert line == ("joistbt perceive: error: argument --x: expected a finite number >= -10 "
                    "and <= 10, found inf (see joistbt perceive --help)")


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_binary_dump_refuses_a_terminal(monkeypatch, capsys, tmp_path):
    monkeypatch.setattr(sys, "stdout", _Terminal())
    monkeypatch.chdir(tmp_path)
    start = time.perf_counter()
    assert main(["dump", "--format", "png"]) == 2
    assert time.perf_counter() - start < LIMIT_S
    assert capsys.readouterr().err == (
        "joistbt dump: error: --format png is binary and stdout is a terminal: give "
        "-o FILE.png (or redirect stdout to a file)\n")
    assert list(tmp_path.iterdir()) == []
