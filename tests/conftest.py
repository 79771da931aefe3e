"""Suite-wide set-up: one folder of finished mission runs shared by every pytest worker.

A mission run is deterministic, so the tests and the quick experiment that need the same
run (same mission, world, seed, settings and code: ``joistbt.experiments.run_cache``) make
it once; a worker that asks for a run another is making waits for it.

A suite started in the background (``make test &``, nohup, some CI runners) inherits an
ignored SIGINT, which its children would inherit too, and the tests that stop a run with
Ctrl-C would see nothing happen: the suite catches SIGINT again, so children start with
the default.
"""

from __future__ import annotations

import os
import signal

import pytest

RUN_CACHE_ENV = "JOISTBT_TEST_RUN_CACHE"

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(scope="session", autouse=True)
def shared_run_cache(tmp_path_factory: pytest.TempPathFactory):
    base = tmp_path_factory.getbasetemp()
    shared = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    os.environ[RUN_CACHE_ENV] = str(shared / "mission-runs")
    yield shared / "mission-runs"
