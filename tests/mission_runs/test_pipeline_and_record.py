"""The perception pipeline (pairing, compensation, holding, the blind zone) on a scripted
backend and detector, and the run record's files (tick log per line, result contract)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np
import pytest
from py_trees.common import Status

from joistbt.perception import JoistEstimate
from joistbt.perception.camera import CameraIntrinsics, CameraMount, DepthFrame
from joistbt.perception.placement import in_corridor
from joistbt.pose import Pose2D, StampedPose
from joistbt.record import TickLog, result_json, true_near_face
from joistbt.runtime.execution import RunReport
from joistbt.runtime.pipeline import PerceptionPipeline


def edge(x: float, half: float = 0.4, y: float = 0.0, stamp: float = 0.0) -> JoistEstimate:
    """A joist square to the heading with its near edge x m ahead."""
    return JoistEstimate.from_edge(np.array([x, y + half]), np.array([x, y - half]), 0.10, 0.04,
                                   stamp)


@dataclass
class ScriptBackend:
    """Frames by hand; the robot walks at ``speed`` m/s along +X (see ScriptEstimator)."""

    t: float = 0.0
    speed: float = 0.1
    odo_period: float = 0.2
    frame: DepthFrame | None = None
    odo_on: bool = True

    def now(self) -> float:
        return self.t

    def depth_frame(self) -> DepthFrame | None:
        return self.frame

    def capture(self, stamp: float) -> None:
        self.frame = DepthFrame(stamp, np.zeros((2, 2), np.float32),
                                CameraIntrinsics.from_fov(2, 2))


@dataclass
class ScriptEstimator:
    """The state estimator's face to the pipeline, scripted from the backend's clock: a pose
    every ``odo_period`` s (none while ``odo_on`` is False), kept from when it is first read,
    as the control loop's estimator keeps its stream; the camera at its mount."""

    backend: ScriptBackend
    history: list[StampedPose] = field(default_factory=list)

    def latest(self) -> StampedPose | None:
        b = self.backend
        if b.odo_on:
            stamp = math.floor(b.t / b.odo_period + 1e-9) * b.odo_period
            if not self.history or stamp > self.history[-1].stamp:
                self.history.append(StampedPose(stamp, Pose2D(b.speed * stamp, 0.0, 0.0)))
        return self.history[-1] if self.history else None

    def camera_pose(self, frame: DepthFrame) -> np.ndarray:
        return CameraMount().transform()


@dataclass
class ScriptDetector:
    """Returns the queued estimates, one per analysed frame."""

    queue: list = field(default_factory=list)

    def analyse(self, points, stamp):
        est = self.queue.pop(0) if self.queue else None
        return SimpleNamespace(estimate=est)


@dataclass
class ScriptMultiDetector:
    """Returns the queued lists of estimates (every joist one frame shows, closest first)."""

    queue: list = field(default_factory=list)

    def analyse(self, points, stamp):
        ests = tuple(self.queue.pop(0)) if self.queue else ()
        return SimpleNamespace(estimate=ests[0] if ests else None, estimates=ests)


@pytest.fixture(autouse=True)
def no_points(monkeypatch):
    # The scripted frames carry no real depth: skip the cloud conversion.
    monkeypatch.setattr("joistbt.perception.depth_to_points",
                        lambda frame, pose: np.zeros((0, 3)))


def step(backend, pipeline, dt=0.04, until=None):
    state = None
    end = until if until is not None else backend.t + dt
    while backend.t < end - 1e-9:
        backend.t += dt
        state = pipeline.update()
    return state


def test_a_frame_is_paired_and_its_estimate_moved_by_odometry_since_capture():
    backend, det = ScriptBackend(), ScriptDetector([edge(1.0)])
    pipe = PerceptionPipeline(backend, det, ScriptEstimator(backend), CameraMount())
    step(backend, pipe, until=1.0)  # odometry history from 0 s
    backend.capture(stamp=0.6)  # captured at 0.6 s (x = 0.06), delivered at 1.0 s
    state = pipe.update()
    assert state.new_frame and state.paired
    assert state.stamp == pytest.approx(0.6) and state.age_s == pytest.approx(0.4)
    # seen 1.0 m ahead from x 0.06; odometry now says x 0.10: 0.96 m ahead
    assert state.joist.distance == pytest.approx(0.96)
    step(backend, pipe, until=2.0)  # no new frame: the same estimate, moved on
    state = pipe.state
    assert not state.new_frame and state.joist.distance == pytest.approx(1.0 - (0.2 - 0.06))
    assert pipe.stats.frames == 1 and pipe.stats.detections == 1


def test_a_frame_without_odometry_within_02_s_is_not_used():
    backend, det = ScriptBackend(), ScriptDetector([edge(1.0)])
    pipe = PerceptionPipeline(backend, det, ScriptEstimator(backend))
    backend.t = 5.0
    step(backend, pipe)  # odometry only from 5 s on
    backend.capture(stamp=4.0)
    state = pipe.update()
    assert state.new_frame and not state.paired and state.joist is None
    assert state.paired_age_s == math.inf and det.queue  # the detector never ran
    assert pipe.stats.unpaired == 1


def test_a_missed_detection_keeps_the_last_estimate_for_hold_s_then_drops_it():
    backend, det = ScriptBackend(speed=0.0), ScriptDetector([edge(1.2), None, None])
    pipe = PerceptionPipeline(backend, det, ScriptEstimator(backend), hold_s=3.0)
    step(backend, pipe, until=1.0)
    backend.capture(0.9)
    assert pipe.update().joist is not None
    step(backend, pipe, until=3.0)
    backend.capture(2.9)  # 2.0 s after the detection: still held
    assert pipe.update().joist is not None
    step(backend, pipe, until=4.5)
    backend.capture(4.4)  # 3.5 s after: dropped
    assert pipe.update().joist is None


def test_a_joist_in_the_blind_zone_stays_the_closest_until_forgotten():
    backend, det = ScriptBackend(speed=0.0), ScriptDetector([edge(0.6), None, edge(1.5)])
    pipe = PerceptionPipeline(backend, det, ScriptEstimator(backend), hold_s=1.0)
    assert pipe.view_near_x == pytest.approx(0.25 + 0.35 * math.tan(math.radians(47.5)))
    step(backend, pipe, until=1.0)
    backend.capture(0.9)
    assert pipe.update().joist.distance == pytest.approx(0.6)
    step(backend, pipe, until=5.0)
    backend.capture(4.9)  # nothing seen 4 s later, but 0.6 m is inside the blind zone
    assert pipe.update().joist.distance == pytest.approx(0.6)
    step(backend, pipe, until=6.0)
    backend.capture(5.9)  # a farther joist: the near one is still the closest
    assert pipe.update().joist.distance == pytest.approx(0.6)
    pipe.forget()
    assert pipe.update().joist is None


def test_an_unseeable_joist_beside_the_path_is_held_but_gives_way_to_a_new_one():
    backend = ScriptBackend(speed=0.0)
    det = ScriptDetector([edge(0.6, half=0.2, y=0.8), None, edge(1.3), edge(1.3)])
    pipe = PerceptionPipeline(backend, det, ScriptEstimator(backend), hold_s=1.0)
    step(backend, pipe, until=1.0)
    backend.capture(0.9)
    assert pipe.update().joist is not None
    step(backend, pipe, until=3.0)
    backend.capture(2.9)  # out of every frame's view: a miss says nothing, it is kept
    assert pipe.update().joist.distance == pytest.approx(0.6)
    step(backend, pipe, until=4.0)
    backend.capture(3.9)  # not across the path: a new joist ahead, once confirmed, replaces it
    assert pipe.update().joist.distance == pytest.approx(0.6)
    step(backend, pipe, until=4.4)
    backend.capture(4.3)
    assert pipe.update().joist.distance == pytest.approx(1.3)


def yawed(x: float, yaw_deg: float, stamp: float = 0.0) -> JoistEstimate:
    """A joist whose near edge passes through (x, 0) at ``yaw_deg`` to the heading's normal."""
    d = 0.2 * np.array([math.sin(math.radians(yaw_deg)), -math.cos(math.radians(yaw_deg))])
    return JoistEstimate.from_edge(np.array([x, 0.0]) - d, np.array([x, 0.0]) + d, 0.10, 0.04,
                                   stamp)


def test_a_single_frame_far_from_the_held_joist_is_not_kept_until_the_next_confirms_it():
    # 1 m, 2 deg; one frame reads the joist's end as a line along the heading (89 deg) and
    # is ignored; the next agrees with the held joist; two frames 0.2 m nearer switch
    backend = ScriptBackend(speed=0.0)
    det = ScriptDetector([yawed(1.0, 2.0), yawed(0.9, -89.0), yawed(1.01, 1.0),
                          yawed(0.8, 1.0), yawed(0.8, 1.5)])
    pipe = PerceptionPipeline(backend, det, ScriptEstimator(backend), hold_s=3.0)
    seen = []
    for k in range(5):
        step(backend, pipe, until=1.0 + 0.4 * k)
        backend.capture(0.9 + 0.4 * k)
        seen.append(round(pipe.update().joist.distance, 2))
    assert seen == [1.0, 1.0, 1.01, 1.01, 0.8]
    assert pipe.stats.detections == 5 and pipe.stats.unconfirmed == 1


def test_after_a_climb_the_next_joist_comes_from_the_tracks_though_no_frame_shows_it():
    # joists at world x 0.8, 1.4 and 2.0 m, 0.6 m on centre; the robot walks at 0.1 m/s
    backend = ScriptBackend(speed=0.1)
    # captured on the odometry's stamps (0.2 s apart), so that each pairs exactly
    det = ScriptMultiDetector([[edge(0.8 - 0.08), edge(1.4 - 0.08)],
                               [edge(0.8 - 0.12), edge(1.4 - 0.12)],
                               [edge(2.0 - 0.98)], [edge(2.0 - 1.02)]])
    pipe = PerceptionPipeline(backend, det, ScriptEstimator(backend), hold_s=3.0)
    for t in (1.0, 1.4):
        step(backend, pipe, until=t)
        backend.capture(t - 0.2)
        state = pipe.update()
    assert [tr.seen for tr in state.tracks] == [2, 2] and state.track_id == 1
    step(backend, pipe, until=9.0)  # x 0.9: the first joist climbed
    pipe.forget()
    state = pipe.update()
    # 0.5 m ahead, inside the blind zone: known from the frames before the climb
    assert state.track_id == 2 and state.joist.distance == pytest.approx(0.5)
    assert pipe.view_near_x + pipe.blind_margin_m > 0.5
    for t in (10.0, 10.4):  # frames show only the joist beyond: the blind one stays
        step(backend, pipe, until=t)
        backend.capture(t - 0.2)
        state = pipe.update()
    assert state.track_id == 2 and state.joist.distance == pytest.approx(1.4 - 1.04)
    assert [(tr.id, tr.crossed) for tr in state.tracks] == [(1, True), (2, False), (3, False)]
    step(backend, pipe, until=14.0)  # x 1.4: the second climbed, the third comes next
    pipe.forget()
    assert pipe.update().track_id == 3
    assert pipe.state.joist.distance == pytest.approx(0.6)


def test_the_held_joist_keeps_the_width_its_frames_measured_when_a_frame_finds_none():
    from dataclasses import replace

    backend = ScriptBackend(speed=0.0)
    widths = (0.086, 0.093, 0.102, None, None)
    det = ScriptDetector([replace(edge(1.0), width=w) for w in widths])
    pipe = PerceptionPipeline(backend, det, ScriptEstimator(backend), hold_s=3.0)
    held = []
    for k in range(len(widths)):
        step(backend, pipe, until=1.0 + 0.4 * k)
        backend.capture(0.8 + 0.4 * k)
        held.append(pipe.update().joist.width)
    assert held == pytest.approx([0.086, 0.0895, 0.093, 0.093, 0.093])
    assert pipe.state.tracks[0].widths == (0.086, 0.093, 0.102)


@pytest.mark.parametrize(("y", "half", "corridor", "expected"), [
    (0.0, 0.4, 0.35, True), (0.8, 0.2, 0.35, False), (0.5, 0.2, 0.35, True),
    (-0.56, 0.2, 0.35, False)])
def test_in_corridor(y, half, corridor, expected):
    assert in_corridor(edge(0.8, half=half, y=y), corridor) is expected


def test_tick_log_is_flushed_line_by_line(tmp_path):
    log = TickLog(tmp_path / "ticks.jsonl")
    log.write({"t": 0.04, "changes": {"WalkStraight": "RUNNING"}})
    # readable before close, as after a kill
    lines = (tmp_path / "ticks.jsonl").read_text().splitlines()
    assert [json.loads(x) for x in lines] == [{"t": 0.04, "changes": {"WalkStraight": "RUNNING"}}]
    log.close()


def test_result_has_the_contract_keys_in_order():
    report = RunReport(Status.SUCCESS, "climbed", "", 41.04, 3.21, 1026, 1.0, 0.5)
    truth = SimpleNamespace(fell=False, joists=[SimpleNamespace(index=0, crossed=True,
                                                                touched_by_body=False,
                                                                shin_contacts=2)])
    det = SimpleNamespace(t=2.1, stamp=1.7, estimate=edge(0.66), compensated=edge(0.64))
    r = result_json(mission="cross_joist", world="paper-test-1", backend="pybullet",
                    report=report, detections=[det], truth=truth,
                    final_pose=Pose2D(1.6, 0.0, math.radians(0.2)))
    assert list(r)[:12] == ["mission", "world", "backend", "status", "outcome", "sim_time_s",
                            "wall_time_s", "estimates", "joists", "fell", "final_pose", "reason"]
    assert r["status"] == "SUCCESS" and r["outcome"] == "climbed" and r["sim_time_s"] == 41.04
    assert r["estimates"][0]["t"] == 2.1 and r["estimates"][0]["distance"] == 0.64
    assert r["estimates"][0]["yaw_deg"] == 0.0 and r["estimates"][0]["height"] == 0.1
    assert r["joists"] == [{"index": 0, "crossed": True, "touched_by_body": False,
                            "shin_contacts": 2}]
    assert r["final_pose"] == {"x": 1.6, "y": 0.0, "yaw_deg": 0.2}
    json.dumps(r, allow_nan=False)


def test_true_near_face_of_a_yawed_joist():
    world = SimpleNamespace(joists=[SimpleNamespace(x=1.0283, y=0.0, yaw=math.radians(45),
                                                    width=0.04, height=0.1)])
    face = true_near_face(world, Pose2D(0.0, 0.0, 0.0))[0]
    assert face["distance"] == pytest.approx(1.0283 * math.cos(math.radians(45)) - 0.02)
    assert face["yaw_deg"] == pytest.approx(45.0)
    face = true_near_face(world, Pose2D(0.0, 0.0, math.radians(45)))[0]
    assert face["yaw_deg"] == pytest.approx(0.0, abs=1e-9)
