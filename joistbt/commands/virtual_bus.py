"""``joistbt virtual-bus``: a firmware-like AX-18A bus on a pty, for tests and demos."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from joistbt_dynamixel import virtual_bus

    p = sub.add_parser("virtual-bus", help="serve 18 virtual AX-18A servos on a pseudo-terminal "
                                           "(prints its path; Ctrl-C to stop)")
    virtual_bus.add_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from joistbt_dynamixel import virtual_bus

    from joistbt.errors import JoistbtError

    try:
        return virtual_bus.run(args)
    except ValueError as exc:
        raise JoistbtError(str(exc)) from None
