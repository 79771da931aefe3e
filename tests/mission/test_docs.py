"""docs/missions.md stays true: every YAML example loads, exports to XML that keeps BT.CPP's
rules and comes back the same, and the semantics table is the export's."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from btcpp_rules import rule_problems

from joistbt.mission import check_file
from joistbt.mission.btcpp import EXPORT_TABLE
from joistbt.mission.normal import mission_data
from joistbt.mission.spec import PY_TREES_ONLY

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "missions.md").read_text()
EXAMPLES = [e for e in re.findall(r"```yaml\n(.*?)```", DOC, re.S)
            if re.search(r"^(tree|subtrees):", e, re.M)]  # whole files, not fragments


def test_the_page_has_its_examples():
    assert len(EXAMPLES) >= 5


@pytest.mark.parametrize("index", range(len(EXAMPLES)))
def test_every_example_loads_exports_and_comes_back(tmp_path, index):
    path = tmp_path / f"example_{index}.yaml"  # lib/climb.yaml: the shipped library
    path.write_text(EXAMPLES[index])
    mission = check_file(path)
    from joistbt.mission.btcpp import mission_xml

    xml = mission_xml(mission)
    assert rule_problems(xml) == []
    back = path.with_suffix(".xml")
    back.write_text(xml)
    assert mission_data(check_file(back)) == mission_data(mission)
    if mission.tree is not None:
        mission.build()


def test_the_semantics_table_is_the_exports():
    section = DOC.split("## Semantics: one meaning in both formats")[1].split("\n## ")[0]
    rows = re.findall(r"^\| `([^`]+)` \| ([^|]+) \|", section, re.M)
    assert len(rows) >= 20
    for joistbt, btcpp in rows:
        btcpp = btcpp.strip()
        if btcpp == "refused":
            assert joistbt in PY_TREES_ONLY, joistbt
            continue
        node = re.match(r"`(\w+)", btcpp).group(1)
        key = joistbt.split(" ")[0] if joistbt.split(" ")[0] in EXPORT_TABLE else joistbt
        assert EXPORT_TABLE[key] == node, (joistbt, btcpp)
    covered = {j for j, _ in rows}
    assert set(PY_TREES_ONLY) <= covered
    assert {k for k in EXPORT_TABLE if " " not in k} <= {j.split(" ")[0] for j in covered}


def test_the_error_run_on_the_page_is_what_validate_prints(tmp_path, capsys, monkeypatch):
    from joistbt.cli import main

    source = DOC.split("where `bad_mission.yaml` (in any folder: `lib/climb.yaml` is the "
                       "shipped library) is\n\n```\n")[1]
    shown = DOC.split("$ joistbt validate bad_mission.yaml\n")[1].split("\n```")[0]
    (tmp_path / "bad_mission.yaml").write_text(source.split("```")[0])
    monkeypatch.chdir(tmp_path)
    assert main(["validate", "bad_mission.yaml"]) == 2
    assert capsys.readouterr().out.strip() == shown
    monkeypatch.chdir(ROOT)
    command = "$ joistbt validate cross_joist --set yaw_tolerance_deg=60 --set " \
              "crop_forward=12\n"
    shown = [line.strip() for line in DOC.split(command)[1].split("```")[0].splitlines()]
    assert main(command[2:].split()[1:]) == 2
    assert capsys.readouterr().out.splitlines() == [line for line in shown if line]


def test_the_btcpp_run_on_the_page_lists_every_export():
    """The check_all.py run shown under "BehaviorTree.CPP XML" covers what is shipped and
    every example here (its BT.CPP verdicts come from BT.CPP, which the suite has not)."""
    from joistbt.mission.shipped import missions_folder

    run = DOC.split("$ python tests/mission/btcpp_check/check_all.py")[1].split("```")[0]
    labels = [line.split(": ")[0] for line in run.splitlines()[2:] if ": OK " in line]
    shipped = sorted(p.relative_to(missions_folder()).as_posix()
                     for p in missions_folder().rglob("*.yaml"))
    assert labels == shipped + [f"docs/missions.md example {i + 1}"
                                for i in range(len(EXAMPLES))]
    total = len(shipped) + len(EXAMPLES)
    assert f"{total} of {total} exports load in BehaviorTree.CPP 4.10.0 ({len(shipped)} " \
           f"shipped files, {len(EXAMPLES)} doc examples)" in run
