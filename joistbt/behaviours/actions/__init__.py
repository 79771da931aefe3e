"""The moves as long-running actions: each plans a locomotion Motion and lets the runner play it.

Every move is a ``MoveAction``: ``plan`` builds a Motion from the present estimate
(or says SUCCESS/FAILURE at once), the runner plays it across ticks, ``watch`` may
abort it, and a halt (a higher-priority branch, the tree stopped, Ctrl-C) asks the
runner to bring the robot to a safe stand on the feet that are down. A move that
starts while the runner still finishes an earlier halt waits for it first.

The package: ``move`` (MoveAction, the base), ``blackboard`` (UpdatePerception,
SetOutcome), ``gait`` (WalkStraight, Stand, Sit, Stop), ``approach`` (ApproachJoist,
BackUpToSee, AlignYaw, TurnToHeading), ``climb`` (ClimbFront, ClimbMiddle, ClimbBack)
and ``sidestep`` (Sidestep, SidestepUntilClear, WalkPast, ReturnToPath).
"""


from joistbt.behaviours.actions.approach import AlignYaw, ApproachJoist, BackUpToSee, TurnToHeading
from joistbt.behaviours.actions.blackboard import SetOutcome, UpdatePerception
from joistbt.behaviours.actions.climb import ClimbBack, ClimbFront, ClimbMiddle, ClimbStage
from joistbt.behaviours.actions.gait import Sit, Stand, Stop, WalkStraight
from joistbt.behaviours.actions.move import MoveAction, PlanRefused
from joistbt.behaviours.actions.sidestep import (
    ReturnToPath,
    Sidestep,
    SidestepUntilClear,
    WalkPast,
)

__all__ = [
    "AlignYaw",
    "ApproachJoist",
    "BackUpToSee",
    "ClimbBack",
    "ClimbFront",
    "ClimbMiddle",
    "ClimbStage",
    "MoveAction",
    "PlanRefused",
    "ReturnToPath",
    "SetOutcome",
    "Sidestep",
    "SidestepUntilClear",
    "Sit",
    "Stand",
    "Stop",
    "TurnToHeading",
    "UpdatePerception",
    "WalkPast",
    "WalkStraight",
]
