"""One real run through the command line with the per-joist results: the attic mission in
paper-test-3 (an 18 cm joist 1.0 m ahead), which sidesteps the joist and walks past its end
to the goal line: not crossed, gone around, untouched, timed; and the metres of attic per
minute. About 42 s simulated (25-35 s wall on a shared two-core machine)."""

from __future__ import annotations

import itertools
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from joistbt.world import load_world

ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, str]:
    folder = tmp_path_factory.mktemp("pt3")
    done = subprocess.run([sys.executable, "-m", "joistbt", "run", "traverse_attic", "--world",
                           "paper-test-3", "--result", "r.json"], cwd=folder, env=ENV,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads((Path(folder) / "r.json").read_text()), done.stdout


def test_the_joist_is_gone_around_not_crossed_and_timed(run):
    result, _ = run
    (joist,) = result["joists"]
    assert {k: joist[k] for k in ("index", "crossed", "gone_around", "touched_by_body",
                                  "shin_contacts")} == {
        "index": 0, "crossed": False, "gone_around": True, "touched_by_body": False,
        "shin_contacts": 0}
    # from the body within 0.3 m of the joist, passing its end, to all feet past its far face
    assert 0.0 < joist["time_s"] < result["sim_time_s"]
    # the path passed the joist's line (x 1.02 m) once, beside one of its ends (|y| > 0.415 m)
    j = load_world("paper-test-3").joists[0]
    rows = [row for row in result["trajectory"] if row[1] is not None]
    beside = [y for (_, x0, *_), (_, x1, y, *_) in itertools.pairwise(rows) if x0 <= j.x < x1]
    assert len(beside) == 1 and abs(beside[0]) > j.length / 2


def test_the_attic_covered_is_the_goal_line_and_the_speed_follows(run):
    result, _ = run
    goal = load_world("paper-test-3").goal_x
    assert result["final_pose"]["x"] >= goal
    assert result["attic_m"] == goal
    assert result["attic_m_per_min"] == pytest.approx(goal / (result["sim_time_s"] / 60.0),
                                                      abs=1e-3)


def test_the_summary_prints_the_joist_and_the_speed(run):
    result, out = run
    j = result["joists"][0]
    assert (f"joist 0: gone around, body never touched it, 0 shin contacts, "
            f"{j['time_s']:.1f} s with it\n") in out
    assert (f"attic: {result['attic_m']:.2f} m along the path in {result['sim_time_s']:.1f} s, "
            f"{result['attic_m_per_min']:.2f} m per minute\n") in out
