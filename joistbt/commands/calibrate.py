"""``joistbt calibrate --port PORT``: present positions, to fill in the robot file's calibration.

Hold every leg at the joint-zero reference (coxa along its mount yaw, femur level,
tibia straight down) and read the ``offset_deg`` that makes this pose zero; the
``servos:`` block printed last can be pasted into the robot file as it is.
"""

from __future__ import annotations

import argparse
import math
import time

from joistbt import arguments as num
from joistbt.errors import JoistbtError
from joistbt.locomotion.geometry import DEFAULT_ROBOT, RobotModel, load_robot


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("calibrate", help="print present servo positions and the zero offsets "
                                         "they imply, for the robot file")
    p.add_argument("--port", required=True, help="serial port of the U2D2, e.g. /dev/ttyUSB0")
    p.add_argument("--baud", type=num.baud, default=1_000_000)
    p.add_argument("--robot", default=DEFAULT_ROBOT, help="robot file (name or path)")
    p.add_argument("--relax", action="store_true",
                   help="torque off first so the legs can be moved by hand (support the body!)")
    p.add_argument("--watch", type=float, metavar="S",
                   help="refresh every S seconds until Ctrl-C")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from joistbt_dynamixel import control_table as ct
    from joistbt_dynamixel.bus import DynamixelBus

    if args.watch is not None and not 0.05 <= args.watch <= 3600.0:  # (NaN refused too)
        raise JoistbtError(f"--watch: expected 0.05 to 3600 s, found {args.watch}")
    robot = load_robot(args.robot)
    bus = DynamixelBus(args.port, args.baud)
    bus.open()
    try:
        if args.relax:
            bus.sync_write(ct.TORQUE_ENABLE.address, 1,
                           {c.id: b"\x00" for c in robot.servos.values()})
            print("torque off on all servos: the legs move freely")
        while True:
            counts: dict[str, int] = {}
            for name in robot.joint_names:
                reply = bus.read(robot.servos[name].id, ct.PRESENT_POSITION.address, 2)
                if reply.ok:
                    counts[name] = reply.word()
            _print(robot, counts)
            missing = [f"{robot.servos[n].id} ({n})" for n in robot.joint_names
                       if n not in counts]
            if missing:
                raise JoistbtError(f"no answer from servo(s) {', '.join(missing)}")
            if args.watch is None:
                return 0
            time.sleep(args.watch)
            print()
    finally:
        bus.close()


def _print(robot: RobotModel, counts: dict[str, int]) -> None:
    spec = robot.servo
    deg_per_count = spec.range_deg / (spec.counts - 1)
    print(f"{'ID':>2}  {'joint':<19} {'counts':>6}  {'servo_deg':>9}  {'joint_deg':>9}  "
          f"{'offset_deg if at zero':>21}")
    block = ["servos:"]
    for name in sorted(robot.joint_names, key=lambda n: robot.servos[n].id):
        ch = robot.servos[name]
        if name not in counts:
            print(f"{ch.id:>2}  {name:<19} {'-':>6}")
            continue
        c = counts[name]
        servo_deg = (c - spec.center) * deg_per_count
        joint_deg = math.degrees(ch.from_counts(c, spec))
        offset = ch.direction * servo_deg  # to_counts(0) == c
        print(f"{ch.id:>2}  {name:<19} {c:>6}  {servo_deg:>9.1f}  {joint_deg:>9.1f}  "
              f"{offset:>21.1f}")
        block.append(f"  {name + ':':<20} {{id: {ch.id}, direction: {ch.direction}, "
                     f"offset_deg: {offset:.1f}}}")
    print("\n".join(block))
