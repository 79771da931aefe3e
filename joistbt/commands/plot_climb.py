"""``joistbt plot-climb``: the three climb stages beside a joist, side view, as a PNG.

Plans the climb with the locomotion package (no simulator) and draws, per stage, the
joist box, the foot paths (sphere centres) of the front, middle and back legs, the body
centre path and body outline at the stage's start and end, with the checked margins.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from joistbt.commands._outputs import check_output_file
from joistbt.errors import JoistbtError
from joistbt.locomotion.summary import stage_summary

DEFAULT_OUTPUT = "out/climb.png"
LIMITS_M = {"height": 1.0, "width": 1.0, "distance": 5.0}  # a joist as a world file allows
COLOURS = {"front": "tab:red", "middle": "tab:green", "back": "tab:blue"}


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("plot-climb", help="draw the planned climb over a joist (side view, PNG)")
    p.add_argument("--height", type=float, default=0.10, help="joist height, m (0 < H <= 1; "
                   "default 0.10)")
    p.add_argument("--width", type=float, default=0.04, help="joist width, m (0 < W <= 1; "
                   "default 0.04)")
    p.add_argument("--distance", type=float, default=0.25,
                   help="near face ahead of base_footprint at the start, m (0 < D <= 5; "
                   "default 0.25)")
    p.add_argument("--robot", default="phantomx_ax18", help="robot file name or path")
    p.add_argument("-o", "--output", default=DEFAULT_OUTPUT,
                   help=f"PNG to write (default {DEFAULT_OUTPUT}; make docs writes docs/img/)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    for name, high in LIMITS_M.items():  # the arguments before the plan and the plotting
        value = getattr(args, name)
        if not (np.isfinite(value) and 0 < value <= high):
            raise JoistbtError(f"--{name}: expected a positive number in m, at most {high:g}, "
                               f"found {value}")
    check_output_file("-o", args.output, (".png",))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    from joistbt.locomotion import JoistGeometry, climb, load_robot
    from joistbt.locomotion.climb import BACK, FRONT, MIDDLE

    robot = load_robot(args.robot)
    joist = JoistGeometry(args.distance, args.height, args.width)
    stages = climb(robot, joist)  # ClimbRefused is a JoistbtError: printed, exit code 1
    fig, axes = plt.subplots(3, 1, figsize=(10, 6.6), sharex=True)
    offset = 0.0  # each stage's plan frame starts where the last one ended (x only)
    distance = joist.distance
    groups = {"front": FRONT, "middle": MIDDLE, "back": BACK}
    for ax, m, title in zip(axes, stages, ("1 front legs", "2 middle legs", "3 back legs"),
                            strict=True):
        here = JoistGeometry(distance, joist.height, joist.width)
        s = stage_summary(robot, m, here)
        ax.add_patch(Rectangle((joist.distance, 0.0), joist.width, joist.height,
                               color="saddlebrown", alpha=0.8, label="joist"))
        ax.axhline(0.0, color="0.3", lw=1)
        for group, legs in groups.items():
            for k, leg in enumerate(legs):
                f = m.feet[:, leg]
                ax.plot(f[:, 0] + offset, f[:, 2] + robot.collision.foot_radius,
                        color=COLOURS[group], lw=1.4, ls="-" if k == 0 else "--",
                        label=f"{group} feet" if k == 0 else None)
        ax.plot(m.body[:, 0] + offset, m.body[:, 2], color="k", lw=1.5, label="body centre")
        for i, alpha in ((0, 0.25), (-1, 0.6)):
            b = m.body[i]
            ax.add_patch(Rectangle((b[0] + offset - robot.body.length / 2,
                                    b[2] - robot.body.thickness / 2), robot.body.length,
                                   robot.body.thickness, fill=False, ec="k", alpha=alpha))
        ax.set_title(f"stage {title}: {s['duration']:.1f} s, near face {distance:.3f} m ahead "
                     f"at start; foot clearance {s['foot_clearance'] * 100:.1f} cm, leg "
                     f"{s['leg_clearance'] * 100:.1f} cm, stability {s['stability'] * 100:.1f} cm",
                     fontsize=9)
        ax.set_ylabel("height (m)")
        ax.set_aspect("equal")
        ax.set_ylim(-0.01, 0.22)
        ax.grid(alpha=0.3)
        distance -= m.displacement(m.duration).x
        offset += m.displacement(m.duration).x
    axes[0].legend(loc="upper left", fontsize=8, ncol=3)
    axes[-1].set_xlabel("x in the start frame (m): base_footprint at the start of stage 1")
    fig.suptitle(f"Climb over a {joist.height:.2f} m x {joist.width:.2f} m joist "
                 f"({robot.name}, side view, foot sphere centres)", fontsize=11)
    fig.tight_layout()
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    print(f"wrote {out}")
    return 0
