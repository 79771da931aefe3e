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

from collections.abc import Sequence

import numpy as np
import pybullet as p

from joistbt.servo import OverloadMonitor, OverloadRule, ServoModel

# Gains of PyBullet's position motor, which tracks the moving setpoint with a velocity
# of about kp * error / dt: a first-order lag, so the joint approaches the profile's
# speed from below and never overshoots the commanded Moving Speed.
POSITION_GAIN = 0.5
VELOCITY_GAIN = 1.0


class SimServos:
    """Setpoint profiles, torque limits and overload trips for one robot body.

    The per-step arithmetic runs on Python floats: on 18 joints numpy's per-call overhead
    costs more than the arithmetic (same IEEE operations in the same order, so the same
    bits as the vectorised form).
    """

    def __init__(self, client: object, body: int, joints: list[int], model: ServoModel,
                 initial: np.ndarray, rule: OverloadRule | None = None) -> None:
        self.client = client
        self._set_motors = client.setJointMotorControlArray  # type: ignore[attr-defined]
        self.body = body
        self.joints = joints
        self.model = model
        self.goal = model.quantise(initial)
        self._goal: list[float] = self.goal.tolist()
        self._setpoint: list[float] = np.asarray(initial, dtype=float).tolist()
        self.speed = model.speed_limit(None)
        # per-step move limits for one dt: (dt, -limit, limit, -reach, reach), per joint
        self._limits: tuple[float, list[float], list[float], list[float], list[float]] | None = None
        self.monitor = OverloadMonitor(model, rule)
        self.torque_on = np.ones(len(joints), dtype=bool)
        n = len(joints)
        self._kp = [POSITION_GAIN] * n
        self._kd = [VELOCITY_GAIN] * n
        self._zeros = [0.0] * n
        self._stall: list[float] = [model.stall_torque] * n

    @property
    def setpoint(self) -> np.ndarray:
        """The profiles' present setpoints (rad), a copy."""
        return np.array(self._setpoint)

    def set_goal(self, positions: np.ndarray, speeds: np.ndarray | None) -> None:
        """New goal positions (rad) and Moving Speeds (rad/s; None = full speed)."""
        self.goal = self.model.quantise(positions)
        self._goal = self.goal.tolist()
        self.speed = self.model.speed_limit(speeds)
        self._limits = None

    def hold(self, present: Sequence[float] | np.ndarray) -> None:
        """Stop every joint where it is now."""
        self.goal = self.model.quantise(np.asarray(present, dtype=float))
        self._goal = self.goal.tolist()
        self._setpoint = np.asarray(present, dtype=float).tolist()

    def step(self, dt: float, velocity: Sequence[float] | np.ndarray,
             position: Sequence[float] | np.ndarray) -> None:
        """Advance the setpoints by one physics step and hand them to the joint motors
        (``velocity`` and ``position``: the joints' present state)."""
        if self._limits is None or self._limits[0] != dt:
            # per-step speed limit and catch-up reach, and their negatives: fixed until the
            # next goal
            limit, reach = self.speed * dt, self.speed * (dt / POSITION_GAIN)
            self._limits = (dt, (-limit).tolist(), limit.tolist(), (-reach).tolist(),
                            reach.tolist())
        _, lows, limits, backs, reaches = self._limits
        m = self.model
        inv_max_speed, margin, stiffness = 1.0 / m.max_speed, m.margin, m.stiffness
        punch, stall_torque = m.punch, m.stall_torque
        setpoints: list[float] = []
        targets: list[float] = []
        forces: list[float] = []
        for goal, s, low, limit, back, reach, v, q, stall in zip(
                self._goal, self._setpoint, lows, limits, backs, reaches, velocity, position,
                self._stall, strict=True):
            # the setpoint moves toward the goal at most the speed limit's step
            move = goal - s
            s += low if move < low else limit if move > limit else move
            setpoints.append(s)
            # ServoModel.torque_limit: the motor line, kept above 5 % (the share is <= 1)
            share = 1.0 - abs(v) * inv_max_speed
            force = (0.05 if share < 0.05 else share) * stall
            # the motor may push only what the servo's P-controller would at this error
            # (ServoModel.compliance_torque): compliant like the real servo, yet solved
            # implicitly (stable) by the constraint solver
            error = s - q
            cap = abs(error) - margin
            cap = (0.0 if cap < 0.0 else cap) * stiffness + punch
            if cap > stall_torque:
                cap = stall_torque
            forces.append(cap if cap < force else force)
            # and, lagging behind, it catches up no faster than the Moving Speed (the
            # motor's velocity target is POSITION_GAIN * (target - position) / dt)
            targets.append(q + (back if error < back else reach if error > reach else error))
        self._setpoint = setpoints
        self._set_motors(
            self.body, self.joints, p.POSITION_CONTROL, targetPositions=targets,
            targetVelocities=self._zeros, forces=forces, positionGains=self._kp,
            velocityGains=self._kd)

    def watch(self, stamp: float, torques: Sequence[float] | np.ndarray) -> list[int]:
        """Feed measured torques; joints that just overloaded lose torque and are returned."""
        tripped = self.monitor.update(stamp, torques)
        if tripped:
            self.torque_on[tripped] = False
            self._stall = np.where(self.torque_on, self.model.stall_torque, 0.0).tolist()
        return tripped
