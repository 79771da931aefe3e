"""A world's layout checked: obstacles never in one another, and the standing robot's start
clear of them all; each problem says where, what was expected and found, and the move that
fixes it.

A problem between two obstacles is put at the later one in the file, naming the earlier by
its line; a problem with the start is put at the ``robot:`` line when the file has one (the
start is what to move), else at the obstacle. The standing robot is a circle about its start:
the torso and the six feet standing there, which is also the floor a turn in place sweeps.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from joistbt.errors import Mark
from joistbt.world_layout import Footprint, Push, overlapping_pairs, separation


@dataclass(frozen=True)
class Placed:
    """An obstacle's footprint and where the file writes it (None: a world built in code)."""

    footprint: Footprint
    mark: Mark | None = None


@dataclass(frozen=True)
class Start:
    """The standing robot at its start (a circle) and the file's ``robot:`` line (None: the
    default start, or a world built in code)."""

    footprint: Footprint
    mark: Mark | None = None
    default: bool = False


@dataclass(frozen=True)
class LayoutProblem:
    """One layout problem: where (None when the world has no file) and the message."""

    mark: Mark | None
    message: str


def _line(mark: Mark | None) -> str:
    return f" (line {mark.line})" if mark is not None else ""


def _m(v: float) -> str:
    """A coordinate (m) to the millimetre, never "-0.000"."""
    return f"{round(v, 3) + 0.0:.3f}"


def _to(push: Push, x: float, y: float) -> str:
    nx, ny = push.moved(x, y)
    return f"x {_m(nx)}, y {_m(ny)}"


def _pair(first: Placed, second: Placed, push: Push) -> LayoutProblem:
    a, b = first.footprint, second.footprint
    x, y = b.middle()
    return LayoutProblem(second.mark, (
        f"{b.label}: expected a footprint clear of {a.label}{_line(first.mark)}, found the "
        f"two overlapping by {push.depth:.3f} m; move {b.label} to {_to(push, x, y)} or "
        "farther from it"))


def _start(start: Start, obstacle: Placed) -> LayoutProblem | None:
    robot, fp = start.footprint, obstacle.footprint
    x, y = robot.centre
    about = f"torso and feet, {robot.radius:.3f} m about its centre"
    if start.mark is not None:  # move the robot out of the obstacle
        push = separation(fp, robot)
        if push is None:
            return None
        return LayoutProblem(start.mark, (
            f"robot: expected a start pose whose standing robot ({about}) is clear of every "
            f"obstacle, found it overlapping {fp.label}{_line(obstacle.mark)} by "
            f"{push.depth:.3f} m; start the robot at {_to(push, x, y)} or farther from it"))
    push = separation(robot, fp)  # move the obstacle off the default start
    if push is None:
        return None
    where = "the default start pose" if start.default else "the start pose"
    ox, oy = fp.middle()
    fix = ", or give the robot a start pose (robot: {x, y, yaw_deg})" if start.default else ""
    return LayoutProblem(obstacle.mark, (
        f"{fp.label}: expected a footprint clear of the standing robot at {where} (x "
        f"{_m(x)}, y {_m(y)}; {about}), found the two overlapping by "
        f"{push.depth:.3f} m; move {fp.label} to {_to(push, ox, oy)} or farther from it{fix}"))


def layout_problems(obstacles: Sequence[Placed], start: Start | None) -> list[LayoutProblem]:
    """Every pair of obstacles that overlap, then every obstacle the standing robot starts in,
    in file order."""
    out = []
    for i, k in overlapping_pairs([o.footprint for o in obstacles]):
        push = separation(obstacles[i].footprint, obstacles[k].footprint)
        if push is not None:
            out.append(_pair(obstacles[i], obstacles[k], push))
    if start is not None:
        out += [p for o in obstacles if (p := _start(start, o)) is not None]
    return out
