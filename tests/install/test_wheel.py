"""The built wheel, installed into a fresh venv, run from an empty folder outside the
repository: the commands a newcomer types first work and write nothing outside ./out.

The wheel is built from a copy of the source tree (so the checkout gets no build/ or
egg-info) and installed with pip into a venv made for this test. Its third-party
dependencies are the project venv's own packages, linked in by a ``.pth`` file with joistbt's
editable install left out: the test checks what the wheel ships (package data, backends,
entry points), not the package index, and needs no network. ``import joistbt`` in the
fresh venv must resolve to the wheel's copy, and its code hash must equal the checkout's:
the wheel ships every source file, and its runs and the suite's are the same runs, shared
through the suite's run cache (the default run is paper-test-1's, the quick experiment's
are the paper tests' and the Ray test's).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import time
from pathlib import Path

import pytest

from joistbt.experiments.missions import mission_path
from joistbt.experiments.run_cache import cached, code_hash, run_key

ROOT = Path(__file__).resolve().parents[2]
SKIP_COPY = shutil.ignore_patterns(".git", ".venv", "out", "build", "dist", "*.egg-info",
                                   "__pycache__", ".pytest_cache", ".mypy_cache", ".ruff_cache")
OWN = ("joistbt", "__editable__", "_joistbt")  # the project's own install in .venv


def _deps_view(target: Path) -> Path:
    """A folder of links to every package in the project venv except joistbt itself."""
    site = Path(sysconfig.get_paths()["purelib"])
    target.mkdir()
    for entry in site.iterdir():
        if entry.name.startswith(OWN) or entry.suffix == ".pth":
            continue
        (target / entry.name).symlink_to(entry)
    return target


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> dict:
    base = tmp_path_factory.mktemp("install")
    src = base / "src"
    shutil.copytree(ROOT, src, ignore=SKIP_COPY, symlinks=True)
    dist = base / "dist"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps",
                    "--no-build-isolation", "-w", str(dist), str(src)], check=True,
                   capture_output=True, cwd=base)
    wheels = sorted(dist.glob("joistbt-*.whl"))
    assert len(wheels) == 1, wheels
    venv = base / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "-q",
                    "--no-deps", str(wheels[0])], check=True, capture_output=True)
    venv_site = Path(subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True, capture_output=True, text=True).stdout.strip())
    (venv_site / "_project_deps.pth").write_text(f"{_deps_view(base / 'deps')}\n")
    shutil.rmtree(src)
    home, tmp, empty = base / "home", base / "tmp", base / "empty"
    for folder in (home, tmp, empty):
        folder.mkdir()
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("PYTHON", "VIRTUAL_ENV", "JOISTBT"))}
    env.update(HOME=str(home), TMPDIR=str(tmp), PATH=f"{venv / 'bin'}:{env.get('PATH', '')}",
               MPLBACKEND="Agg", OPENBLAS_NUM_THREADS="1")
    return {"venv": venv, "python": python, "site": venv_site, "env": env, "cwd": empty,
            "home": home, "tmp": tmp}


def joistbt(installed: dict, *args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([str(installed["venv"] / "bin" / "joistbt"), *args],
                          cwd=installed["cwd"], env=installed["env"], capture_output=True,
                          text=True, timeout=timeout)


def _files(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())


def test_the_wheel_is_what_runs_and_ships_every_source_file(installed):
    probe = subprocess.run(
        [str(installed["python"]), "-c",
         "import json, joistbt, joistbt_pybullet, joistbt_dynamixel\n"
         "from joistbt.experiments.missions import mission_path\n"
         "from joistbt.experiments.run_cache import code_hash, run_key\n"
         "print(json.dumps([joistbt.__file__, joistbt_pybullet.__file__,"
         " joistbt_dynamixel.__file__, code_hash(),"
         " run_key(mission_path(), 'paper-test-1', 0, {}, 400.0)]))"],
        cwd=installed["cwd"], env=installed["env"], capture_output=True, text=True, check=True)
    *files, digest, key = json.loads(probe.stdout)
    for file in files:
        assert Path(file).is_relative_to(installed["site"]), file
    assert digest == code_hash()
    # the wheel's quick experiment asks for the runs the suite made (its own copy of the
    # mission and worlds, read from site-packages, keyed the same)
    assert key == run_key(mission_path(), "paper-test-1", 0, {}, 400.0)


def test_missions_validate_and_dump_by_name(installed):
    listed = joistbt(installed, "missions")
    assert listed.returncode == 0, listed.stderr
    names = [line.split()[0] for line in listed.stdout.splitlines()]
    assert names == ["cross_joist", "patrol", "traverse_attic", "lib/climb"]
    checked = joistbt(installed, "validate")
    assert checked.returncode == 0, checked.stderr
    assert checked.stdout.count(": ok (") == 4
    assert "traverse_attic.yaml: ok (mission 'traverse_attic')" in checked.stdout
    dumped = joistbt(installed, "dump", "cross_joist")
    assert dumped.returncode == 0, dumped.stderr
    assert "ClimbFront" in dumped.stdout and "SidestepUntilClear" in dumped.stdout


def test_the_default_run_climbs_as_the_checkout_does(installed, shared_run_cache):
    run = joistbt(installed, "run", "--result", "out/run.json")
    assert run.returncode == 0, run.stdout + run.stderr
    assert "outcome: climbed (SUCCESS)" in run.stdout
    assert "Traceback" not in run.stdout + run.stderr
    result = json.loads((installed["cwd"] / "out" / "run.json").read_text())
    assert (result["mission"], result["world"], result["outcome"]) == (
        "cross_joist", "paper-test-1", "climbed")
    assert result["joists"][0]["crossed"] is True
    # The default run is the suite's paper-test-1 run (the same code, mission file, world,
    # seed and settings): it joins the run cache, so the checkout's paper test and quick
    # experiment read it instead of simulating it again; when the checkout made it first,
    # the two must be the same run, to the last trajectory sample.
    key = run_key(mission_path(), "paper-test-1", 0, {}, 400.0)
    checkout = cached(shared_run_cache, key, lambda: result)
    assert _run_facts(checkout) == _run_facts(result)


WALL_CLOCK = ("wall_time_s", "tick_overhead_ms", "planning_wall_s", "backend_timing_s")


def _run_facts(result: dict) -> dict:
    """A result without what the wall clock decides (how busy the machine was)."""
    facts = {k: v for k, v in result.items() if k not in WALL_CLOCK}
    facts["perception"] = {k: v for k, v in result["perception"].items()
                           if k != "detect_wall_s"}
    return facts


def test_the_attic_mission_runs_by_name_in_a_named_world(installed):
    run = joistbt(installed, "run", "traverse_attic", "--world", "attic-three",
                  "--time-limit", "15", "--result", "out/attic.json")
    result = json.loads((installed["cwd"] / "out" / "attic.json").read_text())
    assert (result["mission"], result["world"], result["outcome"]) == (
        "traverse_attic", "attic-three", "stopped")
    assert result["reason"] == "time limit 15 s reached"
    assert run.returncode == 1, run.stdout + run.stderr
    assert "Traceback" not in run.stdout + run.stderr


def test_the_quick_experiments_write_their_page_under_out(installed, shared_run_cache):
    start = time.monotonic()
    done = joistbt(installed, "experiments", "--quick", "--no-progress", "--workers", "1",
                   "--reuse-runs", str(shared_run_cache), timeout=900)
    assert done.returncode == 0, done.stdout + done.stderr
    page = (installed["cwd"] / "out" / "results.md").read_text()
    assert "- command: `joistbt experiments --workers 1 --quick`\n" in page
    assert (installed["cwd"] / "out" / "img" / "results" / "robustness.png").is_file()
    assert time.monotonic() - start < 900


def test_nothing_is_written_outside_out(installed):
    """Runs last in this module (pytest keeps a module's order): every command above ran."""
    outside = [f for f in _files(installed["cwd"]) if not f.startswith("out/")]
    assert outside == []
    # matplotlib's font cache (~/.cache/matplotlib, the XDG cache) is the only file in HOME
    assert [f for f in _files(installed["home"]) if not f.startswith(".cache/matplotlib/")] == []
    assert _files(installed["tmp"]) == []
