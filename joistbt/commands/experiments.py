"""``joistbt experiments [NAME...]``: regenerate the report's chapter-2 tables and figures into
a results page, ``./out/results.md`` by default; ``--out docs`` (``make docs``) regenerates the
shipped docs/results.md."""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from joistbt import arguments as num
from joistbt.commands._outputs import check_output_folder
from joistbt.errors import JoistbtError

DEFAULT_OUT = Path("out")  # generated output never lands in the shipped docs unless asked


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from joistbt.experiments import EXPERIMENTS
    from joistbt.experiments.base import IMG_SUBDIR
    from joistbt.experiments.report import PAGE_NAME
    from joistbt.experiments.robustness import DEFAULT_WORLDS, QUICK_WORLDS

    parser = sub.add_parser(
        "experiments", help="regenerate the report's chapter-2 experiments in simulation",
        description="Run the experiments (all of the default set when none is named) and "
                    f"write DIR/{PAGE_NAME} with its figures under DIR/{IMG_SUBDIR}/.")
    parser.add_argument("names", nargs="*", metavar="NAME",
                        help=f"experiments to run: {', '.join(EXPERIMENTS)}")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, metavar="DIR",
                        help=f"where the page and its figures go (default: {DEFAULT_OUT}; "
                             "--out docs regenerates the shipped page, as make docs does)")
    parser.add_argument("--workers", type=int, default=_cores(), metavar="N",
                        help="worker processes for the sweeps (default: the usable cores)")
    parser.add_argument("--quick", action="store_true",
                        help="small sizes, the CI set (a few minutes)")
    parser.add_argument("--seed", type=num.seed, default=0, help="seed of every random draw")
    parser.add_argument("--worlds", type=int, default=None, metavar="N",
                        help="random worlds in the robustness study (default: "
                             f"{DEFAULT_WORLDS}, quick: {QUICK_WORLDS})")
    parser.add_argument("--ray-address", metavar="ADDR", default=None,
                        help="run every experiment's sweep on the Ray cluster at ADDR "
                             "(HOST:PORT of the head, ray://HOST:10001, or auto) instead of "
                             "--workers local processes; needs joistbt[ray] "
                             "(docs/experiments.md)")
    parser.add_argument("--list", action="store_true", help="list the experiments and exit")
    parser.add_argument("--no-progress", action="store_true", help="no progress output")
    parser.add_argument("--reuse-runs", type=Path, default=None, metavar="DIR",
                        help="keep finished mission runs in DIR and reuse those made by the "
                             "same code, world, seed and settings (re-rendering a page "
                             "without simulating again)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from joistbt.experiments import EXPERIMENTS, Context, default_names, load, run_experiments
    from joistbt.experiments.parallel import connect_ray
    from joistbt.experiments.report import write_page

    if args.reuse_runs is not None and args.reuse_runs.exists() and not args.reuse_runs.is_dir():
        raise JoistbtError(f"--reuse-runs {args.reuse_runs}: is a file; give a folder (it is "
                           "made when missing)")
    if args.list:
        defaults = set(default_names())
        for name in EXPERIMENTS:
            module = load(name)
            why = module.unavailable()
            flag = "default" if name in defaults else "on request"
            print(f"{name:14s} {module.TITLE} [{flag}]" + (f" - unavailable: {why}" if why else ""))
        return 0
    check_output_folder("--out", args.out)
    if args.workers < 1:
        raise JoistbtError(f"--workers must be at least 1, got {args.workers}")
    if args.worlds is not None and args.worlds < 1:
        raise JoistbtError(f"--worlds must be at least 1, got {args.worlds}")
    if args.ray_address:
        connect_ray(args.ray_address)  # before any work: a bad address or token is one line
    names = list(dict.fromkeys(args.names)) or default_names()
    ctx = Context(out_dir=args.out, quick=args.quick, workers=args.workers,
                  ray_address=args.ray_address, seed=args.seed, progress=not args.no_progress,
                  worlds=args.worlds, run_cache=args.reuse_runs)
    start, cpu0 = time.monotonic(), _cpu_seconds()
    sections = run_experiments(names, ctx)
    page = write_page(sections, ctx, _command_line(args), time.monotonic() - start,
                      _cpu_seconds() - cpu0)
    bad = [s for s in sections if s.skipped]
    for s in sections:
        state = f"not run: {s.skipped}" if s.skipped else f"{s.seconds:.1f} s"
        print(f"{s.name}: {state}")
    print(f"wrote {page}")
    return 1 if bad else 0


def _cpu_seconds() -> float:
    """CPU time of this process and its finished workers (user + system), in seconds."""
    import resource

    total = 0.0
    for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN):
        r = resource.getrusage(who)
        total += r.ru_utime + r.ru_stime
    return total


def _command_line(args: argparse.Namespace) -> list[str]:
    """The arguments as given (names, then the options that were set), for the page header."""
    out = list(args.names)
    if args.out != DEFAULT_OUT:
        out += ["--out", str(args.out)]
    out += ["--workers", str(args.workers)]
    if args.quick:
        out.append("--quick")
    if args.seed:
        out += ["--seed", str(args.seed)]
    if args.worlds is not None:
        out += ["--worlds", str(args.worlds)]
    if args.ray_address:
        out += ["--ray-address", args.ray_address]
    return out
