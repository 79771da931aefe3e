"""Sideways past a joist too high to climb: a fixed step, or until perception shows it clear."""

from __future__ import annotations

from typing import Any

from py_trees.common import Status

from joistbt.behaviours import keys
from joistbt.behaviours.actions.move import MoveAction, PlanRefused
from joistbt.behaviours.base import Param
from joistbt.behaviours.registry import register
from joistbt.perception.placement import choose_side, in_corridor, lateral_to_clear


@register
class Sidestep(MoveAction):
    """Step sideways by distance_m (the report moved left past a joist too high to climb)."""

    PARAMS = (Param("distance_m", float, 0.5, "lateral distance (m)", minimum=0.0, maximum=3.0),
              Param("direction", str, "auto", "auto picks the shorter way past the joist's end",
                    choices=("auto", "left", "right")))

    def plan(self) -> Any:
        side = choose_side(self.read(keys.JOIST), self.context.moves.half_width(),
                           self.params["direction"])
        d = side * self.params["distance_m"]
        self.feedback_message = f"sidestep {'left' if side > 0 else 'right'} {abs(d):.2f} m"
        return self.context.moves.sidestep(d)


@register
class SidestepUntilClear(MoveAction):
    """Step sideways until fresh perception shows the joist's end margin_m past the robot's side.

    After each step it waits for a frame captured after the step ended, then either
    succeeds (the joist it started to pass is out of the corridor ahead) or steps again;
    FAILURE when perception stays stale or the total passes max_distance_m. The joist is
    followed by its track (/perception/track_id when the sidestep began), so another joist
    in view, such as the next parallel one beyond, does not keep the way "blocked".
    """

    PARAMS = (Param("margin_m", float, 0.15, "clearance between feet and the joist's end (m)",
                    minimum=0.0, maximum=1.0),
              Param("direction", str, "auto", "auto picks the shorter way past the joist's end",
                    choices=("auto", "left", "right")),
              Param("max_distance_m", float, 2.5, "give up after this much sidestepping (m)",
                    minimum=0.0),
              Param("perception_timeout_s", float, 6.0,
                    "longest wait for a fresh frame after a step (s)", minimum=0.0))
    READS = (*MoveAction.READS, keys.STAMP, keys.TRACKS, keys.TRACK_ID)

    def _corridor(self) -> float:
        return self.context.moves.half_width() + self.params["margin_m"]

    def plan(self) -> Any:
        est = self.estimate()
        self._track = self.read(keys.TRACK_ID)
        self._side = choose_side(est, self._corridor(), self.params["direction"])
        self._total = 0.0
        self._wait_since: float | None = None
        if not in_corridor(est, self._corridor()):
            self.feedback_message = "already clear of the joist"
            return Status.SUCCESS
        return self._step(est)

    def _step(self, est: Any) -> Any:
        d = lateral_to_clear(est, self._corridor(), self._side) + 0.02
        d = min(d, self.params["max_distance_m"] - self._total)
        if d <= 0.01:
            raise PlanRefused(f"joist not clear after {self._total:.2f} m of sidestepping")
        self._total += d
        self.feedback_message = (f"sidestep {'left' if self._side > 0 else 'right'} {d:.2f} m "
                                 f"(total {self._total:.2f} m)")
        return self.context.moves.sidestep(self._side * d)

    def finished(self) -> Status:
        now = self.context.now()
        if self._wait_since is None:
            self._wait_since = now
        stamp = self.read(keys.STAMP)
        if stamp is None or stamp < self._wait_since:
            if now - self._wait_since > self.params["perception_timeout_s"]:
                self.feedback_message = "no fresh frame after the sidestep"
                return Status.FAILURE
            self.feedback_message = "waiting for a frame taken after the step"
            return Status.RUNNING
        self._wait_since = None
        est = self._passed()
        if est is None or lateral_to_clear(est, self._corridor(), self._side) <= 0.0 \
                or not in_corridor(est, self._corridor()):
            self.feedback_message = f"clear after {self._total:.2f} m"
            return Status.SUCCESS
        return self.submit(lambda: self._step(est))

    def _passed(self) -> Any:
        """The joist being passed, in base_footprint now: its track while it is known, else
        the held estimate."""
        track_id, sample = getattr(self, "_track", None), self.read(keys.POSE)
        if track_id is not None and sample is not None:
            for track in self.read(keys.TRACKS, ()):
                if track.id == track_id:
                    return track.seen_from(sample.pose)
        return self.read(keys.JOIST)
