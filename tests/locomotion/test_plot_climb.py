"""`joistbt plot-climb`: writes a PNG of the planned stages; a joist too high is exit 1, not a
traceback; bad numbers exit 2."""

from joistbt.cli import main


def test_plot_climb_writes_a_png(tmp_path, capsys):
    out = tmp_path / "climb.png"
    assert main(["plot-climb", "--height", "0.06", "--width", "0.03", "-o", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert out.stat().st_size > 20_000


def test_plot_climb_refuses_a_high_joist_clearly(tmp_path, capsys):
    assert main(["plot-climb", "--height", "0.18", "-o", str(tmp_path / "x.png")]) == 1
    err = capsys.readouterr().err
    assert "joist too high: 0.180 m" in err and "Traceback" not in err
    assert main(["plot-climb", "--width", "0", "-o", str(tmp_path / "x.png")]) == 2
    assert "--width: expected a positive number" in capsys.readouterr().err
