"""``joistbt bench locomotion``: the moves' numbers, measured on the planned motions.

Commanded walking speed, turning rate and sidestep speed per gait; for each climb stage
over the given joists its duration, body height, least margins (foot, leg, body, CoM) and
peak estimated static joint torque against the AX-18A's 1.8 N m stall and 0.36 N m
continuous budget; and the CPU time to plan each stage (process time, one thread).
With ``--envelope``, the planner's envelope instead: for joists 0.06-0.14 m high and
0.03-0.13 m wide, square to the robot, the planned climb's time or the stage that refused
it and why (the planner's reach, clearance, stability and torque checks; not yet
confirmed in the simulator).
"""

from __future__ import annotations

import argparse
import math
import time
from typing import TYPE_CHECKING

from joistbt import arguments as num

if TYPE_CHECKING:
    import numpy as np

NAME = "locomotion"
HELP = "gait speeds, climb stage times, margins, static torques and planning time"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--distance", type=num.real(0.0, 2.0, low_open=True), default=0.25,
                        help="near face ahead at the start of the climb, m (default 0.25)")
    parser.add_argument("--joists", default="0.06x0.03,0.10x0.04,0.13x0.03,0.13x0.08",
                        help="comma-separated HEIGHTxWIDTH in m")
    parser.add_argument("--envelope", action="store_true",
                        help="the planner's envelope over joist height x width instead")


ENVELOPE_HEIGHTS = (0.06, 0.08, 0.10, 0.12, 0.14)
ENVELOPE_WIDTHS = (0.03, 0.05, 0.07, 0.09, 0.11, 0.13)


def envelope(distance: float) -> int:
    """Print the planner's envelope: each joist's planned climb time, or the refusing stage
    with a numbered reason below the table."""
    from joistbt.locomotion import ClimbRefused, JoistGeometry, climb, load_robot

    robot = load_robot()
    print(f"planner envelope (start {distance:.2f} m, joist square to the robot): seconds of "
          "the three stages, or the stage that refused (reasons below)")
    print("height \\ width " + "".join(f"{w:>9.2f}" for w in ENVELOPE_WIDTHS))
    reasons: list[str] = []
    for h in ENVELOPE_HEIGHTS:
        cells = []
        for w in ENVELOPE_WIDTHS:
            try:
                total = sum(m.duration for m in climb(robot, JoistGeometry(distance, h, w)))
                cells.append(f"{total:9.1f}")
            except ClimbRefused as exc:
                reasons.append(f"{h:.2f} x {w:.2f}: {exc.stage}: {_first_cause(exc.reason)}")
                cells.append(f"{exc.stage[0].upper() + str(len(reasons)):>9s}")
        print(f"{h:<15.2f}" + "".join(cells))
    print("refused (F, M or B: the front, middle or back stage; the number: the reason):")
    for k, why in enumerate(reasons, 1):
        print(f"  {k}. {why}")
    return 0


def _first_cause(reason: str) -> str:
    """A crawl refusal's first noted cause with its numbers ("could not bring ... (left_back
    over the joist: left_back femur: needs 101 deg, ...; ...)" -> "left_back over the joist:
    left_back femur: needs 101 deg, ..."), without where in the plan it was found."""
    head, _, notes = reason.partition(" (")
    if not notes:
        return head
    first = notes.removesuffix(")").split("; ")[0]
    return f"{head}: {first.split(' (in ')[0]}"


def run(args: argparse.Namespace) -> int:
    from joistbt.errors import JoistbtError
    from joistbt.locomotion import (
        ClimbRefused,
        JoistGeometry,
        climb_back,
        climb_front,
        climb_middle,
        load_robot,
        sidestep,
        turn,
        walk,
    )
    from joistbt.locomotion.statics import static_torques
    from joistbt.locomotion.summary import stage_summary

    if args.envelope:
        return envelope(args.distance)
    robot = load_robot()
    print("gait      walk m/s  turn deg/s  sidestep m/s  peak static torque walking (N m)")
    for gait in ("tripod", "ripple", "wave"):
        w = walk(robot, 1.0, gait=gait)
        t = turn(robot, math.radians(90.0), gait=gait)
        s = sidestep(robot, 0.4, gait=gait)
        tau = static_torques(robot, w, stride=5).max()
        print(f"{gait:8s}  {1.0 / w.duration:8.3f}  {90.0 / t.duration:10.1f}  "
              f"{0.4 / s.duration:12.3f}  {tau:6.2f}")
    print("(over 1.0 m, 90 deg, 0.4 m from standing to standing; speeding up and slowing down"
          " included)")
    stall, cont = robot.servo.stall_torque_nm, robot.servo.continuous_torque_nm
    print(f"\nclimb stages (start {args.distance:.2f} m; torque: even share / 2x share, "
          f"stall {stall} N m, continuous {cont} N m)")
    print("joist        stage   time s  plan s  max body m  foot cm  leg cm  CoM cm  torque N m")
    for spec in args.joists.split(","):
        try:
            height, width = (float(v) for v in spec.lower().split("x"))
        except ValueError:
            raise JoistbtError(f"--joists: expected HEIGHTxWIDTH in m, found '{spec}'") from None
        start: np.ndarray | None = None
        distance = args.distance
        for name, fn in (("front", climb_front), ("middle", climb_middle), ("back", climb_back)):
            joist = JoistGeometry(distance, height, width)
            t0 = time.process_time()
            try:
                # the front stage starts standing, each later one where the one before ended
                m = climb_front(robot, joist) if start is None else fn(robot, joist, start)
            except ClimbRefused as exc:
                print(f"{spec:11s}  {name:6s}  refused: {exc.reason}")
                break
            plan = time.process_time() - t0
            row = stage_summary(robot, m, joist)
            print(f"{spec:11s}  {name:6s}  {row['duration']:6.1f}  {plan:6.2f}  "
                  f"{row['body_height']:10.3f}  {100 * row['foot_clearance']:7.1f}  "
                  f"{100 * row['leg_clearance']:6.1f}  {100 * row['stability']:6.1f}  "
                  f"{row['torque']:.2f} / {row['torque_uneven']:.2f}")
            start, distance = m.end, distance - m.displacement(m.duration).x
    return 0
