"""Random attics (``joistbt worlds --attic``, ``joistbt.experiments.attics``): every one loads,
its joists keep the attic's spacing and the stated ranges, and a seed always gives the same
files, byte for byte."""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from joistbt.cli import main
from joistbt.experiments import attics as gen
from joistbt.world import Joist, layout_problems, load_world, parse_world

ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
SAMPLE = [a for seed in range(12) for a in gen.attics(12, seed)]  # 144 attics
MM = 0.002  # what rounding to millimetres and tenths of a degree may move a spacing by


def crossing(j: Joist) -> float:
    """Where a joist's centre line crosses the path line y = 0 (m)."""
    return j.x + j.y * math.tan(j.yaw)


def test_every_attic_loads_and_passes_the_layout_check():
    for a in SAMPLE:
        assert layout_problems(a.world) == []
        back = parse_world(a.text(), a.file_name, check_layout=True)
        assert back == dataclasses.replace(a.world, source=a.file_name)


def test_joists_keep_the_spacing_and_the_stated_ranges():
    spacings = set()
    for a in SAMPLE:
        w = a.world
        long = [j for j, kind in zip(w.joists, a.kinds, strict=True) if kind == "joist"]
        beams = [j for j, kind in zip(w.joists, a.kinds, strict=True) if kind == "beam"]
        assert 3 <= len(long) <= 6 and len(beams) <= 1
        assert a.spacing in (0.4, 0.6)
        spacings.add(a.spacing)
        for j in long:
            assert 0.06 <= j.height <= 0.20 and 0.035 <= j.width <= 0.09
            assert 1.6 <= j.length <= 2.4
            yaw = abs(math.degrees(j.yaw))
            assert yaw <= 4.0 + 1e-9 or 9.0 - 1e-9 <= yaw <= 26.0 + 1e-9
        assert max(j.height for j in long) - min(j.height for j in long) <= 0.02 + 1e-9
        for b in beams:
            assert 0.15 <= b.height <= 0.20 and 0.5 <= b.length <= 0.9
            assert abs(b.y) < b.length / 2  # across the path: to go around, not under
        for p, q in itertools.pairwise(long):
            on_centre = (crossing(q) - crossing(p)) * math.cos(p.yaw)
            if abs(q.yaw - p.yaw) < math.radians(2.2):  # one run: the attic's spacing
                assert abs(on_centre - a.spacing) <= gen.JITTER_M + MM, (a.file_name, on_centre)
            else:  # into a yawed run: at least as far apart
                assert on_centre >= a.spacing - gen.JITTER_M - MM
        last = w.joists[-1]
        assert w.goal_x >= crossing(last) + (last.width / 2) / math.cos(last.yaw) + 0.5
        first_near = crossing(w.joists[0]) - (w.joists[0].width / 2) / math.cos(w.joists[0].yaw)
        assert 0.9 - MM <= first_near <= 1.3 + MM
        for c in w.clutter:
            assert 0.5 - MM <= abs(c.y) <= 0.8 + MM  # off the path
    assert spacings == {0.4, 0.6}
    kinds = {k for a in SAMPLE for k in a.expected}
    assert kinds == {"climb", "around", "blocked"}
    assert any(a.world.clutter for a in SAMPLE) and any("beam" in a.kinds for a in SAMPLE)
    assert any(abs(j.yaw) > math.radians(9) for a in SAMPLE for j in a.world.joists)


def test_an_attic_is_the_same_however_many_are_asked_for():
    assert gen.attics(3, 5) == gen.attics(12, 5)[:3]
    assert gen.attic(5, 7).text() == gen.attics(8, 5)[7].text()


def test_what_the_robot_should_do_follows_the_climb_threshold():
    a = next(a for a in SAMPLE if "beam" in a.kinds and a.passable)
    assert a.expected[a.kinds.index("beam")] == "around"
    blocked = next(a for a in SAMPLE if not a.passable)
    assert "blocked" in blocked.expected
    assert all((want == "climb") == (j.height < 0.14)
               for a in SAMPLE for j, want in zip(a.world.joists, a.expected, strict=True))


def _write(folder: Path, *argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "joistbt", "worlds", "--attic", *argv],
                          cwd=folder, env=ENV, capture_output=True, text=True, timeout=120)


def test_the_command_writes_the_same_bytes_for_a_seed_and_other_bytes_for_another(tmp_path):
    runs = {name: _write(tmp_path, "--seed", seed, "--count", "6", "-o", name)
            for name, seed in (("a", "3"), ("b", "3"), ("c", "4"))}
    assert {r.returncode for r in runs.values()} == {0}
    assert all(r.stderr == "" for r in runs.values())
    files = {name: sorted((tmp_path / name).iterdir()) for name in runs}
    assert [p.name for p in files["a"]] == [f"attic-3-{i:03d}.yaml" for i in range(6)]
    for p, q in zip(files["a"], files["b"], strict=True):
        assert p.read_bytes() == q.read_bytes()
    assert [p.read_bytes() for p in files["a"]] != [p.read_bytes() for p in files["c"]]
    assert all(p.read_bytes() != q.read_bytes() for p, q in zip(files["a"], files["c"],
                                                                 strict=True))
    lines = runs["a"].stdout.splitlines()
    assert len(lines) == 6 and lines[0].startswith("a/attic-3-000.yaml: Random attic: ")
    for p in files["c"]:
        assert load_world(p).name == p.stem


def test_the_command_defaults_to_ten_attics_of_seed_0_in_out(tmp_path, capsys):
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        assert main(["worlds", "--attic"]) == 0
    finally:
        os.chdir(cwd)
    made = sorted(p.name for p in (tmp_path / "out" / "attics").iterdir())
    assert made == [f"attic-0-{i:03d}.yaml" for i in range(10)]
    assert (tmp_path / "out" / "attics" / "attic-0-004.yaml").read_text() == \
        gen.attic(0, 4).text()


@pytest.mark.parametrize("argv, message", [
    (["worlds", "--attic", "w.yaml"], "--attic writes world files and FILE... checks them"),
    (["worlds", "--seed", "3"], "--seed only goes with --attic"),
    (["worlds", "--attic", "--count", "0"], "argument --count: expected a whole number from 1 "
     "to 1000, found 0"),
])
def test_the_command_refuses_mixed_or_bad_arguments(capsys, argv, message):
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own refusal of a number
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
