"""The per-joist judge on synthetic paths (no physics): over a joist, around its end, neither,
and the time from the body within 0.3 m of it to all of the robot past its far face.

The joist lies across the x axis: centre line x = 0.5 m, faces at 0.48 and 0.52 m, ends at
y = +/-0.2 m, 0.10 m high. The robot starts at the origin; its torso is 0.13 m half long, so
the body is within 0.3 m of the joist when the centre is within 0.43 m of its footprint. The
feet of these paths stand 0.2 m behind and ahead of the centre; samples come 1 s apart."""

from __future__ import annotations

import itertools
import math

import pytest
from joistbt_pybullet.joist_path import AROUND_REACH_M, JoistPath

from joistbt.world import Joist

JOIST = Joist(x=0.5, y=0.0, yaw=0.0, height=0.10, width=0.04, length=0.40)
HIGH = 0.18  # m: the torso's underside over the 0.10 m top


def judged(*corners: tuple[float, float], step: float = 0.1, underside: float = HIGH,
           joist: Joist = JOIST) -> JoistPath:
    """The judge after the centre went along the polyline, one sample a second, ``step`` m
    apart, the feet 0.2 m behind and ahead of it at each sample."""
    path = JoistPath.facing(joist, corners[0], torso_half_length=0.13)
    stamp = 0
    for a, b in itertools.pairwise(corners):
        n = max(1, round(math.dist(a, b) / step))
        for k in range(1, n + 1):
            stamp += 1
            x, y = a[0] + (b[0] - a[0]) * k / n, a[1] + (b[1] - a[1]) * k / n
            path.follow(float(stamp), x, y, underside)
            path.feet_at(float(stamp), [(x, y), (x - 0.2, y), (x + 0.2, y)])
    return path


def ended(path: JoistPath, x: float, y: float) -> bool:
    return path.beyond([(x, y), (x - 0.2, y), (x + 0.2, y)])


def test_walking_over_the_joist_goes_over_it_and_times_the_crossing():
    path = judged((0.0, 0.0), (1.0, 0.0))
    assert (path.over, path.around, ended(path, 1.0, 0.0)) == (True, False, True)
    (passage,) = path.passages
    assert (passage.stamp, passage.forward, passage.along) == (6.0, True, 0.0)
    assert passage.clearance == pytest.approx(0.08)
    # within 0.43 m of the near face at x 0.1 (t 1 s: 0.38 m); the rear feet past the far
    # face at x 0.8 (t 8 s: 0.6 m > 0.52 m; at t 7 s they stand at 0.5 m)
    assert (path.near_at, path.past_at, path.time_s()) == (1.0, 8.0, 7.0)


def test_walking_around_the_end_goes_around_it():
    path = judged((0.0, 0.0), (0.0, 0.6), (1.0, 0.6))
    assert (path.over, path.around, ended(path, 1.0, 0.6)) == (False, True, True)
    (passage,) = path.passages
    assert passage.along == pytest.approx(0.6)  # 0.4 m beside the end at y 0.2
    # beside it the gap is hypot(|x - 0.5| - 0.02, 0.4) <= 0.43 from x 0.4 (t 10 s: 0.408 m)
    # on; all of it beyond 0.52 m at x 0.8 (t 14 s)
    assert (path.near_at, path.past_at, path.time_s()) == (10.0, 14.0, 4.0)


def test_passing_far_beside_the_end_is_neither_over_nor_around():
    beside = JOIST.length / 2 + AROUND_REACH_M + 0.3
    path = judged((0.0, 0.0), (0.0, beside), (1.0, beside))
    assert (path.over, path.around) == (False, False)
    assert (path.near_at, path.time_s()) == (None, None)


def test_a_sidestep_that_stops_short_of_the_line_has_not_gone_around():
    # cross_joist in paper-test-3: 0.17 m forward, 0.76 m to the right, then the mission ends
    joist = Joist(x=1.02, y=0.0, yaw=0.0, height=0.18, width=0.04, length=0.83)
    path = judged((0.0, 0.0), (0.17, 0.0), (0.17, -0.76), step=0.01, joist=joist)
    assert (path.over, path.around, path.passages) == (False, False, [])
    assert (path.near_at, path.time_s()) == (None, None)


def test_around_and_back_undoes_it_and_over_below_the_top_is_neither():
    back = judged((0.0, 0.0), (0.0, 0.6), (1.0, 0.6), (0.0, 0.6))
    assert (back.over, back.around) == (False, False)
    assert [p.forward for p in back.passages] == [True, False]
    assert back.time_s() == 4.0  # the first time past it stands
    through = judged((0.0, 0.0), (1.0, 0.0), underside=0.05)
    assert (through.over, through.around) == (False, False)
    assert through.passages[0].clearance == pytest.approx(-0.05)


def test_the_time_waits_for_every_foot():
    path = judged((0.0, 0.0), (0.7, 0.0))  # the rear feet at 0.5 m: on the joist
    assert (path.over, ended(path, 0.7, 0.0), path.past_at) == (True, False, None)
    assert path.time_s() is None


def test_a_yawed_joist_is_judged_across_itself():
    # the joist turned 30 deg about its middle: its far face crosses y = 0 at x 0.523 m
    joist = Joist(x=0.5, y=0.0, yaw=math.radians(30), height=0.10, width=0.04, length=0.40)
    path = judged((0.0, 0.0), (1.0, 0.0), joist=joist)
    assert path.over and ended(path, 1.0, 0.0)
    assert path.normal == pytest.approx((math.cos(math.radians(30)), 0.5))
    # the start is 0.5 cos 30 - 0.02 = 0.413 m from it: within 0.43 m from the first sample;
    # the rear feet (x - 0.2) beyond the far face, (x - 0.7) cos 30 > 0.02, from x 0.8
    assert (path.near_at, path.past_at) == (0.0, 8.0)
