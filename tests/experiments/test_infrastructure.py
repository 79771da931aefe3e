"""The experiments' plumbing: progress output, the parallel runner, the page and the CLI."""

from __future__ import annotations

import inspect
import io
import math
import socket
import sys

import pytest

from joistbt.cli import main
from joistbt.experiments import EXPERIMENTS, load, parallel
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


def test_ray_address_without_ray_is_a_clear_error(capsys, monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "ray", None)  # as if not installed: import fails
    code = main(["experiments", "camera-view", "--ray-address", "ray://nowhere:10001",
                 "--out", str(tmp_path)])
    assert code == 2
    err = capsys.readouterr().err
    assert "needs the optional 'ray' package" in err and "joistbt[ray]" in err
    assert "--workers" in err and "Traceback" not in err and err.count("\n") == 1
    assert not (tmp_path / "results.md").exists()


def test_ray_address_that_is_not_an_address(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(parallel, "_ray_module", lambda address: _FakeRay(connected=False))
    code = main(["experiments", "camera-view", "--ray-address", "head-node",
                 "--out", str(tmp_path)])
    assert code == 2
    err = capsys.readouterr().err
    assert "--ray-address head-node is not HOST:PORT, ray://HOST:PORT, auto or local" in err


def test_ray_address_nobody_listens_on(capsys, tmp_path, monkeypatch):
    fake = _FakeRay(connected=False)
    monkeypatch.setattr(parallel, "_ray_module", lambda address: fake)
    with socket.socket() as s:  # a port bound but not listening: connecting is refused
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        code = main(["experiments", "camera-view", "--ray-address", f"127.0.0.1:{port}",
                     "--out", str(tmp_path)])
    assert code == 2
    err = capsys.readouterr().err
    assert f"cannot reach a Ray cluster at 127.0.0.1:{port} (Connection refused)" in err
    assert "ray start --head" in err and err.count("\n") == 1
    assert fake.address is None  # refused before Ray was asked


def test_ray_refusing_the_connection_is_one_line(capsys, tmp_path, monkeypatch):
    class _Refusing(_FakeRay):
        def init(self, address=None, **_kw):
            raise ConnectionError("Token authentication is enabled on this client, but it has\n"
                                  "no token. Run `ray get-auth-token` on the head node.")

    monkeypatch.setattr(parallel, "_ray_module", lambda address: _Refusing(connected=False))
    code = main(["experiments", "camera-view", "--ray-address", "auto", "--out", str(tmp_path)])
    assert code == 2
    err = capsys.readouterr().err
    assert err == ("joistbt experiments: error: could not connect to the Ray cluster at auto: "
                   "Token authentication is enabled on this client, but it has no token. Run "
                   "`ray get-auth-token` on the head node.\n")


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


def test_ray_reason_is_one_line_even_from_an_embedded_traceback():
    inner = RuntimeError("Failed to connect to GCS. Last connection error: Traceback (most "
                         "recent call last):\n  File \"node.py\", line 996, in _init\n"
                         "ray.exceptions.AuthenticationError: RPC error: InvalidAuthToken")
    outer = ConnectionError("Failed to connect to Ray cluster at 127.0.0.1:6379")
    outer.__cause__ = inner
    assert parallel._ray_reason(outer) == ("ray.exceptions.AuthenticationError: RPC error: "
                                           "InvalidAuthToken")
    assert parallel._ray_reason(ConnectionError("refused\n by  the head")) == (
        "refused by the head")


class _FakeRay:
    """Just enough of Ray's API (is_initialized, init, remote, wait, get) to drive the
    dispatch in run_tasks; the real cluster is tested in test_ray.py."""

    def __init__(self, connected: bool = True) -> None:
        self.address = None
        self.connected = connected

    def is_initialized(self) -> bool:
        return self.connected

    def init(self, address=None, **_kw):
        self.address = address
        self.connected = True

    def remote(self, fn):
        class _Remote:
            @staticmethod
            def remote(*args):
                return ("ref", fn(*args))

        return _Remote

    @staticmethod
    def wait(pending, num_returns=1):
        return pending[-num_returns:], pending[:-num_returns]  # finished out of order

    @staticmethod
    def get(ref):
        return ref[1]


def test_ray_dispatch_keeps_task_order_and_errors(monkeypatch):
    fake = _FakeRay(connected=False)
    monkeypatch.setitem(sys.modules, "ray", fake)
    monkeypatch.setattr(parallel, "_ray_module", lambda address: fake)
    monkeypatch.setattr(parallel.socket, "create_connection", lambda *a, **k: io.BytesIO())
    monkeypatch.setattr(parallel, "_init_worker", lambda: None)  # keep this process's OpenCV
    got = run_tasks(math.sqrt, [1.0, -1.0, 16.0], ray_address="ray://head:10001",
                    progress=False)
    assert fake.address == "ray://head:10001"
    assert got[0] == 1.0 and got[2] == 4.0
    assert isinstance(got[1], TaskError) and got[1].kind == "ValueError"


@pytest.mark.parametrize("name", list(EXPERIMENTS))
def test_every_experiment_runs_its_sweeps_where_the_context_says(name):
    # Context.map passes --workers and --ray-address on; a direct run_tasks call would not.
    source = inspect.getsource(load(name))
    assert "ctx.map(" in source and "run_tasks(" not in source
