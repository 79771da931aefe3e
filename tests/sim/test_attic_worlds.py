"""The built-in attics: joists at real spacing (0.6 m and 0.4 m on centre), a mixed attic with
a beam to go around, clutter between joists and a yawed run. Their layout and numbers,
exactly as the files say; running missions in them is the mission tests' business."""

from __future__ import annotations

import math

import pytest

from joistbt.experiments.missions import CLIMB_LIMIT_M
from joistbt.world import Joist, World, builtin_worlds, layout_problems, load_world

ATTICS = ("attic-600-four", "attic-400", "attic-mixed")


def across(j: Joist, x: float, y: float) -> float:
    """How far (m) the point (x, y) lies from the joist's centre line, across the joist."""
    (ax, ay), _ = j.axes()
    return (x - j.x) * ax + (y - j.y) * ay


def on_centre(world: World, first: int, second: int) -> float:
    """Distance (m) between two parallel joists' centre lines, across them."""
    a, b = world.joists[first], world.joists[second]
    assert a.yaw == b.yaw
    return across(a, b.x, b.y)


def far_face_on_path(world: World, index: int) -> float:
    """Where the joist's far face crosses the start's heading line y = 0 (m, world x)."""
    j = world.joists[index]
    return j.x - j.y * math.tan(j.yaw) + (j.width / 2) / math.cos(j.yaw)


def test_the_attics_are_built_in_and_pass_the_layout_check():
    assert set(ATTICS) <= set(builtin_worlds())
    for name in ATTICS:
        w = load_world(name)
        assert layout_problems(w) == []
        assert w.description and w.goal_x is not None
        assert (w.robot.x, w.robot.y, w.robot.yaw) == (0.0, 0.0, 0.0)
        # the goal line lies past the last joist, far enough for all feet to be beyond it
        assert w.goal_x >= far_face_on_path(w, len(w.joists) - 1) + 0.5


def test_attic_600_four_is_four_joists_24_inches_on_centre():
    w = load_world("attic-600-four")
    assert len(w.joists) == 4
    assert [on_centre(w, k, k + 1) for k in range(3)] == pytest.approx([0.6] * 3, abs=1e-9)
    assert [j.height for j in w.joists] == [0.10, 0.08, 0.12, 0.09]
    assert {j.width for j in w.joists} == {0.04} and {j.yaw for j in w.joists} == {0.0}
    assert all(2.0 <= j.length <= 2.4 and abs(j.y) + 0.8 <= j.length / 2 for j in w.joists)
    assert w.joists[0].x - w.joists[0].width / 2 == pytest.approx(1.0)
    assert w.goal_x == 3.44


def test_attic_400_leaves_gaps_shorter_than_the_feet_span():
    w = load_world("attic-400")
    assert len(w.joists) == 5
    assert [on_centre(w, k, k + 1) for k in range(4)] == pytest.approx([0.4] * 4, abs=1e-9)
    gaps = [on_centre(w, k, k + 1) - w.joists[k].width for k in range(4)]
    assert gaps == pytest.approx([0.36] * 4, abs=1e-9)
    # the feet span 2 x 0.212 m fore to aft, plus a foot radius each end: 0.444 m > 0.36 m
    assert {(j.height, j.width, j.length) for j in w.joists} == {(0.09, 0.04, 2.0)}
    assert w.goal_x == 3.24


def test_attic_mixed_has_low_joists_a_high_beam_clutter_and_a_yawed_run():
    w = load_world("attic-mixed")
    heights = [j.height for j in w.joists]
    assert heights == [0.10, 0.12, 0.18, 0.08, 0.11]
    low = [h < CLIMB_LIMIT_M for h in heights]
    assert low == [True, True, False, True, True]
    square, beam, yawed = w.joists[:2], w.joists[2], w.joists[3:]
    assert on_centre(w, 0, 1) == pytest.approx(0.6, abs=1e-9)
    assert {j.yaw for j in square} == {0.0}
    # the beam is short and across the path, off-centre right: around it to the left
    assert (beam.length, beam.width, beam.yaw) == (0.6, 0.09, 0.0)
    assert beam.y - beam.length / 2 < 0.0 < beam.y + beam.length / 2 and beam.y < 0
    assert [math.degrees(j.yaw) for j in yawed] == pytest.approx([-15.0, -15.0])
    assert on_centre(w, 3, 4) == pytest.approx(0.6, abs=1e-4)
    assert far_face_on_path(w, 4) == pytest.approx(4.2419, abs=1e-4)
    # the clutter stands between joists, off the path
    box, pipe = w.clutter
    assert w.joists[0].x < box.x < w.joists[1].x and abs(box.y) >= 0.7
    assert 0.0 < across(yawed[0], pipe.x, pipe.y) < 0.6 and abs(pipe.y) >= 0.7
    assert w.goal_x == 4.85
