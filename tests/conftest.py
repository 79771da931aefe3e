"""Suite-wide set-up: one folder of finished mission runs shared by every pytest worker.

A mission run is deterministic, so the tests and the quick experiment that need the same
run (same mission, world, seed, settings and code: ``joistbt.experiments.run_cache``) make
it once; a worker that asks for a run another is making waits for it.
"""

from __future__ import annotations

import os

import pytest

RUN_CACHE_ENV = "JOISTBT_TEST_RUN_CACHE"


@pytest.fixture(scope="session", autouse=True)
def shared_run_cache(tmp_path_factory: pytest.TempPathFactory):
    base = tmp_path_factory.getbasetemp()
    shared = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    os.environ[RUN_CACHE_ENV] = str(shared / "mission-runs")
    yield shared / "mission-runs"
