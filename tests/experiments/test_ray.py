"""Studies on a real Ray cluster: a two-CPU head on 127.0.0.1, started and stopped by the test.

On Ray a study must give exactly what local worker processes give with the same seed: the
line-accuracy sweep (its ``--quick`` size: 12 ray-cast L515 frames, each through the whole
detector), and the robustness study of random worlds (whole simulated missions) at one
world. Skipped when the optional ``ray`` package (``joistbt[ray]``) is not installed.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from joistbt.experiments import Context, line_accuracy
from joistbt.experiments.parallel import TaskError

pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("ray") is None,
    reason="the optional 'ray' package is not installed (pip install -e '.[ray]')")

START_GUARD_S = 120.0  # a head that has not started by then has failed; not a timing check


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _ray_cli() -> list[str]:
    script = Path(sys.executable).with_name("ray")
    return [str(script)] if script.exists() else [sys.executable, "-m", "ray.scripts.scripts"]


@pytest.fixture(scope="module")
def ray_head():
    """The address of a fresh local Ray head: 2 CPUs, loopback only, its own token (Ray 2.61
    asks for one), its own ports and temp folder, none of the head's optional processes
    (dashboard, log monitor, autoscaler); stopped and removed afterwards."""
    # Ray's session sockets must fit in 107 bytes, which a pytest tmp_path does not leave
    # room for, so the head gets a short folder of its own, removed below.
    temp = tempfile.mkdtemp(prefix="jbray-")
    port = _free_port()
    mp = pytest.MonkeyPatch()
    mp.setenv("RAY_AUTH_MODE", "token")  # the default from Ray 2.61; 2.60 needs it said
    mp.setenv("RAY_AUTH_TOKEN", secrets.token_hex(16))  # never ~/.ray/auth_token
    mp.setenv("RAY_USAGE_STATS_ENABLED", "0")
    # Ray maps 127.0.0.1 to the machine's outside address unless told the cluster is one
    # node; the head reads the variable, this driver the constant it was read into.
    mp.setenv("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    import ray  # after the environment: Ray reads RAY_AUTH_MODE when it is imported
    import ray._private.ray_constants as ray_constants

    mp.setattr(ray_constants, "ENABLE_RAY_CLUSTER", False)  # if Ray was imported before
    log_path = Path(temp) / "head.log"
    with open(log_path, "w") as log:
        head = subprocess.Popen(
            [*_ray_cli(), "start", "--head", "--block", "--node-ip-address", "127.0.0.1",
             "--port", str(port), "--ray-client-server-port", str(_free_port()),
             "--num-cpus", "2", "--include-dashboard", "false", "--include-log-monitor",
             "false", "--no-monitor", "--disable-usage-stats", "--temp-dir", temp],
            stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        give_up = time.monotonic() + START_GUARD_S
        while "Ray runtime started" not in log_path.read_text():
            if head.poll() is not None or time.monotonic() > give_up:
                pytest.fail(f"ray start --head did not start:\n{log_path.read_text()[-3000:]}")
            time.sleep(0.2)
        yield f"127.0.0.1:{port}"
    finally:
        ray.shutdown()
        head.terminate()  # --block: the head drains and stops the processes it started
        try:
            head.wait(timeout=60)
        except subprocess.TimeoutExpired:
            os.killpg(head.pid, signal.SIGKILL)  # its own session: only what it started
            head.wait()
        mp.undo()
        shutil.rmtree(temp, ignore_errors=True)


def _exact(swept: list) -> list[tuple]:
    """Every case and every score field as text, so NaN equals NaN and 1e-17 does not pass."""
    return [(c, tuple(repr(v) for v in dataclasses.astuple(s))) for c, s in swept]


def test_line_accuracy_sweep_on_ray_equals_local_processes(ray_head, tmp_path):
    import ray

    local = line_accuracy.sweep(Context(out_dir=tmp_path, quick=True, workers=2, seed=3,
                                        progress=False))
    on_ray = line_accuracy.sweep(Context(out_dir=tmp_path, quick=True, seed=3, progress=False,
                                         ray_address=ray_head))
    assert ray.is_initialized() and ray.cluster_resources()["CPU"] == 2.0
    assert ray.get_runtime_context().gcs_address == ray_head
    assert len(local) == 12
    assert not [s for _, s in local + on_ray if isinstance(s, TaskError)]
    assert sum(s.matched for _, s in local) >= 9  # a real study: the joists are found
    assert _exact(on_ray) == _exact(local)


def test_a_mission_study_on_ray_equals_local_processes(ray_head, shared_run_cache):
    """The robustness study (the 200-world study of docs/results.md) at one world: the
    mission run on a Ray worker, against the same run made by a local process. The local
    run is the suite's (``experiments --quick`` makes it; the run cache hands it over), so
    only the Ray run is simulated here; on Ray nothing is reused."""
    from joistbt.experiments import missions, robustness

    draw, world = robustness.worlds(1, 0)[0]
    task = {"label": world.name, "world": world, "seed": draw.index,
            "time_limit_s": robustness.TIME_LIMIT_S}
    local = missions.run_world({**task, "run_cache": str(shared_run_cache)})
    on_ray = Context(out_dir=Path("."), seed=0, progress=False,
                     ray_address=ray_head).map(missions.run_world, [task], label="worlds")[0]
    assert not isinstance(on_ray, TaskError), on_ray
    assert local["outcome"] == draw.expected == "climbed"
    timing = {"cpu_time_s", "wall_time_s", "tick_overhead_ms", "planning_wall_s"}
    assert {k: v for k, v in on_ray.items() if k not in timing} == {
        k: v for k, v in local.items() if k not in timing}
