"""``joistbt servos --port PORT``: a table of the robot's 18 servos, read over the bus."""

from __future__ import annotations

import argparse
import math

from joistbt import arguments as num
from joistbt.locomotion.geometry import DEFAULT_ROBOT, load_robot


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("servos", help="ping and read the 18 servos: ID, joint, model, "
                                      "position, voltage, temperature, errors")
    p.add_argument("--port", required=True, help="serial port of the U2D2, e.g. /dev/ttyUSB0")
    p.add_argument("--baud", type=num.baud, default=1_000_000,
                   help="bus baud rate (default 1000000)")
    p.add_argument("--robot", default=DEFAULT_ROBOT, help="robot file (name or path)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from joistbt_dynamixel import control_table as ct
    from joistbt_dynamixel.bus import DynamixelBus
    from joistbt_dynamixel.port import latency_timer_warning

    robot = load_robot(args.robot)
    spec = robot.servo
    bus = DynamixelBus(args.port, args.baud)
    bus.open()
    rows: list[tuple[str, ...]] = []
    bad: list[str] = []
    try:
        for ch in sorted(robot.servos.values(), key=lambda c: c.id):
            ping = bus.ping(ch.id)
            if not ping.ok:
                rows.append((str(ch.id), ch.joint, "-", "-", "-", "-",
                             f"no answer ({ping.failure})"))
                bad.append(f"{ch.id} ({ch.joint}): missing")
                continue
            errors = set(ct.decode_error(ping.error))
            model = ping.word()
            state = bus.read(ch.id, *ct.STATE_BLOCK)
            health = bus.read(ch.id, *ct.HEALTH_BLOCK)
            for reply in (state, health):
                errors |= set(ct.decode_error(reply.error))
                if not reply.ok:
                    errors.add(reply.failure)
            errors.discard("checksum")  # retried by the bus; a failure shows as "corrupt"
            position = (f"{math.degrees(ch.from_counts(state.word(), spec)):7.1f}"
                        if state.ok else "-")
            volts = f"{health.data[0] / 10:4.1f}" if health.ok else "-"
            temp = f"{health.data[1]:3d}" if health.ok else "-"
            model_text = "AX-18A" if model == ct.AX18A_MODEL_NUMBER else f"model {model}"
            if model != ct.AX18A_MODEL_NUMBER:
                errors.add(f"wrong model (expected {ct.AX18A_MODEL_NUMBER})")
            rows.append((str(ch.id), ch.joint, model_text, position, volts, temp,
                         ", ".join(sorted(errors)) or "-"))
            if errors:
                bad.append(f"{ch.id} ({ch.joint}): {', '.join(sorted(errors))}")
    finally:
        bus.close()
    header = ("ID", "joint", "model", "pos_deg", "volt", "temp_C", "errors")
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]
    for r in [header, *rows]:
        print("  ".join(c.rjust(w) if i in (0, 3, 4, 5) else c.ljust(w)
                        for i, (c, w) in enumerate(zip(r, widths, strict=True))).rstrip())
    answered = sum(1 for r in rows if r[2] != "-")
    print(f"{answered}/{len(rows)} servos answered on {args.port} at {args.baud} baud; "
          f"{bus.stats.retries} retried transaction(s)")
    warning = latency_timer_warning(args.port)
    if warning:
        print(f"warning: {warning}")
    if answered == 0:
        print("no servo answered: check the servo power (the U2D2 does not power them), "
              "the baud rate (--baud) and the cable")
    if bad:
        print("faulty or missing: " + "; ".join(bad))
        return 1
    return 0
