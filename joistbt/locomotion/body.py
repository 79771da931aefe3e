"""Body moves with all six feet down: raise, lower, lean (roll/pitch), turn the body, shift."""

from __future__ import annotations

import numpy as np

from joistbt.locomotion.geometry import RobotModel
from joistbt.locomotion.motion import Motion
from joistbt.locomotion.params import BODY_PRESS, PoseParams
from joistbt.locomotion.plan import Planner
from joistbt.locomotion.stance import body_time, infer_stance, resolve_start


def body_move(robot: RobotModel, height: float | None = None, roll: float = 0.0,
              pitch: float = 0.0, yaw: float = 0.0, shift_x: float = 0.0, shift_y: float = 0.0,
              start: np.ndarray | None = None, params: PoseParams | None = None) -> Motion:
    """Move the body over planted feet to ``height`` (m above the floor, None keeps it), tilted
    to ``roll``/``pitch`` (rad, absolute), turned by ``yaw`` (rad) and shifted by
    ``shift_x``/``shift_y`` (m) from where it stands now. Positive pitch lowers the front."""
    p = params or PoseParams()
    q0 = resolve_start(robot, start)
    body, feet, _ = infer_stance(robot, q0)
    h = body[2] if height is None else height
    if not 0.0 < h <= robot.max_body_height + 1e-9:
        raise ValueError(f"height: expected 0 < height <= {robot.max_body_height:.3f} m "
                         f"(the robot's maximum body height), found {h:.3f} m")
    target = np.array([shift_x, shift_y, h, roll, pitch, yaw])
    plan = Planner(robot, "body_move", body, feet, start_joints=q0)
    plan.move(body_time(p, body, target), body=target)
    return plan.build()


def body_press(robot: RobotModel, start: np.ndarray | None = None, press: float = BODY_PRESS,
               params: PoseParams | None = None) -> tuple[Motion, Motion]:
    """Raise the body ``press`` m over planted feet and lower it back (negative: down and up),
    so all six feet carry the load again (``BODY_PRESS``). Returns the two moves."""
    q0 = resolve_start(robot, start)
    height = float(infer_stance(robot, q0)[0][2])
    up = body_move(robot, height=height + press, start=q0, params=params)
    down = body_move(robot, height=height, start=up.end, params=params)
    return up, down
