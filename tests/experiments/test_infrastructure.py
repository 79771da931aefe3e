"""The experiments' plumbing: progress output, the parallel runner, the page and the CLI."""

from __future__ import annotations

import io
import math

import pytest

from joistbt.cli import main
from joistbt.experiments.parallel import TaskError, run_tasks
from joistbt.experiments.progress import Progress


def test_progress_plain_lines_when_not_a_tty():
    out = io.StringIO()
    with Progress("worlds", 20, stream=out, tty=False) as bar:
        for i in range(20):
            bar.advance(failed=(i == 3))
    lines = out.getvalue().splitlines()
    assert lines[0] == "worlds: 20 to do"
    assert lines[-1].startswith("worlds: 20/20 in ") and lines[-1].endswith("1 failed done")
    assert "\r" not in out.getvalue()
    assert 5 <= len(lines) <= 12  # about one line a tenth, not one a task


def test_progress_bar_redraws_on_a_tty():
    out = io.StringIO()
    bar = Progress("scenes", 4, stream=out, tty=True, width=8)
    bar.advance(2)
    assert "\rscenes [####----] 2/4" in out.getvalue()
    bar.close()
    bar.close()  # twice is harmless
    assert out.getvalue().endswith("\n") and out.getvalue().count("\n") == 1


def test_run_tasks_in_order_with_errors_as_values():
    got = run_tasks(math.sqrt, [4.0, -1.0, 9.0], workers=1, progress=False)
    assert got[0] == 2.0 and got[2] == 3.0
    assert isinstance(got[1], TaskError) and got[1].kind == "ValueError"


def test_run_tasks_with_worker_processes_matches_serial():
    tasks = [float(i * i) for i in range(8)] + [-4.0]
    got = run_tasks(math.sqrt, tasks, workers=2, progress=False)
    assert got[:8] == [float(i) for i in range(8)]
    assert isinstance(got[8], TaskError) and "math domain error" in got[8].message


def test_ray_address_without_ray_is_a_clear_error(capsys):
    try:
        import ray  # noqa: F401
    except ImportError:
        pass
    else:
        pytest.skip("ray is installed here")
    code = main(["experiments", "camera-view", "--ray-address", "ray://nowhere:10001"])
    assert code == 2
    err = capsys.readouterr().err
    assert "needs the optional 'ray' package" in err and "--workers" in err


def test_unknown_experiment_suggests_the_closest(capsys, tmp_path):
    code = main(["experiments", "camera-veiw", "--out", str(tmp_path)])
    assert code == 2
    assert "did you mean 'camera-view'" in capsys.readouterr().err
    assert not (tmp_path / "results.md").exists()


def test_bad_worker_count(capsys, tmp_path):
    assert main(["experiments", "--workers", "0", "--out", str(tmp_path)]) == 2
    assert "--workers must be at least 1, got 0" in capsys.readouterr().err


def test_page_has_command_versions_tables_and_figures(tmp_path, capsys):
    code = main(["experiments", "camera-view", "--out", str(tmp_path), "--workers", "1"])
    assert code == 0
    page = (tmp_path / "results.md").read_text()
    assert "- command: `joistbt experiments camera-view --out" in page
    assert "numpy " in page and "opencv-contrib-python-headless " in page
    assert "| 75 | 0.40 | >4 | 0.38 | horizon | 0.38 |" in page
    assert page.startswith("# Results: the report's chapter 2, regenerated in simulation\n")
    assert "](img/results/camera_view.png)" in page
    png = tmp_path / "img" / "results" / "camera_view.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size < 200_000
    assert f"wrote {tmp_path / 'results.md'}" in capsys.readouterr().out


class _FakeRay:
    """Just enough of Ray's API (init, remote, wait, get) to drive run_tasks' Ray path."""

    def __init__(self) -> None:
        self.address = None

    def init(self, address=None, **_kw):
        self.address = address

    def remote(self, fn):
        class _Remote:
            @staticmethod
            def remote(*args):
                return ("ref", fn(*args))

        return _Remote

    @staticmethod
    def wait(pending, num_returns=1):
        return pending[:num_returns], pending[num_returns:]

    @staticmethod
    def get(ref):
        return ref[1]


def test_ray_path_keeps_order_and_errors(monkeypatch):
    import sys

    fake = _FakeRay()
    monkeypatch.setitem(sys.modules, "ray", fake)
    got = run_tasks(math.sqrt, [1.0, -1.0, 16.0], ray_address="ray://head:10001",
                    progress=False)
    assert fake.address == "ray://head:10001"
    assert got[0] == 1.0 and got[2] == 4.0 and isinstance(got[1], TaskError)
