"""World layouts: obstacles in one another and a robot starting on one are refused with the
file, the line and the move that fixes it; every built-in and every experiment's world passes.

The exact refusals of ``joistbt worlds FILE`` are in tests/hostile/test_worlds.py (run in
process); here the geometry, the suggested moves and the command as a separate process."""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from joistbt.errors import SourceError
from joistbt.experiments import robustness
from joistbt.world import (
    Clutter,
    Joist,
    RobotStart,
    World,
    builtin_worlds,
    layout_problems,
    load_world,
    parse_world,
    standing_radius,
)
from joistbt.world_layout import circle, rectangle, separation
from joistbt.world_text import world_text

ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
OVERLAP = "joists:\n  - {x: 1.0, height: 0.1}\n  - {x: 1.03, height: 0.1}\n"
OVERLAP_MESSAGE = ("w.yaml:3:5: joists[1]: expected a footprint clear of joists[0] (line 2), "
                   "found the two overlapping by 0.010 m; move joists[1] to x 1.040, y 0.000 "
                   "or farther from it")


def _refused(text: str) -> list[str]:
    try:
        parse_world(text, "w.yaml", check_layout=True)
    except SourceError as exc:
        return [str(p) for p in exc.problems]
    return []


def test_the_loader_reports_every_layout_problem_of_a_file_at_once(tmp_path):
    path = tmp_path / "w.yaml"
    path.write_text("robot: {x: 1.0, y: 0.0}\njoists:\n  - {x: 2.0, height: 0.1}\n"
                    "  - {x: 2.03, height: 0.1, length: 1.6}\n  - {x: 1.2, y: 0.3, height: 0.1}\n"
                    "clutter:\n  - {shape: cylinder, x: 0.8, y: -0.2, radius: 0.05, height: 0.1}\n")
    with pytest.raises(SourceError) as refused:
        load_world(path)
    assert str(refused.value).splitlines() == [
        f"{path}:1:8: robot: expected a start pose whose standing robot (torso and feet, 0.271 m "
        "about its centre) is clear of every obstacle, found it overlapping joists[2] (line 5) "
        "by 0.091 m; start the robot at x 0.909, y 0.000 or farther from it",
        f"{path}:1:8: robot: expected a start pose whose standing robot (torso and feet, 0.271 m "
        "about its centre) is clear of every obstacle, found it overlapping clutter[0] (line 7) "
        "by 0.038 m; start the robot at x 1.027, y 0.027 or farther from it",
        f"{path}:4:5: joists[1]: expected a footprint clear of joists[0] (line 3), found the two "
        "overlapping by 0.010 m; move joists[1] to x 2.040, y 0.000 or farther from it"]


# -- the geometry --------------------------------------------------------------------------

def test_two_parallel_joists_part_across_their_width():
    a = rectangle("a", 1.0, 0.0, 0.0, 0.02, 0.415, 0.1)
    b = rectangle("b", 1.03, 0.0, 0.0, 0.02, 0.415, 0.1)
    push = separation(a, b)
    assert push is not None
    assert push.depth == pytest.approx(0.01)
    assert push.direction == pytest.approx((1.0, 0.0))
    assert push.moved(1.03, 0.0) == pytest.approx((1.04, 0.0))


def test_a_circle_beside_a_rectangle_is_pushed_straight_away_from_its_nearest_point():
    box = rectangle("box", 0.0, 0.0, 0.0, 0.1, 0.1, 0.1)
    push = separation(box, circle("c", 0.15, 0.15, 0.1, 0.1))  # off the corner (0.1, 0.1)
    assert push is not None
    assert push.depth == pytest.approx(0.1 - math.hypot(0.05, 0.05))
    assert push.direction == pytest.approx((math.sqrt(0.5), math.sqrt(0.5)))
    inside = separation(box, circle("c", 0.02, 0.06, 0.05, 0.1))  # centre in the box
    assert inside is not None
    assert inside.depth == pytest.approx(0.1 - 0.06 + 0.05)
    assert inside.direction == pytest.approx((0.0, 1.0))


def test_touching_and_a_millimetre_in_are_allowed_more_is_not():
    a = rectangle("a", 0.0, 0.0, 0.3, 0.02, 0.5, 0.1)
    for gap, refused in ((0.0, False), (-0.0009, False), (-0.0011, True), (0.01, False)):
        x = 0.04 + gap
        b = rectangle("b", x * math.cos(0.3), x * math.sin(0.3), 0.3, 0.02, 0.5, 0.1)
        assert (separation(a, b) is not None) == refused, gap
    low = rectangle("low", 0.0, 0.0, 0.0, 0.5, 0.5, 0.1, bottom=0.0)
    high = rectangle("high", 0.0, 0.0, 0.0, 0.5, 0.5, 0.3, bottom=0.1)  # stacked: apart
    assert separation(low, high) is None


def test_the_standing_robot_reaches_its_farthest_foot_edge():
    # phantomx_ax18: the front coxa at (0.12, 0.06) with its foot 0.13 m out at 45 deg,
    # the foot sphere 0.01 m; the torso's corner (0.13, 0.07) lies inside
    foot = math.hypot(0.12 + 0.13 * math.cos(math.pi / 4), 0.06 + 0.13 * math.sin(math.pi / 4))
    assert standing_radius() == pytest.approx(foot + 0.01)
    assert round(standing_radius(), 3) == 0.271


def _target(problem: str) -> tuple[float, float]:
    """The (x, y) a problem's suggested move names."""
    x, y = problem.split(" at x " if " at x " in problem else " to x ")[1].split(" or ")[0] \
        .split(", y ")
    return float(x), float(y)


def _second(rng: np.random.Generator, kind: int) -> Joist | Clutter:
    x, y, yaw = rng.uniform(0.95, 1.05), rng.uniform(-0.3, 0.3), math.radians(rng.uniform(-80, 80))
    if kind == 0:
        return Joist(x=x, y=y, yaw=yaw / 3, height=0.1, width=0.04, length=0.83)
    if kind == 1:
        return Clutter("box", x, y, yaw, size=(0.2, 0.1, 0.05))
    return Clutter("cylinder", x, y, radius=0.07, height=0.1)


@pytest.mark.parametrize("seed", range(60))
def test_the_suggested_move_parts_the_pair(seed):
    rng = np.random.default_rng(seed)
    first = Joist(x=1.0, y=0.0, yaw=0.0, height=0.1, width=0.06, length=0.83)
    item = _second(rng, seed % 3)
    world = (World("w", (first, item)) if isinstance(item, Joist)
             else World("w", (first,), clutter=(item,)))
    (problem,) = layout_problems(world)
    x, y = _target(problem)
    assert math.hypot(x - item.x, y - item.y) < 0.5
    moved = dataclasses.replace(item, x=x, y=y)
    assert layout_problems(World("w", (first, moved)) if isinstance(moved, Joist)
                           else World("w", (first,), clutter=(moved,))) == []


@pytest.mark.parametrize("seed", range(20))
def test_the_suggested_start_clears_the_robot(seed):
    rng = np.random.default_rng(seed)
    joist = Joist(x=1.0, y=0.0, yaw=math.radians(rng.uniform(-60, 60)), height=0.1,
                  width=0.04, length=1.6)
    (ax, ay), (bx, by) = joist.axes()
    across, along = rng.uniform(-0.2, 0.2), rng.uniform(-0.5, 0.5)  # on it: within reach
    start = RobotStart(round(1.0 + across * ax + along * bx, 3),
                       round(across * ay + along * by, 3), 0.0)
    text = world_text(World("w", (joist,), robot=start))
    (problem,) = _refused(text)
    assert problem.startswith("w.yaml:2:8: robot: expected a start pose"), problem
    x, y = _target(problem)
    assert layout_problems(World("w", (joist,), robot=RobotStart(x, y, 0.0))) == []


def test_a_world_built_in_code_is_checked_without_lines():
    w = parse_world(OVERLAP, "w.yaml")  # the layout check is off by default here
    assert layout_problems(w) == [
        "joists[1]: expected a footprint clear of joists[0], found the two overlapping by "
        "0.010 m; move joists[1] to x 1.040, y 0.000 or farther from it"]
    assert layout_problems(World("empty", ())) == []


# -- every world joistbt ships or makes passes ---------------------------------------------

@pytest.mark.parametrize("name", builtin_worlds())
def test_every_builtin_world_passes_and_writes_back_as_itself(name):
    w = load_world(name)
    assert layout_problems(w) == []
    assert parse_world(world_text(w), w.source, check_layout=True) == w


def test_every_robustness_world_loads_from_its_file():
    seen = 0
    for seed in range(300):  # the study's 200 worlds of seed 0, two of every other seed
        for _, w in robustness.worlds(200 if seed == 0 else 2, seed):
            assert layout_problems(w) == [], (seed, w.name)
            back = parse_world(world_text(w), f"{w.name}.yaml", check_layout=True)
            assert (len(back.joists), len(back.clutter)) == (1, len(w.clutter))
            assert back.joists[0].x == pytest.approx(w.joists[0].x, abs=1e-6)
            seen += 1
    assert seen == 200 + 299 * 2


def test_robustness_leaves_out_clutter_that_would_stand_in_other_clutter():
    # seed 0's world 147 drew two boxes in one another: the second is left out
    draw, world = robustness.worlds(148, 0)[147]
    assert (draw.clutter, len(world.clutter)) == (2, 1)


# -- the command, as a separate process ----------------------------------------------------

def _joistbt(*argv: str, cwd: object) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "joistbt", *argv], cwd=cwd, env=ENV,
                          capture_output=True, text=True, timeout=120)


def test_worlds_refuses_overlapping_joists_with_the_file_and_line(tmp_path):
    (tmp_path / "w.yaml").write_text(OVERLAP)
    done = _joistbt("worlds", "w.yaml", cwd=tmp_path)
    assert (done.returncode, done.stdout, done.stderr) == (2, "", OVERLAP_MESSAGE + "\n")


def test_run_refuses_a_start_on_a_joist_before_anything_runs(tmp_path):
    (tmp_path / "w.yaml").write_text("robot: {x: 1.0, y: 0.0}\njoists:\n"
                                     "  - {x: 1.2, height: 0.1, length: 1.6}\n")
    done = _joistbt("run", "--world", "w.yaml", "--result", "r.json", cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr == (
        "w.yaml:1:8: robot: expected a start pose whose standing robot (torso and feet, "
        "0.271 m about its centre) is clear of every obstacle, found it overlapping joists[0] "
        "(line 3) by 0.091 m; start the robot at x 0.909, y 0.000 or farther from it\n")
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "r.json").exists()
