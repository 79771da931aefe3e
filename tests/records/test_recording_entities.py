"""A recorded paper-test-1 run (up to the front legs' climb) read back with rerun's own
reader: every entity is there with as many rows as the run had ticks, frames, paired frames,
detections, trajectory samples, motions and status changes, on the simulation clock, with
the values the run itself reports; the static scene of a world with clutter; servo
temperatures from a short run on the co-simulation (the PyBullet simulator has none)."""

from __future__ import annotations

import dataclasses
import json
import math
import time
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pytest
import rerun as rr

from joistbt.locomotion import load_robot
from joistbt.mission import load_mission
from joistbt.recording import entities as E
from joistbt.recording import read_recording, summary_lines
from joistbt.recording.recorder import RerunRecorder, node_entity, servo_temperatures
from joistbt.recording.tree import blackboard_table, layout, leaf_reads, text_tree
from joistbt.runtime.session import RunSettings, run_mission
from joistbt.world import Clutter, load_world

ROOT = Path(__file__).resolve().parents[2]
TIME_LIMIT_S = 26.0  # walking up to the joist, squaring up to it, the front legs climbing

TICK_ENTITIES = (E.EST, E.TRUE, E.TRUE_LEGS, E.TORQUE, E.EST_JOIST, E.TREE_GRAPH, E.TREE_TEXT,
                 E.BLACKBOARD)
FRAME_ENTITIES = (E.CAMERA, E.DEPTH, E.CLOUD)
PAIRED_ENTITIES = (E.GRID_RAW, E.GRID_FILLED, E.GRID_LINES, E.LINES_3D)


class Recorded(NamedTuple):
    result: dict[str, Any]
    motions: list[Any]
    nodes: list[Any]
    rec: Any
    statuses: list[list[str]]  # every node's status after each tick, in the nodes' order
    wall0: float  # when the run started (s since the epoch)
    texts: list[tuple[str, str]]  # the tree's text and blackboard table after each tick


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """One recorded run, the motions the runner played and every node's status after each
    tick (seen independently, per tick), the tree's nodes and the recording read back."""
    path = tmp_path_factory.mktemp("rec") / "paper-test-1.rrd"
    motions: list = []
    nodes: list = []
    statuses: list[list[str]] = []
    texts: list[tuple[str, str]] = []

    def watch(executor) -> None:
        current = executor.context.runner.current
        if current is not None and (not motions or motions[-1] is not current):
            motions.append(current)
        if not nodes:
            nodes.extend(layout(executor.root))
        statuses.append([n.node.status.name for n in nodes])
        texts.append((text_tree(nodes), blackboard_table(nodes, leaf_reads(nodes))))

    settings = RunSettings(mission="cross_joist", world="paper-test-1",
                           time_limit_s=TIME_LIMIT_S, rrd_path=path, record_gif=False)
    wall0 = time.time()
    result = run_mission(settings, on_tick=watch).result
    return Recorded(result, motions, nodes, read_recording(path), statuses, wall0, texts)


def test_every_tick_entity_has_one_row_per_tick_on_the_simulation_clock(recorded):
    r, _, _, rec, *_ = recorded
    ticks = r["ticks"]
    assert ticks > 0.9 * TIME_LIMIT_S * 25  # 25 Hz
    for path in TICK_ENTITIES:
        e = rec.get(path)
        assert e.count == ticks, path
        assert e.ticks == list(range(1, ticks + 1)), path
        steps = [b - a for a, b in zip(e.times, e.times[1:], strict=False)]
        assert all(s == pytest.approx(0.04, abs=1e-6) for s in steps), path
        walls = e.log_times  # and on rerun's wall clock, when the tick happened
        assert None not in walls and walls == sorted(walls), path
        assert recorded.wall0 <= walls[0] and walls[-1] <= time.time(), path


def test_every_depth_frame_is_an_image_and_points_and_every_paired_one_a_grid(recorded):
    r, _, _, rec, *_ = recorded
    frames, unpaired = r["perception"]["frames"], r["perception"]["unpaired"]
    assert frames > 0.8 * TIME_LIMIT_S * 3  # 3 Hz
    for path in FRAME_ENTITIES:
        assert rec.get(path).count == frames, path
    for path in PAIRED_ENTITIES:
        assert rec.get(path).count == frames - unpaired, path
    fmt = rec.get(E.DEPTH).column("DepthImage:format")[0][0]
    assert (fmt["width"], fmt["height"]) == (320, 240)
    cloud = rec.get(E.CLOUD).column("Points3D:positions")
    assert all(0 < len(c) <= 40 * 30 for c in cloud)  # every 8th pixel each way
    assert rec.get(E.CAMERA).count == frames
    fx, _, _, _, fy, _, cx, cy, _ = rec.get(E.CAMERA).static["Pinhole:image_from_camera"][0]
    assert (cx, cy) == (159.5, 119.5) and fx == pytest.approx(228.5, abs=0.1)
    assert fy == pytest.approx(230.5, abs=0.1)  # the L515 at 320 x 240


def test_estimates_in_the_recording_are_the_runs(recorded):
    r, _, _, rec, *_ = recorded
    est = rec.get(E.ESTIMATE)
    assert est.count == r["perception"]["detections"] == len(r["estimates"]) > 0
    assert rec.get(E.DETECTED).count == est.count
    rows = sorted(zip(est.times, est.column("Scalars:scalars"), strict=True))
    for (stamp, values), logged in zip(rows, sorted(r["estimates"], key=lambda e: e["stamp"]),
                                       strict=True):
        assert stamp == pytest.approx(logged["stamp"], abs=0.01)  # at the capture stamp
        assert values[0] == pytest.approx(logged["distance_at_capture"], abs=1e-3)
        assert values[2] == pytest.approx(logged["height"], abs=1e-3)


def test_poses_match_the_runs_trajectory(recorded):
    r, _, _, rec, *_ = recorded
    traj = r["trajectory"]
    by_time = {}
    for path in (E.EST, E.TRUE):
        e = rec.get(path)
        by_time[path] = {round(t, 3): v[0] for t, v in
                         zip(e.times, e.column("Transform3D:translation"), strict=True)}
    for t, tx, ty, _, ex, ey, _ in traj:
        assert by_time[E.EST][round(t, 3)][:2] == pytest.approx([ex, ey], abs=2e-4)
        assert by_time[E.TRUE][round(t, 3)][:2] == pytest.approx([tx, ty], abs=2e-4)
    samples, due = [], 0.0  # the paths: a point at the first tick of every second
    for t in rec.get(E.EST).times:
        if t >= due:
            samples.append(round(t, 3))
            due = t + 1.0
    for path, pose in ((E.PATH_EST, E.EST), (E.PATH_TRUE, E.TRUE)):
        rows = rec.get(path)
        assert [round(t, 3) for t in rows.times] == samples, path
        last = rows.column("LineStrips3D:strips")[-1][0]
        assert len(last) == len(samples)
        for t, p in zip(samples, last, strict=True):
            assert p[:2] == pytest.approx(by_time[pose][t][:2], abs=1e-5)
    legs = rec.get(E.TRUE_LEGS).column("LineStrips3D:strips")[0]
    assert len(legs) == 6 and all(len(leg) == 4 for leg in legs)  # coxa, femur, knee, foot
    assert rec.get(E.EST_LEGS).count == 0  # drawn once, on the true body in a simulator


def test_planned_footholds_and_swings_one_row_per_motion(recorded):
    _, motions, _, rec, *_ = recorded
    assert [m.name for m in motions][-1] == "climb_front"  # walking, then climbing
    for path in (E.FOOTHOLDS, E.SWINGS):
        assert rec.get(path).count == len(motions), path
    holds = rec.get(E.FOOTHOLDS).column("Points3D:positions")
    swings = rec.get(E.SWINGS).column("LineStrips3D:strips")
    for m, h, s in zip(motions, holds, swings, strict=True):
        lifts = sum(int(((~m.contact[1:, k]) & m.contact[:-1, k]).sum()
                        + (not m.contact[0, k])) for k in range(6))
        assert len(h) == len(s) == lifts  # a foothold and a path per step of a foot
    said = [t[0] for t in rec.get(E.EVENTS).column("TextLog:text") if t[0].startswith("motion ")]
    assert said == [f"motion {m.name}: {len(h)} footholds, {m.duration:.1f} s"
                    for m, h in zip(motions, holds, strict=True)]


def test_tree_state_per_tick_and_each_nodes_status_changes(recorded):
    r, _, nodes, rec, *_ = recorded
    graph = rec.get(E.TREE_GRAPH)
    labels = [n.label for n in nodes]
    assert graph.column("GraphNodes:node_ids")[-1] == labels
    edges = graph.static["GraphEdges:edges"]
    assert len(edges) == len(nodes) - 1
    lanes = rec.under(E.TREE_NODES)
    assert len(lanes) == len(nodes)
    statuses = recorded.statuses
    assert len(statuses) == r["ticks"]
    for i, n in enumerate(nodes):  # a row at each tick the node's status changed, and only then
        changes = [(tick, s[i]) for tick, s in enumerate(statuses, start=1)
                   if tick == 1 or s[i] != statuses[tick - 2][i]]
        lane = lanes[node_entity(i, n.label)]
        assert list(zip(lane.ticks, [v[0] for v in lane.column("StateChange:state")],
                        strict=True)) == changes, n.label
    text = rec.get(E.TREE_TEXT).column("TextDocument:text")
    board = rec.get(E.BLACKBOARD).column("TextDocument:text")
    assert [(t[0], b[0]) for t, b in zip(text, board, strict=True)] == recorded.texts
    assert all(t[0].startswith("> CrossJoist [RUNNING]") for t in text[:-1])
    assert "`/perception/joist`" in board[-1][0] and "JoistWithin" in board[0][0]
    assert any("distance 0." in b[0] for b in board)  # the joist's estimate, once seen
    assert r["status"] == "FAILURE"  # the time limit stopped it mid-climb
    assert "> ClimbFront [RUNNING]" in text[-2][0]


def test_world_run_info_and_result(recorded):
    r, _, _, rec, *_ = recorded
    world = load_world("paper-test-1")
    assert len(rec.get(E.JOISTS).static["Boxes3D:half_sizes"]) == len(world.joists) == 1
    assert rec.get(E.CLUTTER).static.get("Boxes3D:half_sizes", []) == []  # none in this world
    assert rec.get(E.GOAL).static["LineStrips3D:strips"][0][0][0] == pytest.approx(world.goal_x)
    info = json.loads(rec.get(E.INFO).static["TextDocument:text"][0])
    assert info["world"] == "paper-test-1" and info["mission"] == "cross_joist"
    result = json.loads(rec.get(E.RESULT).column("TextDocument:text")[0][0])
    assert rec.get(E.RESULT).count == 1
    assert (result["status"], result["ticks"]) == (r["status"], r["ticks"])
    assert rec.get(E.TEMPERATURE).count == 0  # the simulator reports no temperatures
    texts = [t[0] for t in rec.get(E.EVENTS).column("TextLog:text")]
    assert "WalkStraight" in texts[0] and texts[-1].startswith("outcome stopped (FAILURE)")


def test_summary_from_the_recording_alone(recorded):
    r, _, _, rec, *_ = recorded
    text = "\n".join(summary_lines(rec))
    assert f"{r['ticks']} ticks" in text
    assert f"{r['perception']['frames']} depth frames" in text
    assert f"outcome: {r['outcome']} ({r['status']})" in text
    assert f"reason: {r['reason']}" in text
    first = r["estimates"][0]
    assert f"distance {first['distance_at_capture']:.3f} m" in text
    assert "faults: none" in text
    assert not math.isnan(rec.end_time)


def test_joists_clutter_and_goal_of_a_cluttered_world(tmp_path):
    """paper-test-1 has no clutter: the static scene of a world with both kinds, alone."""
    world = load_world("attic-three")
    box = Clutter("box", x=2.0, y=0.5, yaw=0.3, size=(0.2, 0.1, 0.05))
    world = dataclasses.replace(world, clutter=(*world.clutter, box))
    path = tmp_path / "scene.rrd"
    stream = rr.RecordingStream(E.APP_ID)
    stream.save(str(path))
    root = load_mission("cross_joist").build()
    RerunRecorder(stream, world=world, robot=load_robot(), root=root, backend=None,
                  info={"world": world.name}).start()
    stream.flush()
    stream.disconnect()
    rec = read_recording(path)
    joists = rec.get(E.JOISTS).static
    assert len(joists["Boxes3D:half_sizes"]) == len(world.joists) == 3
    for (cx, cy, cz), (hx, hy, hz), j in zip(joists["Boxes3D:centers"],
                                            joists["Boxes3D:half_sizes"], world.joists,
                                            strict=True):
        assert (cx, cy, cz) == pytest.approx((j.x, j.y, j.height / 2))
        assert (2 * hx, 2 * hy, 2 * hz) == pytest.approx((j.width, j.length, j.height))
    clutter = rec.get(E.CLUTTER).static
    cyl, box = world.clutter
    assert np.allclose(clutter["Boxes3D:half_sizes"],
                       [[cyl.radius, cyl.radius, cyl.height / 2], [s / 2 for s in box.size]])
    assert np.allclose(clutter["Boxes3D:centers"],
                       [[cyl.x, cyl.y, cyl.height / 2], [box.x, box.y, box.size[2] / 2]])
    assert clutter["Boxes3D:labels"] == ["cylinder", "box"]
    assert rec.get(E.GOAL).static["LineStrips3D:strips"][0][0][0] == pytest.approx(world.goal_x)
    assert all(e.count == 0 for e in rec.entities.values())  # nothing on the clock yet


def test_servo_temperatures_one_row_per_tick_on_the_real_robots_code_path(tmp_path):
    """The PyBullet simulator has no thermal model (no temperature rows above); on the
    Dynamixel backend, here the co-simulation's servos, a paper-test-1 recording has the 18
    temperatures the backend read at every tick."""
    path = tmp_path / "cosim.rrd"
    robot = load_robot()
    temps: list = []

    def watch(executor) -> None:
        temps.append(servo_temperatures(executor.backend, robot))

    r = run_mission(RunSettings(mission="cross_joist", world="paper-test-1", backend="cosim",
                                time_limit_s=1.0, rrd_path=path, record_gif=False),
                    on_tick=watch).result
    rec = read_recording(path)
    rows = rec.get(E.TEMPERATURE)
    assert len(temps) == r["ticks"] > 0 and None not in temps
    assert rows.count == rec.get(E.TORQUE).count == r["ticks"]
    assert rows.ticks == list(range(1, r["ticks"] + 1))
    assert rows.column("Scalars:scalars") == temps
    assert all(20.0 <= t <= 75.0 for row in temps for t in row)  # deg C, below the limit
    assert rec.get(E.TEMPERATURE).static["SeriesLines:names"] == list(robot.joint_names)
