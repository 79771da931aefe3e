"""``joistbt bench locomotion --envelope``: each joist's planned climb time, or the stage that
refused it and the first cause the crawl noted, with its numbers."""

from joistbt.benchmarks import locomotion as bench
from joistbt.locomotion import JoistGeometry, climb


def test_a_crawl_refusal_is_shown_by_its_first_noted_cause():
    reason = ("could not bring left_front over the joist in 14 crawl cycles (left_front over "
              "the joist: left_front femur: needs 101.0 deg, past its limit [-100, 100] deg "
              "(in 'climb_front' at t=7.10 s); body forward 0.050 m: left_back femur passes "
              "-0.000 m from the joist (needs 0.006 m))")
    assert bench._first_cause(reason) == (
        "could not bring left_front over the joist in 14 crawl cycles: left_front over the "
        "joist: left_front femur: needs 101.0 deg, past its limit [-100, 100] deg")
    assert bench._first_cause("joist too high") == "joist too high"


def test_the_envelope_gives_planned_seconds_or_the_refusing_stage(robot, capsys, monkeypatch):
    monkeypatch.setattr(bench, "ENVELOPE_HEIGHTS", (0.10, 0.14))
    monkeypatch.setattr(bench, "ENVELOPE_WIDTHS", (0.04, 0.09))
    assert bench.envelope(0.25) == 0
    lines = capsys.readouterr().out.splitlines()
    planned = sum(m.duration for m in climb(robot, JoistGeometry(0.25, 0.10, 0.04)))
    assert lines[1] == "height \\ width      0.04     0.09"
    assert lines[2].split() == ["0.10", f"{planned:.1f}", lines[2].split()[2]]
    row = lines[3].split()
    assert row[0] == "0.14" and row[2] == "F1"  # 0.14 x 0.09: the front legs cannot reach
    assert lines[5].startswith("  1. 0.14 x 0.09: front: could not bring left_front, "
                               "right_front over the joist in 14 crawl cycles: ")
    assert "out of reach" in lines[5] or "past its limit" in lines[5]
