"""Scripted runs in the simulator: an 18 cm joist refused, a 10 cm joist at 60 deg turned
square and climbed physically (the 10 cm joist straight ahead is paper-test-1's mission)."""

from __future__ import annotations

import pytest
from joistbt_pybullet import PyBulletBackend

from joistbt.runtime.scripted import scripted_climb
from joistbt.world import load_world, parse_world


def test_scripted_climb_refuses_an_18_cm_joist_at_the_planner():
    world = load_world("paper-test-3")
    with PyBulletBackend(world, camera=False) as b:
        run = scripted_climb(b)
        truth = b.ground_truth()
    assert run.outcome == "refused"
    assert run.message.startswith("climb front: joist too high: 0.180 m")
    assert not any(s.name.startswith("climb") for s in run.stages)  # no climbing motion
    assert not truth.fell and not truth.joists[0].touched_by_body
    assert truth.joists[0].shin_contacts == 0 and not truth.joists[0].crossed


def test_scripted_climb_over_a_60_deg_joist_turns_square_first():
    # the joist's middle 1 m out along the square heading: the scripted climb does not step
    # sideways, and paper-test-5's square heading passes 0.9 m from its middle, off its end
    world = parse_world("name: yawed-60\njoists:\n  - {x: 0.52, y: 0.9, yaw_deg: 60, "
                        "height: 0.10, width: 0.04, length: 0.83}\n")
    with PyBulletBackend(world, camera=False) as b:
        run = scripted_climb(b)
        truth = b.ground_truth()
    assert run.stages[0].name.startswith("turn +60.0 deg")
    climbs = [s.name.split(" (")[0] for s in run.stages if s.name.startswith("climb")]
    assert climbs == ["climb front", "climb middle", "climb back"]
    assert run.outcome == "climbed", run
    assert run.crossed and not run.fell and not run.touched_by_body and run.faults == []
    assert truth.body_height == pytest.approx(0.15, abs=0.01)  # back on its stance
