"""``joistbt perceive`` and ``joistbt bench perception`` from the command line."""

from __future__ import annotations

import numpy as np

from joistbt.cli import main
from joistbt.perception import depth_to_points
from joistbt.perception.camera import CameraMount
from joistbt.perception.scenes import Box, Scene, render_depth


def test_perceive_default_scene_writes_figures(tmp_path, capsys):
    assert main(["perceive", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "joist: distance 0.92" in out and "yaw +20" in out
    for name in ("raw", "filled", "lines", "panel"):
        assert (tmp_path / f"{name}.png").stat().st_size > 1000


def test_perceive_saved_clouds(tmp_path, capsys):
    pts = depth_to_points(render_depth(Scene([Box(0.9, 0.0, 0.0, 0.18, 0.04)]), seed=1),
                          CameraMount().transform())
    np.save(tmp_path / "c.npy", pts)
    np.savez(tmp_path / "c.npz", points=pts, other=np.zeros(2))
    for name in ("c.npy", "c.npz"):
        assert main(["perceive", "--cloud", str(tmp_path / name), "--out", str(tmp_path)]) == 0
        assert "height 0.18" in capsys.readouterr().out


def test_perceive_bad_input_exits_2_with_a_message(tmp_path, capsys):
    np.save(tmp_path / "flat.npy", np.zeros((4, 2)))
    (tmp_path / "junk.npy").write_text("not numpy")
    np.savez(tmp_path / "two.npz", a=np.zeros((2, 3)), b=np.zeros((2, 3)))
    cases = [
        (["--cloud", str(tmp_path / "missing.npy")], "no such file"),
        (["--cloud", str(tmp_path / "flat.npy")], "expected an N x 3 array of numbers, found "
                                                  "shape (4, 2)"),
        (["--cloud", str(tmp_path / "junk.npy")], "not a .npy/.npz file"),
        (["--cloud", str(tmp_path / "two.npz")], "expected an array named 'points', found a, b"),
        (["--height", "0"], "--height must be > 0"),
        (["--yaw-deg", "-90"], "--yaw-deg must be in (-90, 90]"),
    ]
    for args, message in cases:
        assert main(["perceive", *args, "--out", str(tmp_path)]) == 2
        assert message in capsys.readouterr().err


def test_bench_prints_stage_times(capsys):
    assert main(["bench", "perception", "--repeat", "2"]) == 0
    out = capsys.readouterr().out
    for stage in ("plain copy of the cloud", "1 grid", "2 fill", "3 lines", "end to end",
                  "(same, 320x240, new camera pose each)", "(ElevationMap.integrate, 320x240)"):
        assert stage in out
