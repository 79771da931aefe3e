"""A climb stage that ends with a foot held back (measured far from its command) fails and
says which foot, instead of reporting the joist climbed (no physics: a scripted backend)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from joistbt.behaviours.actions import ClimbBack, ClimbFront, ClimbMiddle
from joistbt.locomotion import load_robot, stand_pose
from joistbt.locomotion.geometry import JOINT_NAMES
from joistbt.locomotion.ik import feet_in_body
from joistbt.runtime.context import MissionContext
from joistbt.runtime.moves import LocomotionMoves

ROBOT = load_robot()
STAND = stand_pose(ROBOT)
RIGHT_BACK_FEMUR = JOINT_NAMES.index("right_back_femur")


@dataclass
class Runner:
    last_joints: np.ndarray | None = field(default_factory=lambda: STAND.copy())
    busy: bool = False
    measured: np.ndarray = field(default_factory=lambda: STAND.copy())

    def measured_joints(self) -> np.ndarray:
        return self.measured


class Backend:
    """Only a clock: the leaves read joint feedback through the runner (locomotion), never
    from the backend themselves."""

    def now(self) -> float:
        return 0.0


@dataclass
class Perception:
    forgotten: int = 0
    beyond: float | None = None

    def forget(self, beyond_m: float = 0.0) -> None:
        self.forgotten += 1
        self.beyond = beyond_m


def lifted(rad: float) -> np.ndarray:
    q = STAND.copy()
    q[RIGHT_BACK_FEMUR] += rad
    return q


def gap(q: np.ndarray) -> float:
    return float(np.linalg.norm(feet_in_body(ROBOT, q)[5] - feet_in_body(ROBOT, STAND)[5]))


def context(measured: np.ndarray) -> MissionContext:
    runner = Runner(measured=measured)
    return MissionContext(backend=Backend(), robot=ROBOT, runner=runner,
                          perception=Perception(), moves=LocomotionMoves(ROBOT, runner))


@pytest.fixture(autouse=True)
def clean_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


def test_held_feet_names_the_foot_and_its_distance_from_the_command():
    moves = LocomotionMoves(ROBOT, Runner())
    q = lifted(0.3)
    assert gap(q) > 0.03
    assert moves.held_feet(0.03, q) == [("right_back", gap(q))]
    assert moves.held_feet(gap(q), q) == []  # strictly further than the tolerance
    assert moves.held_feet(0.0, STAND) == []
    assert LocomotionMoves(ROBOT, Runner(last_joints=None)).held_feet(0.03, q) == []
    # by default the servos' own report, read through the runner
    assert LocomotionMoves(ROBOT, Runner(measured=q)).held_feet(0.03) == [("right_back", gap(q))]


@pytest.mark.parametrize("leaf", [ClimbMiddle, ClimbBack])
def test_a_stage_ending_with_a_held_foot_fails_and_says_which(leaf):
    q = lifted(0.3)
    ctx = context(q)
    node = leaf()
    node.setup(context=ctx)
    assert node.finished() == Status.FAILURE
    mm = f"{1000 * gap(q):.0f} mm"
    assert node.feedback_message == (f"climb {node.STAGE}: right_back foot {mm} from where it "
                                     "was sent (held back by the joist?); stopping here")
    assert ctx.perception.forgotten == 0  # the climb is not over: its joist is kept


def test_feet_within_the_tolerance_finish_the_climb():
    q = lifted(0.02)  # compliance under load: a few mm
    assert gap(q) < ClimbBack.HELD_FOOT_M
    ctx = context(q)
    node = ClimbBack()
    node.setup(context=ctx)
    assert node.finished() == Status.SUCCESS
    assert ctx.perception.forgotten == 1
    # the next joist is looked for beyond the front feet, less a foot's slip
    assert ctx.perception.beyond == pytest.approx(ctx.moves.front_reach() - 0.05)


def test_the_front_stage_is_not_checked_as_its_last_foot_still_descends():
    ctx = context(lifted(0.3))
    node = ClimbFront()
    node.setup(context=ctx)
    assert node.finished() == Status.SUCCESS
