"""The joist a climb stage plans over, the body height that clears it, and the refusal."""

from __future__ import annotations

import math
from dataclasses import dataclass

from joistbt.locomotion.climb.params import ClimbParams
from joistbt.locomotion.geometry import RobotModel
from joistbt.locomotion.refusal import MotionRefused


class ClimbRefused(MotionRefused):
    """The joist cannot be climbed from here: ``reason`` says why (too high, out of range...)."""

    exit_code = 1

    def __init__(self, stage: str, reason: str, kind: str = "geometry") -> None:
        self.stage = stage
        self.reason = reason
        self.kind = kind  # geometry (out of range, too high) or crawl (no way over found)
        super().__init__(f"climb {stage}: {reason}")


@dataclass(frozen=True)
class JoistGeometry:
    """A joist ahead: ``distance`` from base_footprint to its near face along +X, its
    ``height`` (top above the floor) and ``width`` (near to far face), all in m; ``yaw``
    (rad, the detector's sign) is what is left of its angle after the robot squared up.

    With a yaw the planner treats the joist as the box it sweeps across the robot's width
    (``swept``): conservative, and exact at yaw 0."""

    distance: float
    height: float
    width: float = 0.04
    yaw: float = 0.0

    @property
    def far(self) -> float:
        return self.distance + self.width

    def swept(self, half_span: float) -> tuple[float, float]:
        """Near and far x of the joist over lateral offsets within +/-``half_span`` m."""
        ext = half_span * abs(math.tan(self.yaw))
        return self.distance - ext, self.far + ext

    def faces_at(self, y: float) -> tuple[float, float]:
        """Near and far x of the joist at lateral offset ``y`` (m): its faces where a foot
        standing there meets them (counter-clockwise yaw brings the +y end nearer)."""
        near = self.distance - y * math.tan(self.yaw)
        return near, near + self.width


def climb_body_height(robot: RobotModel, joist: JoistGeometry, params: ClimbParams) -> float:
    """Body height that carries the body box ``body_clearance`` over the joist top."""
    return max(params.min_body_height,
               joist.height + robot.body.thickness / 2.0 + params.body_clearance)


def check_joist(robot: RobotModel, stage: str, joist: JoistGeometry,
                params: ClimbParams) -> float:
    """The stage's body height over ``joist``; refused when the joist cannot be climbed."""
    values = {"distance": joist.distance, "height": joist.height, "width": joist.width,
              "yaw": joist.yaw}
    bad = [f"{name} {value}" for name, value in values.items() if not math.isfinite(value)]
    if bad:
        raise ClimbRefused(stage, f"the joist estimate is not finite ({', '.join(bad)}): "
                           "nothing to plan from; measure the joist again")
    if not (joist.height > 0 and joist.width > 0):
        raise ClimbRefused(stage, f"joist height and width must be positive, found height "
                           f"{joist.height:.3f} m, width {joist.width:.3f} m")
    if joist.width > params.max_width + 1e-9:
        raise ClimbRefused(stage, f"joist too wide: {joist.width:.3f} m, more than the "
                           f"{params.max_width:.3f} m this robot's climb plans for (go around "
                           "it, or measure it again if it is not that wide)")
    h = climb_body_height(robot, joist, params)
    if h > robot.max_body_height + 1e-9:
        raise ClimbRefused(
            stage, f"joist too high: {joist.height:.3f} m needs the body at {h:.3f} m to clear "
            f"it by {params.body_clearance:.3f} m, above the robot's maximum body height "
            f"{robot.max_body_height:.3f} m (highest climbable: "
            f"{robot.max_body_height - robot.body.thickness / 2 - params.body_clearance:.3f} m)")
    return h
