"""Actions that only write the blackboard: the perception update and the mission's outcome."""

from __future__ import annotations

from py_trees.common import Status

from joistbt.behaviours import keys
from joistbt.behaviours.base import Param, StatefulAction
from joistbt.behaviours.registry import register


@register
class UpdatePerception(StatefulAction):
    """Polls the backend for a new frame and odometry and writes the perception keys; SUCCESS."""

    WRITES = (*keys.PERCEPTION_KEYS, keys.PAIRED_AGE, keys.TRACKS, keys.TRACK_ID)

    def on_start(self) -> Status:
        state = self.context.perception.update()
        self.write(keys.JOIST, state.joist)
        self.write(keys.STAMP, state.stamp)
        self.write(keys.AGE, state.age_s)
        self.write(keys.PAIRED, state.paired)
        self.write(keys.PAIRED_AGE, state.paired_age_s)
        self.write(keys.POSE, state.pose)
        self.write(keys.TRACKS, state.tracks)
        self.write(keys.TRACK_ID, state.track_id)
        est = state.joist
        self.feedback_message = ("no joist" if est is None else
                                 f"joist {est.distance:.2f} m {est.yaw_deg:.1f} deg "
                                 f"h {est.height:.3f} m") + f", age {state.age_s:.2f} s"
        if len(state.tracks) > 1:
            self.feedback_message += f", {len(state.tracks)} joists known"
        return Status.SUCCESS

    def on_running(self) -> Status:  # never reached: on_start always finishes
        return Status.SUCCESS

    def on_halted(self) -> None:
        pass


@register
class SetOutcome(StatefulAction):
    """Write what the robot did to /mission/outcome (climbed, sidestepped, ...); SUCCESS."""

    PARAMS = (Param("outcome", str, doc="what the robot did, e.g. climbed or sidestepped"),)
    WRITES = (keys.OUTCOME,)

    def on_start(self) -> Status:
        self.write(keys.OUTCOME, self.params["outcome"])
        if self.context is not None and hasattr(self.context, "outcomes"):
            self.context.outcomes.append(self.params["outcome"])
        self.feedback_message = self.params["outcome"]
        return Status.SUCCESS

    def on_running(self) -> Status:
        return Status.SUCCESS

    def on_halted(self) -> None:
        pass
