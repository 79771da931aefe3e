"""``joistbt bench mission``'s summary: goals judged on each world's median, worst run shown."""

from __future__ import annotations

import pytest

from joistbt.benchmarks.mission import Run, summarise, summary_lines
from joistbt.cli import main


def _run(label: str, wall: float, sim: float = 40.0, outcome: str = "climbed") -> Run:
    return Run(label=label, outcome=outcome, status="SUCCESS", sim_s=sim, wall_s=wall,
               ticks=1000, tick_ms=0.08, perception_s=0.5, planning_s=0.3, physics_s=2.0)


def test_one_stalled_run_does_not_sink_its_worlds_median():
    runs = [_run("paper-test-3", 2.0), _run("paper-test-3", 5.0), _run("paper-test-3", 2.5)]
    (world,) = summarise(runs)
    assert (world.runs, world.wall_median_s, world.wall_max_s) == (3, 2.5, 5.0)
    assert (world.ratio_median, world.ratio_min) == (16.0, 8.0)
    assert world.meets_goals


def test_a_world_misses_when_its_median_misses():
    slow = summarise([_run("w", 4.5), _run("w", 4.1), _run("w", 3.0)])[0]
    assert slow.ratio_median == pytest.approx(40.0 / 4.1)
    assert not slow.meets_goals
    long = summarise([_run("w", 10.0, sim=200.0)])[0]  # 20x, yet not under 10 s
    assert not long.meets_goals


def test_summary_keeps_first_run_order_and_counts_single_misses():
    runs = [_run("b", 2.0), _run("a-faults", 4.0, outcome="stopped"), _run("b", 8.0),
            _run("a-faults", 5.0, outcome="climbed")]  # a-faults: 10x, 8x
    assert [w.label for w in summarise(runs)] == ["b", "a-faults"]
    assert summarise(runs)[1].outcomes == ("climbed", "stopped")
    lines = summary_lines(runs)
    assert lines[1].split()[:2] == ["b", "2"]
    assert lines[2].split()[-3:] == ["MISSED", "climbed,", "stopped"]
    assert lines[-2].startswith("per-world medians: wall max 5.0 s (goal < 10 s), "
                                "sim/wall min 9.0x (goal >= 10x): 1 of 2 worlds meet both")
    assert lines[-1].startswith("single runs: 2 of 4 missed a goal; worst wall 8.0 s, "
                                "worst sim/wall 5.0x;")


def test_repeat_must_be_positive(capsys):
    with pytest.raises(SystemExit):
        main(["bench", "mission", "--repeat", "0"])
    assert "expected a whole number >= 1, found 0" in capsys.readouterr().err
