"""The missions shipped in the package: found by name from any folder, listed by
``joistbt missions``, their library included from any folder, packaged in the wheel."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from joistbt.cli import main
from joistbt.errors import JoistbtError
from joistbt.mission import check_file, load_mission
from joistbt.mission.shipped import (
    description,
    library_folder,
    mission_file,
    missions_folder,
    shipped_missions,
)

ROOT = Path(__file__).resolve().parents[2]
NAMES = ["cross_joist", "patrol", "traverse_attic"]


def test_the_shipped_missions_are_the_packages_files():
    assert missions_folder() == ROOT / "joistbt" / "missions"
    assert library_folder() == ROOT / "joistbt" / "missions" / "lib"
    assert shipped_missions() == NAMES


def test_a_name_is_a_shipped_mission_and_a_path_stays_a_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "cross_joist.yaml").write_text("tree: UpdatePerception\n")
    assert mission_file("cross_joist") == missions_folder() / "cross_joist.yaml"
    assert mission_file("cross_joist.yaml") == Path("cross_joist.yaml")
    assert mission_file("./patrol") == Path("./patrol")
    assert mission_file(Path("sub/m.xml")) == Path("sub/m.xml")
    (tmp_path / "plain").write_text("tree: UpdatePerception\n")
    assert mission_file("plain") == Path("plain")  # a suffix-less file that exists


def test_an_unknown_name_says_which_are_shipped():
    with pytest.raises(JoistbtError) as info:
        mission_file("cross_jiost")
    assert str(info.value) == (
        "no shipped mission 'cross_jiost'; did you mean 'cross_joist'? (shipped: cross_joist, "
        "patrol, traverse_attic; `joistbt missions` lists them; or give a .yaml or .xml file)")


def test_missions_load_by_name_from_another_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name in NAMES:
        assert load_mission(name).name == name
    assert description(missions_folder() / "cross_joist.yaml") == (
        "Approach the closest joist, then climb over it or sidestep past it.")


def test_joistbt_missions_lists_name_and_description(capsys):
    assert main(["missions"]) == 0
    assert capsys.readouterr().out.splitlines() == [
        "cross_joist          Approach the closest joist, then climb over it or sidestep past it.",
        "patrol               Cross the joist ahead, then the one to the left, each at its own "
        "heading.",
        "traverse_attic       Walk to the goal line, climbing low joists and going around high "
        "ones.",
        "lib/climb (library)  Climbing over a joist, stage by stage, and getting past one too "
        "high to climb.",
    ]
    assert main(["missions", "--paths"]) == 0
    assert capsys.readouterr().out.splitlines()[1] == \
        f"{'':20} {missions_folder() / 'cross_joist.yaml'}"


def test_validate_and_dump_without_a_file_take_the_shipped_missions(tmp_path, monkeypatch,
                                                                    capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["validate"]) == 0
    folder = missions_folder()
    assert capsys.readouterr().out.splitlines() == [
        f"{folder / 'cross_joist.yaml'}: ok (mission 'cross_joist')",
        f"{folder / 'lib' / 'climb.yaml'}: ok (library of 3 subtrees)",
        f"{folder / 'patrol.yaml'}: ok (mission 'patrol')",
        f"{folder / 'traverse_attic.yaml'}: ok (mission 'traverse_attic')",
    ]
    assert main(["dump", "--format", "ascii"]) == 0
    assert capsys.readouterr().out.splitlines()[0] == "[-] CrossJoist"
    assert main(["convert", "patrol", "p.xml"]) == 0
    assert list(tmp_path.iterdir()) == [tmp_path / "p.xml"]


def test_a_mission_in_any_folder_includes_the_shipped_library(tmp_path):
    mission = tmp_path / "m.yaml"
    mission.write_text("include: [lib/climb.yaml]\ntree:\n  sequence:\n    memory: true\n"
                       "    children:\n      - subtree: climb_over\n")
    assert library_folder() / "climb.yaml" in check_file(mission).files
    (tmp_path / "lib").mkdir()  # a library beside the mission comes first
    (tmp_path / "lib" / "climb.yaml").write_text("subtrees:\n  climb_over: UpdatePerception\n")
    assert check_file(mission).files == [tmp_path / "lib" / "climb.yaml", mission]


def test_only_library_files_are_found_in_the_package(tmp_path):
    mission = tmp_path / "m.yaml"
    mission.write_text("include: [cross_joist.yaml]\ntree: UpdatePerception\n")
    with pytest.raises(JoistbtError) as info:
        check_file(mission)
    assert str(info.value) == (f"{mission}:1:11: expected a mission file to include, found no "
                               f"file {tmp_path / 'cross_joist.yaml'}")


def test_the_wheel_carries_the_missions():
    if sys.version_info < (3, 11):
        pytest.skip("tomllib is Python 3.11+")
    import tomllib

    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    patterns = data["tool"]["setuptools"]["package-data"]["joistbt"]
    shipped = {p.relative_to(ROOT / "joistbt").as_posix()
               for p in missions_folder().rglob("*.yaml")}
    assert all(any(Path(f).match(p) for p in patterns) for f in shipped), (shipped, patterns)
