"""Every shipped mission (joistbt/missions/) is valid against the real behaviour registry
and the schema."""

from __future__ import annotations

from pathlib import Path

import jsonschema
import py_trees
import pytest
import yaml

from joistbt.behaviours.registry import default_registry
from joistbt.mission import check_file, load_mission
from joistbt.mission.schema import mission_schema

TREES = Path(__file__).resolve().parents[2] / "joistbt" / "missions"
FILES = sorted(TREES.rglob("*.yaml"))


def test_there_are_trees():
    names = {p.relative_to(TREES).as_posix() for p in FILES}
    assert {"cross_joist.yaml", "traverse_attic.yaml", "patrol.yaml", "lib/climb.yaml"} <= names


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.relative_to(TREES).as_posix())
def test_tree_file_is_valid(path):
    mission = check_file(path, registry=default_registry())
    validator = jsonschema.Draft7Validator(mission_schema(default_registry()))
    errors = [f"{'/'.join(map(str, e.absolute_path))}: {e.message}"
              for e in validator.iter_errors(yaml.safe_load(path.read_text()))]
    assert errors == []
    if mission.tree is not None:
        assert isinstance(mission.build(), py_trees.behaviour.Behaviour)


def test_cross_joist_carries_the_reports_numbers():
    mission = load_mission(TREES / "cross_joist.yaml")
    assert mission.name == "cross_joist"
    p = mission.parameters
    assert (p["approach_distance"], p["max_climb_height"], p["min_line_height"],
            p["yaw_tolerance_deg"], p["crop_forward"]) == (0.55, 0.14, 0.05, 2.0, 1.0)
    root = mission.build()
    leaves = {b.name: b for b in root.iterate() if not b.children}
    assert leaves["JoistWithin"].params["distance_m"] == 0.55
    assert leaves["JoistClimbable"].params["max_height_m"] == 0.14
    assert leaves["AlignYaw"].params["tolerance_deg"] == 2.0
    assert leaves["BackUpToSee"].params["max_m"] == 0.3
    never = load_mission(TREES / "cross_joist.yaml", overrides={"back_up_m": "0"})
    assert next(b for b in never.build().iterate() if b.name == "BackUpToSee").params["max_m"] == 0
    over = load_mission(TREES / "cross_joist.yaml", overrides={"approach_distance": "0.6"})
    near = next(b for b in over.build().iterate() if b.name == "JoistWithin")
    assert near.params["distance_m"] == 0.6


def test_cross_joist_shape():
    root = load_mission(TREES / "cross_joist.yaml").build()
    assert isinstance(root, py_trees.composites.Sequence) and root.memory is False
    update, task = root.children
    assert update.name == "UpdatePerception"
    walk, decide = task.children
    assert (walk.name, walk.memory) == ("WalkUntilNear", False)
    assert [c.name for c in walk.children] == ["JoistWithin", "WalkStraight"]
    sidestep, climb = (c.children[0] for c in decide.children)
    order = [b.name for b in climb.children]
    assert order == ["JoistClimbable", "AlignYaw", "BackUpToSee", "wait_for_fresh_map (subtree)",
                     "ApproachJoist", "AlignYaw", "RoomOrRefuse", "ClimbFront",
                     "wait_for_fresh_map (subtree)", "ClimbMiddle", "ClimbBack", "SetOutcome"]
    room, refuse = climb.children[6].children
    assert room.name == "RoomBeyondJoist" and room.params["min_gap_m"] == 0.5
    assert refuse.children[0].params == {"outcome": "refused"}
    assert [b.name for b in sidestep.children] == ["Inverter", "SidestepUntilClear",
                                                   "SetOutcome"]
    assert climb.children[-1].params == {"outcome": "climbed"}
    assert sidestep.children[-1].params == {"outcome": "sidestepped"}


def test_real_leaves_refuse_negative_distances_and_heights_the_camera_cannot_see(tmp_path):
    from joistbt.errors import SourceError

    path = tmp_path / "m.yaml"
    path.write_text("tree:\n  sequence:\n    memory: true\n    children:\n"
                    "      - JoistClimbable: {max_height_m: 2.0}\n"
                    "      - Sidestep: {distance_m: -0.5}\n"
                    "      - WalkStraight: {stride_m: 0.5}\n")
    with pytest.raises(SourceError) as info:
        load_mission(path)
    msgs = [str(p).replace(str(tmp_path) + "/", "") for p in info.value.problems]
    assert len(msgs) == 3
    assert msgs[0].startswith("m.yaml:5:40: at tree/sequence/JoistClimbable: "
                              "JoistClimbable.max_height_m: expected a value <= ")
    assert msgs[0].endswith(", found 2.0")
    assert msgs[1] == ("m.yaml:6:32: at tree/sequence/Sidestep: Sidestep.distance_m: "
                       "expected a value >= 0.0, found -0.5")
    assert msgs[2].startswith("m.yaml:7:34: at tree/sequence/WalkStraight: "
                              "WalkStraight.stride_m: expected a value <= ")


def test_the_patrol_crosses_at_two_headings_with_one_subtree():
    mission = load_mission(TREES / "patrol.yaml")
    assert mission.subtrees["cross_at"].parameters["heading_deg"].type == "number"
    crossings = mission.build().children[1]
    headings = [next(b for b in call.iterate() if b.name == "TurnToHeading").params
                ["heading_deg"] for call in crossings.children]
    assert [c.name for c in crossings.children] == ["Ahead (subtree)", "ToTheLeft (subtree)"]
    assert headings == [0.0, 90.0]
