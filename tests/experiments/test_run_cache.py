"""The run cache: one key for everything that decides a run, each run made once."""

from __future__ import annotations

import dataclasses
import shutil
import sys
from pathlib import Path

from joistbt.experiments import integrated
from joistbt.experiments.base import Context
from joistbt.experiments.missions import mission_path
from joistbt.experiments.paper_tests import detector_for
from joistbt.experiments.run_cache import cached, run_key
from joistbt.world import load_world

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "mission_runs"))
from mission_helpers import CROSS_JOIST


def test_the_key_changes_with_everything_that_decides_a_run():
    w = load_world("paper-test-1")
    base = run_key(mission_path(), w, 0, {}, 400.0)
    assert run_key(mission_path(), "paper-test-1", 0, {}, 400.0) == base  # name or World
    others = {run_key(mission_path(), w, 1, {}, 400.0),
              run_key(mission_path(), w, 0, {"crop_forward": 3.0}, 400.0),
              run_key(mission_path(), w, 0, {}, 300.0),
              run_key(mission_path(), dataclasses.replace(w, latency_s=2.0), 0, {}, 400.0),
              run_key(mission_path().parent / "traverse_attic.yaml", w, 0, {}, 400.0)}
    assert base not in others and len(others) == 5


def test_a_world_counts_by_its_contents_not_the_file_it_was_read_from(tmp_path):
    # a wheel installs the built-in worlds elsewhere: its quick experiment asks for the runs
    # the checkout's paper tests made (tests/install/test_wheel.py)
    builtin = load_world("paper-test-1")
    copy = load_world(shutil.copy(builtin.source, tmp_path / "paper-test-1.yaml"))
    assert copy.source != builtin.source
    assert (run_key(mission_path(), copy, 0, {}, 400.0)
            == run_key(mission_path(), "paper-test-1", 0, {}, 400.0))


def test_a_run_is_computed_once_and_then_read(tmp_path):
    calls = []

    def compute():
        calls.append(1)
        return {"status": "SUCCESS", "sim_time_s": 12.5}

    first = cached(tmp_path, "k", compute)
    again = cached(tmp_path, "k", compute)
    assert first == again == {"status": "SUCCESS", "sim_time_s": 12.5} and calls == [1]
    assert cached(None, "k", compute) == first and calls == [1, 1]  # no folder, no cache


def test_the_quick_experiment_and_the_paper_tests_ask_for_the_same_runs(tmp_path):
    # what makes the suite run paper-test-1 and -7 once for both (tests/conftest.py)
    ctx = Context(out_dir=tmp_path, quick=True, run_cache=tmp_path)
    tasks = integrated._tasks(ctx, integrated._runs(ctx))
    assert CROSS_JOIST.read_bytes() == mission_path().read_bytes()
    for task in tasks:
        name = task["world"].name
        assert task["detector"] == detector_for(name), name
        assert (run_key(mission_path(), task["world"], 0, task["detector"], 400.0)
                == run_key(CROSS_JOIST, task["world"], 0, detector_for(name), 400.0))
