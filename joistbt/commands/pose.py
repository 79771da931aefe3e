"""``joistbt pose stand|sit --backend dynamixel --port PORT``: start up, then take the pose slowly.

Exit 0 when every servo reached the pose; on a fault exit 1 naming servo and
fault (``servo 7 (right_back_coxa): overload``). After ``sit`` the torque is
switched off (the robot rests on its body); after ``stand`` the servos hold.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from joistbt import arguments as num
from joistbt.backend import BackendFault, JointTargets
from joistbt.errors import JoistbtError
from joistbt.locomotion.geometry import DEFAULT_ROBOT

if TYPE_CHECKING:
    from joistbt_dynamixel import DynamixelBackend

    from joistbt.locomotion.motion import Motion


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("pose", help="stand up or sit down on the real robot, slowly")
    p.add_argument("pose", choices=("stand", "sit"))
    p.add_argument("--backend", default="dynamixel", choices=("dynamixel",),
                   help="robot backend (only the hardware one has servos to pose)")
    p.add_argument("--port", required=True, help="serial port of the U2D2, e.g. /dev/ttyUSB0")
    p.add_argument("--baud", type=num.baud, default=1_000_000)
    p.add_argument("--robot", default=DEFAULT_ROBOT, help="robot file (name or path)")
    p.add_argument("--rate", type=float, default=25.0, help="control rate in Hz (25-50)")
    p.add_argument("--speed-scale", type=float, default=1.0,
                   help="multiply the slow pose speeds by this (0 < s <= 4; default 1)")
    p.add_argument("--drill-hang", type=float, metavar="S",
                   help="fail-safe drill: send the pose as one goal at speeds from its "
                        "duration, stop ticking S s into the move; the watchdog must stop "
                        "the robot (exit 1)")
    p.set_defaults(func=run)


def scaled_pose_params(scale: float) -> Any:
    """The slow stand/sit PoseParams with every speed times ``scale`` (0 < scale <= 4)."""
    from joistbt.locomotion import PoseParams

    if not 0.0 < scale <= 4.0:
        raise JoistbtError(f"--speed-scale: expected 0 < s <= 4, found {scale}")
    base = PoseParams()
    return dataclasses.replace(base, body_speed=base.body_speed * scale,
                               body_turn_rate=base.body_turn_rate * scale,
                               joint_speed=base.joint_speed * scale,
                               foot_speed=base.foot_speed * scale,
                               step_time=base.step_time / scale,
                               min_phase_time=base.min_phase_time / scale)


def run(args: argparse.Namespace) -> int:
    from joistbt_dynamixel import DynamixelBackend

    from joistbt.locomotion import sit_down, stand_up
    from joistbt.runtime.poses import play_and_settle
    from joistbt.runtime.shutdown import opened

    if not 25.0 <= args.rate <= 50.0:  # (a NaN is refused too)
        raise JoistbtError(f"--rate: expected 25 to 50 Hz, found {args.rate}")
    if args.drill_hang is not None and not 0.0 <= args.drill_hang <= 60.0:
        raise JoistbtError(f"--drill-hang: expected 0 to 60 s, found {args.drill_hang}")
    params = scaled_pose_params(args.speed_scale)
    backend = DynamixelBackend(port=args.port, baud=args.baud, robot=args.robot,
                               rate_hz=args.rate)
    robot = backend.robot
    # a stop signal sits the robot down slowly, torque off (joistbt.runtime.shutdown)
    with opened(backend, robot, params, stand=False):
        start = backend.joint_state().positions
        plan = stand_up if args.pose == "stand" else sit_down
        motion = plan(robot, start, params=params)
        print(f"{args.pose}: {motion.duration:.1f} s from the present pose", flush=True)
        dt = 1.0 / args.rate
        if args.drill_hang is not None:
            _drill(backend, motion, dt, args.drill_hang)
        play_and_settle(backend, robot, motion)  # a fault raises BackendFault (exit 1)
        if args.pose == "sit":
            backend.torque_off()
    print(f"{args.pose}: reached; {backend.bus.stats.sync_writes} sync writes, "
          f"{backend.bus.stats.retries} retried transaction(s)")
    return 0


def _drill(backend: DynamixelBackend, motion: Motion, dt: float, hang_after: float) -> None:
    """One far goal at speeds from the move's duration, ticked, then a hang of the loop."""
    start, end = motion.start, motion.end
    speeds = np.maximum(np.abs(end - start) / motion.duration, 0.05)
    backend.command(JointTargets(end, speeds))
    t0 = time.monotonic()
    while time.monotonic() - t0 < hang_after:
        backend.advance(dt)
        if backend.faults():
            raise BackendFault(backend.faults())
    print(f"drill: not ticking for {3 * backend.watchdog.timeout:.2f} s", flush=True)
    time.sleep(3 * backend.watchdog.timeout)
    backend.advance(dt)
    raise BackendFault(backend.faults() or backend.unreached())
