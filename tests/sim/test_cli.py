"""The simulator's commands: joistbt worlds, and sim-climb's input errors (exit 2, no traceback)."""

from __future__ import annotations

from joistbt.cli import main


def test_worlds_lists_the_paper_tests(capsys):
    assert main(["worlds"]) == 0
    out = capsys.readouterr().out
    lines = {line.split()[0]: line.split(None, 1)[1] for line in out.splitlines()
             if line and not line.startswith(" ")}
    for n in range(1, 8):
        assert lines[f"paper-test-{n}"].startswith("1 joist: ")
    assert lines["paper-test-3"] == "1 joist: 0.18 m high at x 1.02 m, 0 deg; goal x 1.72 m"


def test_sim_climb_refuses_bad_input_clearly(capsys, tmp_path):
    assert main(["sim-climb", "--world", "paper-tset-1"]) == 2
    err = capsys.readouterr().err
    assert "no built-in world 'paper-tset-1'; did you mean 'paper-test-1'?" in err
    assert "Traceback" not in err
    bad = tmp_path / "w.yaml"
    bad.write_text("joists:\n  - {x: 1.0, height: 0.1, lenght: 0.8}\n")
    assert main(["sim-climb", "--world", str(bad)]) == 2
    assert f"{bad}:2:27: joists[0]: unknown key 'lenght'; did you mean 'length'?" in \
        capsys.readouterr().err


def test_sim_climb_refuses_an_unknown_climb_param(capsys):
    assert main(["sim-climb", "--world", "paper-test-3", "--climb-param", "leg_clearnce=0.02"]) == 2
    err = capsys.readouterr().err
    assert "--climb-param: expected NAME=VALUE" in err and "did you mean 'leg_clearance'?" in err


def test_sim_climb_on_a_too_high_joist_exits_1_with_the_reason(capsys):
    world = "paper-test-3"
    assert main(["sim-climb", "--world", world]) == 1
    out = capsys.readouterr().out
    assert "climb front: joist too high: 0.180 m" in out
    assert "outcome refused" in out


def test_worlds_checks_files(capsys, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("joists:\n  - {x: 1, heigth: 0.1}\n")
    assert main(["worlds", "paper-test-1", str(bad)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "paper-test-1: ok, paper-test-1: 1 joist: 0.10 m high at x 1.02 m, " \
        "0 deg\n"
    assert captured.err.splitlines() == [
        f"{bad}:2:5: joists[0]: missing key 'height'",
        f"{bad}:2:12: joists[0]: unknown key 'heigth'; did you mean 'height'? (expected one of: "
        "x, y, yaw_deg, height, width, length)"]
