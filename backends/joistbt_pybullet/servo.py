"""The 18 simulated AX-18A servos: the shared servo model applied to PyBullet's joint motors.

Each physics step the goal (quantised to encoder counts) is approached by a
setpoint moving at the commanded Moving Speed, as the servo's own profile does,
and the joint motor may push at most the torque the servo has at its present
speed (1.8 N m stall), and at most what its compliance gives at the present
position error (the servo is a P-controller: punch, then the compliance slope).
A rigid lock instead lets six stiff legs fight each other over a few mm of foot
slip, up to stall, which the real servo does not. An overload trips as on the
real servo: its torque is switched off (the AX-18A's default Alarm Shutdown
includes overload).
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from joistbt.servo import OverloadMonitor, OverloadRule, ServoModel

# Gains of PyBullet's position motor, which tracks the moving setpoint with a velocity
# of about kp * error / dt: a first-order lag, so the joint approaches the profile's
# speed from below and never overshoots the commanded Moving Speed.
POSITION_GAIN = 0.5
VELOCITY_GAIN = 1.0


class SimServos:
    """Setpoint profiles, torque limits and overload trips for one robot body."""

    def __init__(self, client: object, body: int, joints: list[int], model: ServoModel,
                 initial: np.ndarray, rule: OverloadRule | None = None) -> None:
        self.client = client
        self._set_motors = client.setJointMotorControlArray  # type: ignore[attr-defined]
        self.body = body
        self.joints = joints
        self.model = model
        self.goal = model.quantise(initial)
        self.setpoint = np.asarray(initial, dtype=float).copy()
        self.speed = model.speed_limit(None)
        self._step_cache: tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
        self.monitor = OverloadMonitor(model, rule)
        self.torque_on = np.ones(len(joints), dtype=bool)
        n = len(joints)
        self._kp = [POSITION_GAIN] * n
        self._kd = [VELOCITY_GAIN] * n
        self._zeros = [0.0] * n
        # the torque line's constants as arrays: numpy converts a Python float every call
        self._inv_max_speed = np.full(n, 1.0 / model.max_speed)
        self._ones = np.ones(n)
        self._min_share = np.full(n, 0.05)
        self._stall = np.where(self.torque_on, model.stall_torque, 0.0)
        # step's scratch arrays, reused every physics step
        self._move, self._forces, self._error, self._cap, self._target = np.empty((5, n))

    def set_goal(self, positions: np.ndarray, speeds: np.ndarray | None) -> None:
        """New goal positions (rad) and Moving Speeds (rad/s; None = full speed)."""
        self.goal = self.model.quantise(positions)
        self.speed = self.model.speed_limit(speeds)
        self._step_cache = None

    def hold(self, present: np.ndarray) -> None:
        """Stop every joint where it is now."""
        self.goal = self.model.quantise(present)
        self.setpoint = np.asarray(present, dtype=float).copy()

    def step(self, dt: float, velocity: np.ndarray, position: np.ndarray) -> None:
        """Advance the setpoints by one physics step and hand them to the joint motors
        (``velocity`` and ``position``: the joints' present state)."""
        if self._step_cache is None or self._step_cache[0] != dt:
            # per-step speed limit and catch-up reach, and their negatives: fixed until the
            # next goal
            limit, reach = self.speed * dt, self.speed * (dt / POSITION_GAIN)
            self._step_cache = (dt, -limit, limit, -reach, reach)
        _, low, limit, back, reach = self._step_cache
        # in place: no new arrays each physics step
        move, forces, error, target = self._move, self._forces, self._error, self._target
        np.subtract(self.goal, self.setpoint, out=move)
        np.maximum(move, low, out=move)
        np.minimum(move, limit, out=move)
        np.add(self.setpoint, move, out=self.setpoint)
        # ServoModel.torque_limit inlined (this runs every physics step; the share is <= 1 by
        # construction, and torque_on is in _stall)
        np.abs(velocity, out=forces)
        np.multiply(forces, self._inv_max_speed, out=forces)
        np.subtract(self._ones, forces, out=forces)
        np.maximum(forces, self._min_share, out=forces)
        np.multiply(forces, self._stall, out=forces)
        # the motor may push only what the servo's P-controller would at this error: compliant
        # like the real servo, yet solved implicitly (stable) by the constraint solver
        np.subtract(self.setpoint, position, out=error)
        np.minimum(forces, self.model.compliance_torque(error, out=self._cap), out=forces)
        # and, lagging behind, it catches up no faster than the Moving Speed (the motor's
        # velocity target is POSITION_GAIN * (target - position) / dt)
        np.maximum(error, back, out=target)
        np.minimum(target, reach, out=target)
        np.add(position, target, out=target)
        # lists: PyBullet parses them in half the time it takes for numpy arrays
        self._set_motors(
            self.body, self.joints, p.POSITION_CONTROL, targetPositions=target.tolist(),
            targetVelocities=self._zeros, forces=forces.tolist(), positionGains=self._kp,
            velocityGains=self._kd)

    def watch(self, stamp: float, torques: np.ndarray) -> list[int]:
        """Feed measured torques; joints that just overloaded lose torque and are returned."""
        tripped = self.monitor.update(stamp, torques)
        if tripped:
            self.torque_on[tripped] = False
            self._stall = np.where(self.torque_on, self.model.stall_torque, 0.0)
        return tripped
