"""Leaves and the tick loop against hand-made estimates and a scripted runner (no physics)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import py_trees
import pytest
from py_trees.common import Status

from joistbt.backend import Fault
from joistbt.behaviours import keys
from joistbt.behaviours.actions import (
    AlignYaw,
    ApproachJoist,
    BackUpToSee,
    ReturnToPath,
    SetOutcome,
    Sidestep,
    SidestepUntilClear,
    Stop,
    WalkPast,
    WalkStraight,
)
from joistbt.behaviours.conditions import (
    GoalReached,
    JoistClimbable,
    JoistDetected,
    JoistWithin,
    PerceptionFresh,
    RoomBeyondJoist,
    YawAligned,
)
from joistbt.perception.camera import CameraMount
from joistbt.perception.placement import camera_distance, distance_along_x
from joistbt.perception.tracks import JoistTracks
from joistbt.pose import Pose2D, StampedPose
from joistbt.runtime.context import MissionContext
from joistbt.runtime.execution import MissionExecutor


@dataclass
class Est:
    """A joist estimate as perception hands it over (the contract's fields)."""

    distance: float
    yaw_deg: float = 0.0
    height: float = 0.10
    width: float | None = 0.04
    stamp: float = 0.0
    p0: tuple[float, float] = (0.0, 0.0)
    p1: tuple[float, float] = (0.0, 0.0)

    @property
    def yaw(self) -> float:
        return math.radians(self.yaw_deg)

    @classmethod
    def line(cls, distance: float, yaw_deg: float = 0.0, half_length: float = 0.4,
             centre_y: float = 0.0, **kw) -> Est:
        """Near edge at perpendicular distance ``distance``, rotated by yaw, centred at y."""
        yaw = math.radians(yaw_deg)
        n = (math.cos(yaw), math.sin(yaw))  # edge normal
        t = (-math.sin(yaw), math.cos(yaw))  # along the edge
        c = (distance * n[0] + centre_y * t[0], distance * n[1] + centre_y * t[1])
        p0 = (c[0] - half_length * t[0], c[1] - half_length * t[1])
        p1 = (c[0] + half_length * t[0], c[1] + half_length * t[1])
        return cls(distance, yaw_deg, p0=p0, p1=p1, **kw)


@dataclass
class FakeMotion:
    name: str
    duration: float
    args: tuple = ()


@dataclass
class FakeRunner:
    """Plays a motion for ``duration / dt`` steps; records what it was asked to do."""

    dt: float = 0.1
    submitted: list[FakeMotion] = field(default_factory=list)
    halts: int = 0
    left: float = 0.0

    @property
    def busy(self) -> bool:
        return self.left > 1e-9

    def submit(self, motion: FakeMotion) -> None:
        self.submitted.append(motion)
        self.left = motion.duration

    def halt(self) -> None:
        if self.busy:
            self.halts += 1
            self.left = min(self.left, 0.2)

    def step(self) -> None:
        self.left = max(0.0, self.left - self.dt)


class FakeMoves:
    def walk(self, d, stride):
        return FakeMotion("walk", abs(d) / 0.1, (d, stride))

    def turn(self, a):
        return FakeMotion("turn", 1.0, (a,))

    def sidestep(self, d):
        return FakeMotion("sidestep", 1.0, (d,))

    def front_reach(self):
        return 0.212

    def rear_reach(self):
        return 0.212

    def half_width(self):
        return 0.23


@dataclass
class FakeBackend:
    t: float = 0.0
    fault_at: float | None = None
    held: int = 0

    def now(self):
        return self.t

    def advance(self, dt):
        self.t += dt

    def faults(self):
        if self.fault_at is not None and self.t >= self.fault_at:
            return [Fault(self.t, "overload", 7, "right_back_coxa")]
        return []

    def hold(self):
        self.held += 1


@dataclass
class FakePerception:
    """Writes nothing itself: the tests set the blackboard."""

    stats: object = None


def context(runner=None, backend=None) -> MissionContext:
    return MissionContext(backend=backend or FakeBackend(), robot=None,
                          runner=runner or FakeRunner(), perception=FakePerception(),
                          moves=FakeMoves(), goal_x=1.5)


@pytest.fixture(autouse=True)
def clean_blackboard():
    py_trees.blackboard.Blackboard.enable_activity_stream(maximum_size=10)
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


def put(**values) -> None:
    board = py_trees.blackboard.Client(name="test")
    for name, value in values.items():
        key = {"joist": keys.JOIST, "age": keys.AGE, "paired": keys.PAIRED,
               "paired_age": keys.PAIRED_AGE, "pose": keys.POSE, "stamp": keys.STAMP,
               "tracks": keys.TRACKS}[name]
        board.register_key(key=key.key, access=py_trees.common.Access.WRITE)
        board.set(key.key, value, overwrite=True)


def tick(leaf, ctx=None) -> Status:
    leaf.setup(context=ctx or context())
    leaf.tick_once()
    return leaf.status


def test_camera_distance_is_measured_from_the_camera_not_the_body():
    mount = CameraMount()
    assert camera_distance(Est.line(0.80), mount) == pytest.approx(0.55)
    # A joist yawed 45 deg through the point 0.8 m ahead: the camera (0.25 m ahead) is
    # (0.8 - 0.25) * cos 45 from the line.
    est = Est.line(0.80 * math.cos(math.radians(45)), 45)
    assert camera_distance(est, mount) == pytest.approx(0.55 * math.cos(math.radians(45)))
    assert distance_along_x(est) == pytest.approx(0.80)


@pytest.mark.parametrize(("distance", "expected"), [(0.79, Status.SUCCESS),
                                                    (0.80, Status.SUCCESS),
                                                    (0.81, Status.FAILURE)])
def test_joist_within_uses_the_reports_055_m_from_the_camera(distance, expected):
    put(joist=Est.line(distance))
    assert tick(JoistWithin(distance_m=0.55)) == expected


def test_conditions_fail_without_an_estimate_and_say_so():
    put(joist=None)
    for leaf in (JoistDetected(), JoistWithin(), JoistClimbable(), YawAligned()):
        assert tick(leaf) == Status.FAILURE
        assert leaf.feedback_message == "no joist"


@pytest.mark.parametrize(("height", "expected"), [(0.10, Status.SUCCESS),
                                                  (0.139, Status.SUCCESS),
                                                  (0.14, Status.FAILURE),
                                                  (0.18, Status.FAILURE)])
def test_joist_climbable_is_strictly_under_014_m(height, expected):
    put(joist=Est.line(0.8, height=height))
    assert tick(JoistClimbable()) == expected


@pytest.mark.parametrize(("yaw", "expected"), [(2.9, Status.SUCCESS), (-3.0, Status.SUCCESS),
                                               (-3.1, Status.FAILURE), (45.0, Status.FAILURE)])
def test_yaw_aligned_tolerance(yaw, expected):
    put(joist=Est.line(0.8, yaw))
    assert tick(YawAligned(tolerance_deg=3.0)) == expected


def test_perception_fresh_needs_pairing_and_age():
    put(age=1.9, paired=True)
    assert tick(PerceptionFresh(max_age_s=2.0)) == Status.SUCCESS
    put(age=2.1, paired=True)
    assert tick(PerceptionFresh(max_age_s=2.0)) == Status.FAILURE
    put(age=0.1, paired=False)
    leaf = PerceptionFresh()
    assert tick(leaf) == Status.FAILURE
    assert "not paired" in leaf.feedback_message


def test_goal_reached_in_world_frame_from_odometry_anchored_at_the_start():
    ctx = context()
    ctx.start_pose = Pose2D(0.5, 0.0, 0.0)
    put(pose=StampedPose(0.0, Pose2D(0.0, 0.0, 0.0)))
    assert tick(GoalReached(), ctx) == Status.FAILURE  # world x 0.5 < 1.5
    put(pose=StampedPose(1.0, Pose2D(1.01, 0.0, 0.0)))
    assert tick(GoalReached(), ctx) == Status.SUCCESS  # world x 1.51
    put(pose=StampedPose(1.0, Pose2D(0.9, 0.0, 0.0)))
    assert tick(GoalReached(x_m=1.0), ctx) == Status.SUCCESS


def test_walk_until_within_is_halted_by_the_condition_and_stops_the_robot():
    runner = FakeRunner()
    ctx = context(runner)
    within, walk = JoistWithin(), WalkStraight()
    root = py_trees.composites.Selector("walk until near", memory=False, children=[within, walk])
    for node in root.iterate():
        node.setup(context=ctx)
    put(joist=Est.line(1.2), paired_age=0.5)
    for _ in range(5):
        root.tick_once()
        runner.step()
    assert walk.status == Status.RUNNING
    assert runner.submitted[0].name == "walk" and runner.submitted[0].args == (1.0, 0.10)
    put(joist=Est.line(0.78))
    root.tick_once()
    assert root.status == Status.SUCCESS
    assert walk.status == Status.INVALID
    assert runner.halts >= 1


def test_walk_stops_when_perception_goes_stale():
    runner = FakeRunner()
    walk = WalkStraight(perception_timeout_s=4.0)
    walk.setup(context=context(runner))
    put(paired_age=1.0)
    walk.tick_once()
    assert walk.status == Status.RUNNING
    put(paired_age=4.5)
    walk.tick_once()
    assert walk.status == Status.FAILURE
    assert runner.halts >= 1
    assert "perception stale" in walk.feedback_message


def test_walk_waits_for_perception_then_refuses_to_start_blind():
    runner, backend = FakeRunner(), FakeBackend()
    walk = WalkStraight(perception_timeout_s=4.0)
    walk.setup(context=context(runner, backend))
    put(paired_age=math.inf)
    for _ in range(40):  # 4 s of waiting at 10 Hz
        walk.tick_once()
        backend.advance(0.1)
    assert walk.status == Status.RUNNING and runner.submitted == []
    walk.tick_once()
    assert walk.status == Status.FAILURE and runner.submitted == []
    assert "perception stale" in walk.feedback_message
    walk2 = WalkStraight()
    walk2.setup(context=context(runner, backend))
    walk2.tick_once()
    put(paired_age=1.0)  # the first paired frame arrives: walk
    walk2.tick_once()
    assert walk2.status == Status.RUNNING and len(runner.submitted) == 1


def test_walk_of_a_given_distance_in_chunks_then_success():
    runner = FakeRunner(dt=0.5)
    walk = WalkStraight(distance_m=1.5)
    walk.setup(context=context(runner))
    put(paired_age=0.2)
    for _ in range(60):
        walk.tick_once()
        if walk.status != Status.RUNNING:
            break
        runner.step()
    assert walk.status == Status.SUCCESS
    assert [m.args[0] for m in runner.submitted] == [1.0, 0.5]


def test_approach_walks_until_front_feet_are_stop_distance_from_the_joist():
    runner = FakeRunner()
    put(joist=Est.line(0.80))
    assert tick(ApproachJoist(stop_distance_m=0.05), context(runner)) == Status.RUNNING
    assert runner.submitted[0].args[0] == pytest.approx(0.80 - 0.212 - 0.05)


def test_back_up_to_see_only_when_the_joist_has_not_been_seen_for_a_while():
    runner, backend = FakeRunner(), FakeBackend(t=10.0)
    put(joist=Est.line(0.5, stamp=7.5), paired_age=0.3)
    leaf = BackUpToSee(max_m=0.3, seen_within_s=3.0)
    assert tick(leaf, context(runner, backend)) == Status.SUCCESS and runner.submitted == []
    assert leaf.feedback_message == "joist seen 2.5 s ago"
    # not seen for 3.5 s: back off, and stop as soon as a newer frame shows the joist
    put(joist=Est.line(0.5, stamp=6.5))
    leaf = BackUpToSee(max_m=0.3, seen_within_s=3.0, stride_m=0.05)
    leaf.setup(context=context(runner, backend))
    leaf.tick_once()
    assert leaf.status == Status.RUNNING and runner.submitted[0].args == (-0.3, 0.05)
    runner.step()
    backend.advance(0.1)
    put(joist=Est.line(0.62, stamp=6.5))  # compensated as the robot backs, not a new frame
    leaf.tick_once()
    assert leaf.status == Status.RUNNING
    put(joist=Est.line(0.63, stamp=10.05))
    leaf.tick_once()
    assert leaf.status == Status.SUCCESS and runner.halts == 1
    assert leaf.feedback_message == "joist seen again at 0.630 m"


def test_back_up_to_see_stops_when_perception_goes_stale_and_gives_up_after_max_m():
    runner, backend = FakeRunner(), FakeBackend(t=10.0)
    put(joist=Est.line(0.5, stamp=0.0), paired_age=0.3)
    leaf = BackUpToSee(max_m=0.3, perception_timeout_s=4.0)
    leaf.setup(context=context(runner, backend))
    leaf.tick_once()
    put(paired_age=4.5)
    leaf.tick_once()
    assert leaf.status == Status.FAILURE and runner.halts == 1
    assert "perception stale" in leaf.feedback_message
    runner2 = FakeRunner(dt=1.0)
    put(paired_age=0.3)
    leaf = BackUpToSee(max_m=0.3)
    leaf.setup(context=context(runner2, backend))
    for _ in range(10):
        leaf.tick_once()
        if leaf.status != Status.RUNNING:
            break
        runner2.step()
    assert leaf.status == Status.SUCCESS and runner2.halts == 0
    assert "not seen again within 0.30 m" in leaf.feedback_message


def test_back_up_to_see_stops_short_of_the_joist_it_just_crossed():
    # the crossed joist's near edge 0.40 m behind the body, 4 cm wide: its far face 0.36 m
    # behind, the back feet 0.212 m behind: 0.148 m clear, 0.05 m kept
    crossed = JoistTracks()
    pose = StampedPose(9.9, Pose2D(1.0, 0.0, 0.0))
    crossed.update([Est.line(0.2, width=0.04), Est.line(0.8, width=0.04)],
                   Pose2D(0.4, 0.0, 0.0), 3.0)
    crossed.mark_crossed(1)
    runner, backend = FakeRunner(), FakeBackend(t=10.0)
    put(joist=Est.line(0.2, stamp=3.0), paired_age=0.3, pose=pose, tracks=crossed.tracks)
    leaf = BackUpToSee(max_m=0.3, margin_m=0.05)
    assert tick(leaf, context(runner, backend)) == Status.RUNNING
    assert runner.submitted[0].args[0] == pytest.approx(-(0.36 - 0.212 - 0.05))
    # 2 cm less room than min_m: it does not move, the remembered estimate stands
    put(pose=StampedPose(9.9, Pose2D(0.92, 0.0, 0.0)))
    runner = FakeRunner()
    leaf = BackUpToSee(max_m=0.3, margin_m=0.05, min_m=0.05)
    assert tick(leaf, context(runner, backend)) == Status.SUCCESS and runner.submitted == []
    assert "0.02 m clear before the joist behind: not backing off" in leaf.feedback_message


@pytest.mark.parametrize(("spacing", "ok", "message"), [
    (0.6, True, "joist 2 lies 0.56 m beyond this joist's far face (at least 0.50 m)"),
    (0.4, False, "joist 2 lies 0.36 m beyond this joist's far face (less than the 0.50 m "
                 "the robot needs to stand between: not climbing)")])
def test_room_beyond_joist_measures_the_gap_to_the_next_one_in_the_path(spacing, ok, message):
    seen = JoistTracks()
    pose = Pose2D(0.0, 0.0, 0.0)
    for stamp in (0.0, 0.3):  # confirmed; one more beside the path does not count
        seen.update([Est.line(0.3, width=0.04), Est.line(0.3 + spacing, width=0.04),
                     Est.line(0.5, centre_y=1.0, half_length=0.2)], pose, stamp)
    put(joist=Est.line(0.3, width=0.04), pose=StampedPose(0.3, pose), tracks=seen.tracks)
    board = py_trees.blackboard.Client(name="test")
    board.register_key(key=keys.TRACK_ID.key, access=py_trees.common.Access.WRITE)
    board.set(keys.TRACK_ID.key, 1, overwrite=True)
    leaf = RoomBeyondJoist(min_gap_m=0.5)
    assert tick(leaf) == (Status.SUCCESS if ok else Status.FAILURE)
    assert leaf.feedback_message == message
    put(tracks=seen.tracks[:1])  # nothing known beyond
    assert tick(RoomBeyondJoist()) == Status.SUCCESS


def test_align_yaw_turns_by_the_signed_yaw():
    runner = FakeRunner()
    put(joist=Est.line(0.5, -41.5))
    assert tick(AlignYaw(), context(runner)) == Status.RUNNING
    assert runner.submitted[0].args[0] == pytest.approx(math.radians(-41.5))
    runner2 = FakeRunner()
    put(joist=Est.line(0.5, 2.0))
    assert tick(AlignYaw(), context(runner2)) == Status.SUCCESS and runner2.submitted == []


def test_sidestep_auto_takes_the_shorter_way_past_the_end():
    runner = FakeRunner()
    put(joist=Est.line(0.8, centre_y=0.2))  # joist extends more to the left: go right
    assert tick(Sidestep(distance_m=0.5), context(runner)) == Status.RUNNING
    assert runner.submitted[0].args[0] == pytest.approx(-0.5)
    runner = FakeRunner()
    put(joist=Est.line(0.8))  # centred: the report went left
    tick(Sidestep(distance_m=0.5), context(runner))
    assert runner.submitted[0].args[0] == pytest.approx(0.5)


def test_sidestep_until_clear_waits_for_a_fresh_frame_and_steps_again():
    runner, backend = FakeRunner(dt=0.5), FakeBackend()
    ctx = context(runner, backend)
    leaf = SidestepUntilClear(margin_m=0.15)
    leaf.setup(context=ctx)
    put(joist=Est.line(0.8, half_length=0.415), stamp=0.0)
    leaf.tick_once()
    first = runner.submitted[0].args[0]
    assert first == pytest.approx(0.415 + 0.23 + 0.15 + 0.02)
    # the move ends; frames captured before the end do not count
    for _ in range(3):
        runner.step()
        backend.advance(0.5)
        leaf.tick_once()
    assert leaf.status == Status.RUNNING and "waiting" in leaf.feedback_message
    # a fresh frame shows the joist still 0.1 m into the corridor (it was longer than seen)
    put(joist=Est.line(0.8, half_length=0.1, centre_y=-0.38 + 0.1 - 0.1), stamp=backend.t + 0.1)
    backend.advance(0.2)
    leaf.tick_once()
    assert len(runner.submitted) == 2
    assert runner.submitted[1].args[0] == pytest.approx(-0.28 + 0.38 + 0.02, abs=1e-6)
    for _ in range(3):
        runner.step()
        backend.advance(0.5)
        leaf.tick_once()
    put(joist=None, stamp=backend.t + 0.1)
    backend.advance(0.2)
    leaf.tick_once()
    assert leaf.status == Status.SUCCESS


def test_sidestep_until_clear_follows_the_joist_it_passes_not_the_next_one_beyond():
    # a short beam across the path (y -0.45..0.15), a long joist 0.8 m beyond it
    seen = JoistTracks()
    start = Pose2D(0.0, 0.0, 0.0)
    beam, joist = Est.line(0.8, half_length=0.3, centre_y=-0.15), Est.line(1.6, half_length=1.0)
    for stamp in (0.0, 0.3):
        seen.update([beam, joist], start, stamp)
    runner, backend = FakeRunner(dt=0.5), FakeBackend()
    board = py_trees.blackboard.Client(name="test")
    board.register_key(key=keys.TRACK_ID.key, access=py_trees.common.Access.WRITE)
    board.set(keys.TRACK_ID.key, 1, overwrite=True)
    put(joist=beam, stamp=0.3, pose=StampedPose(0.3, start), tracks=seen.tracks)
    leaf = SidestepUntilClear(margin_m=0.15)
    leaf.setup(context=context(runner, backend))
    leaf.tick_once()
    assert runner.submitted[0].args[0] == pytest.approx(0.15 + 0.23 + 0.15 + 0.02)
    for _ in range(3):
        runner.step()
        backend.advance(0.5)
        leaf.tick_once()
    # stepped 0.55 m left: the frame shows only the long joist, now the held one
    moved = Pose2D(0.0, 0.55, 0.0)
    put(joist=seen.get(2).seen_from(moved), stamp=backend.t + 0.1,
        pose=StampedPose(backend.t + 0.1, moved))
    board.set(keys.TRACK_ID.key, 2, overwrite=True)
    backend.advance(0.2)
    leaf.tick_once()
    assert leaf.status == Status.SUCCESS and len(runner.submitted) == 1
    assert leaf.feedback_message == "clear after 0.55 m"


def test_sidestep_until_clear_keeps_to_its_lane_and_says_why_it_stops():
    # a long joist across the path, its left end 0.7 m out: clear needs the body 1.08 m left
    start = Pose2D(0.0, 0.1, 0.0)  # 0.1 m left of the path line already
    runner, backend = FakeRunner(dt=0.5), FakeBackend()
    put(joist=Est.line(0.8, half_length=0.8, centre_y=-0.2), stamp=0.0,
        pose=StampedPose(0.0, start), tracks=())
    leaf = SidestepUntilClear(margin_m=0.15, lane_m=0.85)
    leaf.setup(context=context(runner, backend))
    leaf.tick_once()
    # to the lane's edge only: 0.85 - 0.1 of the 0.6 + 0.23 + 0.15 + 0.02 it needs
    assert runner.submitted[0].args[0] == pytest.approx(0.75)
    for _ in range(3):
        runner.step()
        backend.advance(0.5)
        leaf.tick_once()
    edge = Pose2D(0.0, 0.85, 0.0)
    put(joist=Est.line(0.8, half_length=0.8, centre_y=-0.95), stamp=backend.t + 0.1,
        pose=StampedPose(backend.t + 0.1, edge))
    backend.advance(0.2)
    leaf.tick_once()
    assert leaf.status == Status.FAILURE and len(runner.submitted) == 1
    assert leaf.feedback_message == (
        "joist not clear within the lane: 0.25 m more sidestepping would take the body past "
        "0.85 m from the path line (after 0.75 m); no way around it here")


def _tracks(*estimates, pose=None):
    seen = JoistTracks()
    for stamp in (0.0, 0.3):
        seen.update(list(estimates), pose or Pose2D(0.0, 0.0, 0.0), stamp)
    return seen


def test_walk_past_walks_until_the_joist_gone_around_is_behind_the_back_feet():
    # stepped 0.55 m left of a beam (ends at y 0.15): now its end is 0.40 m right
    beam = Est.line(0.8, half_length=0.3, centre_y=-0.70, width=0.09)
    runner = FakeRunner()
    put(pose=StampedPose(1.0, Pose2D(0.0, 0.55, 0.0)), paired_age=0.3,
        tracks=_tracks(beam, pose=Pose2D(0.0, 0.55, 0.0)).tracks)
    leaf = WalkPast(margin_m=0.08)
    assert tick(leaf, context(runner)) == Status.RUNNING
    assert runner.submitted[0].args[0] == pytest.approx(0.8 + 0.09 + 0.212 + 0.08)
    assert leaf.feedback_message == "walking 1.18 m past joist 1"
    # the next joist 1.7 m ahead in the path: stop with it 0.8 m ahead
    runner = FakeRunner()
    put(tracks=_tracks(beam, Est.line(1.7, half_length=1.0), pose=Pose2D(0.0, 0.55, 0.0)).tracks)
    leaf = WalkPast(keep_m=0.8)
    assert tick(leaf, context(runner)) == Status.RUNNING
    assert runner.submitted[0].args[0] == pytest.approx(0.9)
    assert leaf.feedback_message.endswith("(stopping short: joist 2 ahead)")
    put(tracks=())
    assert tick(WalkPast(), context(FakeRunner())) == Status.SUCCESS


def test_return_to_path_steps_back_once_the_side_is_clear():
    runner = FakeRunner()
    away = Pose2D(1.5, 0.55, 0.0)
    # the beam just passed: its far face 0.3 m behind the body, beside the sweep
    put(pose=StampedPose(1.0, away),
        tracks=_tracks(Est.line(-0.39, half_length=0.3, centre_y=-0.70), pose=away).tracks)
    leaf = ReturnToPath()
    assert tick(leaf, context(runner)) == Status.RUNNING
    assert runner.submitted[0].args[0] == pytest.approx(-0.55)
    assert leaf.feedback_message == "back to the path line: 0.55 m right"
    # the beam right beside the robot: stay, and try again on the next joist
    runner = FakeRunner()
    put(tracks=_tracks(Est.line(0.1, half_length=0.3, centre_y=-0.70), pose=away).tracks)
    leaf = ReturnToPath()
    assert tick(leaf, context(runner)) == Status.SUCCESS and runner.submitted == []
    assert leaf.feedback_message == "path line 0.55 m right; joist 1 beside: staying"
    put(pose=StampedPose(1.0, Pose2D(1.5, 0.03, 0.0)))
    assert tick(ReturnToPath(), context(FakeRunner())) == Status.SUCCESS


def test_set_outcome_writes_the_key():
    ctx = context()
    assert tick(SetOutcome(outcome="climbed"), ctx) == Status.SUCCESS
    assert py_trees.blackboard.Blackboard.get(keys.OUTCOME.key) == "climbed"
    assert ctx.outcomes == ["climbed"]


def test_stop_halts_and_waits_for_the_robot_to_stand_still():
    runner = FakeRunner()
    runner.submit(FakeMotion("walk", 5.0))
    stop = Stop()
    stop.setup(context=context(runner))
    stop.tick_once()
    assert runner.halts == 1 and stop.status == Status.RUNNING
    runner.step()
    runner.step()
    stop.tick_once()
    assert stop.status == Status.SUCCESS


def _walk_tree():
    return py_trees.composites.Sequence("mission", memory=True, children=[
        WalkStraight(distance_m=5.0), SetOutcome(outcome="walked")])


def test_executor_runs_to_success_and_reads_the_outcome():
    runner, backend = FakeRunner(dt=0.04), FakeBackend()
    put(paired_age=0.1)
    report = MissionExecutor(_walk_tree(), context(runner, backend), backend, rate_hz=25,
                             settle_s=0.0).run()
    assert report.status == Status.SUCCESS and report.outcome == "walked"
    assert report.sim_time_s == pytest.approx(50.0, abs=0.2)


def test_servo_fault_halts_the_tree_and_holds_the_robot():
    runner, backend = FakeRunner(dt=0.04), FakeBackend(fault_at=2.0)
    put(paired_age=0.1)
    root = _walk_tree()
    report = MissionExecutor(root, context(runner, backend), backend, rate_hz=25,
                             settle_s=0.5).run()
    assert report.status == Status.FAILURE and report.outcome == "stopped"
    assert report.reason == "backend fault: servo 7 (right_back_coxa): overload"
    assert backend.held >= 1 and runner.halts >= 1
    assert all(n.status == Status.INVALID for n in root.iterate())
    assert report.sim_time_s == pytest.approx(2.0 + 0.5, abs=0.05)  # fault, then held 0.5 s
    assert runner.left == pytest.approx(0.2)  # the runner was not stepped after the fault


class Broken(py_trees.behaviour.Behaviour):
    """A leaf with a bug: its third tick raises."""

    def __init__(self) -> None:
        super().__init__("Broken")
        self.ticks = 0

    def update(self) -> Status:
        self.ticks += 1
        if self.ticks == 3:
            raise ValueError("height: expected 0 < height <= 0.180 m, found 0.182 m")
        return Status.RUNNING


def test_a_leaf_that_raises_stops_the_robot_and_the_reason_names_it():
    runner, backend = FakeRunner(dt=0.04), FakeBackend()
    put(paired_age=0.1)
    root = py_trees.composites.Parallel(
        "mission", policy=py_trees.common.ParallelPolicy.SuccessOnAll(),
        children=[WalkStraight(distance_m=5.0), Broken()])
    report = MissionExecutor(root, context(runner, backend), backend, rate_hz=25,
                             settle_s=0.5).run()
    assert report.status == Status.FAILURE and report.outcome == "stopped"
    assert report.reason == ("Broken raised ValueError: height: expected 0 < height <= "
                             "0.180 m, found 0.182 m")
    assert backend.held >= 1 and runner.halts >= 1
    assert all(n.status == Status.INVALID for n in root.iterate())


def test_ctrl_c_stops_the_robot_and_ends_invalid():
    runner, backend = FakeRunner(dt=0.04), FakeBackend()
    put(paired_age=0.1)
    calls = {"n": 0}

    def interrupt(executor):
        calls["n"] += 1
        if calls["n"] == 30:
            raise KeyboardInterrupt

    report = MissionExecutor(_walk_tree(), context(runner, backend), backend, rate_hz=25,
                             on_tick=interrupt).run()
    assert report.status == Status.INVALID
    assert report.reason.startswith("interrupted (Ctrl-C)")
    assert runner.halts == 1 and backend.held == 1


def test_time_limit_stops_a_mission_that_never_ends():
    runner, backend = FakeRunner(dt=0.04), FakeBackend()
    put(paired_age=0.1)
    root = WalkStraight()  # endless
    report = MissionExecutor(root, context(runner, backend), backend, rate_hz=25, time_limit_s=3.0,
                             settle_s=0.0).run()
    assert report.status == Status.FAILURE and report.reason == "time limit 3 s reached"
    assert runner.halts >= 1


def test_approach_first_steps_in_front_of_a_joist_seen_off_to_one_side():
    runner, backend = FakeRunner(dt=0.5), FakeBackend()
    ctx = context(runner, backend)
    leaf = ApproachJoist(stop_distance_m=0.05)
    leaf.setup(context=ctx)
    # aligned, 0.5 m ahead, but its seen part spans y -1.2 .. -0.6 (right of the robot)
    put(joist=Est.line(0.5, half_length=0.3, centre_y=-0.9), pose=StampedPose(0.0, Pose2D()))
    leaf.tick_once()
    assert runner.submitted[0].name == "sidestep"
    # the corridor (0.23 + 0.05 m each side) ends up just inside the seen part's left end
    assert runner.submitted[0].args[0] == pytest.approx(-0.6 - 0.28)
    put(joist=Est.line(0.5, half_length=0.3))  # after the step it is straight ahead
    for _ in range(4):
        runner.step()
        backend.advance(0.5)
        leaf.tick_once()
    assert [m.name for m in runner.submitted] == ["sidestep"]  # odometry of its end not in
    put(pose=StampedPose(backend.t + 0.1, Pose2D(0.0, -0.88, 0.0)))
    leaf.tick_once()
    assert [m.name for m in runner.submitted] == ["sidestep", "walk"]
    assert runner.submitted[1].args[0] == pytest.approx(0.5 - 0.212 - 0.05)
    # the walk came out 0.03 m short (slip): once its odometry is in, one correction
    put(joist=Est.line(0.212 + 0.05 + 0.03))
    for _ in range(6):  # the walk plays 2.4 s
        runner.step()
        backend.advance(0.5)
        leaf.tick_once()
    put(pose=StampedPose(backend.t + 0.1, Pose2D(0.2, -0.88, 0.0)))
    leaf.tick_once()
    assert [m.name for m in runner.submitted] == ["sidestep", "walk", "walk"]
    assert runner.submitted[2].args[0] == pytest.approx(0.03)
    # now within 1 cm: done
    put(joist=Est.line(0.212 + 0.05 + 0.004))
    for _ in range(4):
        runner.step()
        backend.advance(0.5)
        leaf.tick_once()
    put(pose=StampedPose(backend.t + 0.1, Pose2D(0.23, -0.88, 0.0)))
    leaf.tick_once()
    assert leaf.status == Status.SUCCESS and len(runner.submitted) == 3


@pytest.mark.parametrize(("centre_y", "half_length", "expected"), [
    (0.0, 0.4, 0.0),  # robot already inside the seen part
    (0.3, 0.4, 0.3 - 0.4 + 0.28),  # the right end is 0.1 m to the left of the robot
    (-0.3, 0.4, -0.3 + 0.4 - 0.28),
    (0.5, 0.1, 0.5)])  # shorter than the corridor: onto its middle
def test_lateral_to_centre(centre_y, half_length, expected):
    from joistbt.perception.placement import lateral_to_centre

    est = Est.line(0.5, half_length=half_length, centre_y=centre_y)
    assert lateral_to_centre(est, 0.28) == pytest.approx(expected)


def test_align_yaw_turns_again_by_what_is_left_once_odometry_has_caught_up():
    runner, backend = FakeRunner(dt=0.5), FakeBackend()
    leaf = AlignYaw(tolerance_deg=3.0)
    leaf.setup(context=context(runner, backend))
    put(joist=Est.line(0.3, 74.8), pose=StampedPose(0.0, Pose2D()))
    leaf.tick_once()
    for _ in range(3):  # the turn plays (1 s) and ends
        runner.step()
        backend.advance(0.5)
        leaf.tick_once()
    put(joist=Est.line(0.3, 7.2))  # it came out short; the odometry sample is still old
    leaf.tick_once()
    assert len(runner.submitted) == 1 and leaf.status == Status.RUNNING
    put(pose=StampedPose(backend.t + 0.1, Pose2D(0.0, 0.0, math.radians(67.6))))
    leaf.tick_once()
    assert [m.args[0] for m in runner.submitted] == pytest.approx(
        [math.radians(74.8), math.radians(7.2)])
    for _ in range(3):
        runner.step()
        backend.advance(0.5)
        leaf.tick_once()
    put(joist=Est.line(0.3, 1.1), pose=StampedPose(backend.t + 0.1, Pose2D()))
    leaf.tick_once()
    assert leaf.status == Status.SUCCESS and len(runner.submitted) == 2


def test_turn_to_heading_turns_by_the_odometry_error_and_again_by_what_is_left():
    from joistbt.behaviours.actions import TurnToHeading

    runner, backend = FakeRunner(dt=0.5), FakeBackend()
    leaf = TurnToHeading(heading_deg=0.0, tolerance_deg=3.0)
    leaf.setup(context=context(runner, backend))
    put(pose=StampedPose(0.0, Pose2D(0.0, 0.0, math.radians(-20.0))))
    leaf.tick_once()
    assert runner.submitted[0].args[0] == pytest.approx(math.radians(20.0))
    for _ in range(3):  # the turn plays (1 s) and ends; odometry still from before it
        runner.step()
        backend.advance(0.5)
        leaf.tick_once()
    assert len(runner.submitted) == 1 and leaf.status == Status.RUNNING
    put(pose=StampedPose(backend.t + 0.1, Pose2D(0.0, 0.0, math.radians(-5.0))))
    leaf.tick_once()  # it came out short by 5 deg: turn again
    assert runner.submitted[1].args[0] == pytest.approx(math.radians(5.0))
    for _ in range(3):
        runner.step()
        backend.advance(0.5)
        leaf.tick_once()
    put(pose=StampedPose(backend.t + 0.1, Pose2D(0.0, 0.0, math.radians(1.0))))
    leaf.tick_once()
    assert leaf.status == Status.SUCCESS and len(runner.submitted) == 2


def test_turn_to_heading_without_odometry_fails_and_says_why():
    from joistbt.behaviours.actions import TurnToHeading

    runner = FakeRunner()
    put(pose=None)
    leaf = TurnToHeading()
    assert tick(leaf, context(runner)) == Status.FAILURE
    assert leaf.feedback_message == "no odometry to turn by" and runner.submitted == []


def test_approach_steps_sideways_again_when_a_sidestep_comes_out_short():
    runner, backend = FakeRunner(dt=0.5), FakeBackend()
    ctx = context(runner, backend)
    leaf = ApproachJoist(stop_distance_m=0.05)
    leaf.setup(context=ctx)
    put(joist=Est.line(0.5, half_length=0.3, centre_y=-0.9), pose=StampedPose(0.0, Pose2D()))
    leaf.tick_once()
    assert [m.name for m in runner.submitted] == ["sidestep"]
    assert runner.submitted[0].args[0] == pytest.approx(-0.88)
    # the feet slipped: the step came out 0.40 m long, the joist is still 0.48 m to the right
    put(joist=Est.line(0.5, half_length=0.3, centre_y=-0.5))
    for _ in range(4):
        runner.step()
        backend.advance(0.5)
        leaf.tick_once()
    put(pose=StampedPose(backend.t + 0.1, Pose2D(0.0, -0.40, 0.0)))
    leaf.tick_once()
    assert [m.name for m in runner.submitted] == ["sidestep", "sidestep"]
    assert runner.submitted[1].args[0] == pytest.approx(-0.48)
    assert leaf.feedback_message.endswith("(sidestep 2)")


class RefusingMoves(FakeMoves):
    """A planner that refuses every climb, or fails with a bug."""

    def __init__(self, error: Exception) -> None:
        self.error = error

    def climb_target(self, estimate, pose, fresh):
        return estimate

    def forget_climb_target(self):
        pass

    def climb(self, stage, distance, height, width, press=0.0, yaw=0.0):
        raise self.error


@pytest.mark.parametrize(("height", "width", "why"), [
    (math.nan, 0.04, "the joist estimate is not finite (height nan)"),
    (1.0, 0.04, "joist too high: 1.000 m"),
    (0.10, 0.50, "joist too wide: 0.500 m"),
    (-0.10, 0.04, "joist height and width must be positive"),
])
def test_an_absurd_estimate_stops_the_climb_before_any_move(height, width, why):
    from joistbt.behaviours.actions import ClimbFront
    from joistbt.locomotion import load_robot
    from joistbt.runtime.moves import LocomotionMoves

    put(joist=Est.line(0.3, height=height, width=width), pose=StampedPose(0.0, Pose2D()),
        age=0.0, paired=True)
    ctx = context()
    ctx.moves = LocomotionMoves(load_robot(), ctx.runner)
    leaf = ClimbFront()
    assert tick(leaf, ctx) == Status.FAILURE
    assert leaf.feedback_message.startswith(f"ClimbRefused: climb front: {why}")
    assert ctx.runner.submitted == [] and ctx.runner.halts == 0


def test_a_planner_refusal_is_failure_with_its_message_and_a_bug_is_raised():
    from joistbt.behaviours.actions import ClimbFront
    from joistbt.locomotion import ClimbRefused, KinematicsError

    put(joist=Est.line(0.3), pose=StampedPose(0.0, Pose2D()), age=0.0, paired=True)
    for error in (ClimbRefused("front", "joist too high"),
                  KinematicsError("left_front", "femur", "out of range")):
        ctx = context()
        ctx.moves = RefusingMoves(error)
        leaf = ClimbFront()
        assert tick(leaf, ctx) == Status.FAILURE
        assert leaf.feedback_message == f"{type(error).__name__}: {error}"
        assert ctx.runner.submitted == []
    ctx = context()
    ctx.moves = RefusingMoves(ValueError("a bug"))
    with pytest.raises(ValueError, match="a bug"):
        tick(ClimbFront(), ctx)
