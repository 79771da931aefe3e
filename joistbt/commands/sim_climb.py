"""``joistbt sim-climb``: a scripted run (no tree, no perception) over the first joist of a
world, in the simulator (``joistbt.runtime.scripted``)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from joistbt import arguments as num
from joistbt.commands._outputs import check_output_file
from joistbt.errors import JoistbtError
from joistbt.runtime.scripted import APPROACH_DISTANCE, PRESS, print_run, scripted_climb
from joistbt.world import load_world


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "sim-climb", help="scripted climb over a world's first joist in the simulator",
        description="Walk up to the first joist of WORLD and climb it (front, middle, back legs) "
        "with the locomotion stages, no tree and no perception; prints the ground truth. "
        "Exit 0 when crossed without falling or touching it with the body, 1 otherwise "
        "(a joist the planner refuses is 1 too, with its reason).")
    parser.add_argument("--world", default="paper-test-1", help="built-in name or world file")
    parser.add_argument("--gif", type=Path, help="write a third-person recording (.gif or .mp4)")
    parser.add_argument("--gui", action="store_true", help="watch in the PyBullet window")
    parser.add_argument("--seed", type=num.seed, default=0, help="simulator seed, 0 to "
                        f"{num.SEED_MAX} (default 0)")
    parser.add_argument("--camera", action="store_true",
                        help="render the L515 too (off by default: the script does not need it)")
    parser.add_argument("--approach", type=num.real(0.0, 3.0, low_open=True),
                        default=APPROACH_DISTANCE,
                        help="distance (m) to the near face where the climb starts")
    parser.add_argument("--press", type=num.real(0.0, 0.05), default=PRESS, metavar="M",
                        help="before each climb stage raise the body M metres and lower it "
                        f"back, so all six feet share the load (default {PRESS}; 0: off)")
    parser.add_argument("--climb-param", action="append", default=[], metavar="NAME=VALUE",
                        help="override a ClimbParams field (repeatable), e.g. leg_clearance=0.025")
    parser.set_defaults(func=run)


def climb_params(pairs: list[str]) -> Any:
    """ClimbParams with NAME=VALUE overrides; an unknown name is an error naming the fields."""
    from dataclasses import fields, replace

    from joistbt.errors import did_you_mean
    from joistbt.locomotion.climb import ClimbParams

    known = {f.name: f for f in fields(ClimbParams)}
    changes: dict[str, Any] = {}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        if not sep or name not in known:
            raise JoistbtError(f"--climb-param: expected NAME=VALUE with NAME one of "
                               f"{', '.join(known)}, found '{pair}'{did_you_mean(name, known)}")
        default = getattr(ClimbParams(), name)
        try:
            changes[name] = type(default)(value) if not isinstance(default, tuple) else \
                tuple(float(v) for v in value.split(","))
        except ValueError:
            raise JoistbtError(f"--climb-param {name}: expected a {type(default).__name__}, "
                               f"found '{value}'") from None
    return replace(ClimbParams(), **changes)





def run(args: argparse.Namespace) -> int:
    from joistbt_pybullet import PyBulletBackend

    if args.gif is not None and args.gif.suffix.lower() not in (".gif", ".mp4"):
        raise JoistbtError(f"--gif: expected a .gif or .mp4 file name, found '{args.gif}'")
    if args.gif is not None:
        check_output_file("--gif", args.gif)  # before the climb, not after it
    params = climb_params(args.climb_param)
    world = load_world(args.world)
    with PyBulletBackend(world, gui=args.gui, seed=args.seed, camera=args.camera) as backend:
        recorder = None
        if args.gif is not None:
            from joistbt_pybullet.record import Recorder

            recorder = Recorder(backend, every_s=0.4)
        result = scripted_climb(backend, approach=args.approach,
                                on_tick=recorder.poll if recorder else None,
                                params=params, press=args.press)
        print_run(result)
        if recorder is not None:
            path = recorder.save(args.gif, fps=12)
            print(f"wrote {path} ({len(recorder.frames)} frames, "
                  f"{path.stat().st_size / 1e6:.1f} MB)")
    return 0 if result.outcome == "climbed" else 1
