"""The figure of one paper test: per run (the plain world, then the one with faults) the path
seen from above and the distance estimates against the truth over time.

Left: ground truth solid, odometry dashed, the joists as boxes (light: climbable, dark:
too high), each estimate's near edge drawn where the robot believed it was. Right: the
compensated distance estimate and the true distance to the near face over time.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from joistbt.world import World

CLIMB_COLOUR, HIGH_COLOUR = "#c98b4a", "#8a4b1a"
_ODOMETRY_COLUMN, _TRUTH_COLUMN = 4, 1  # trajectory rows: [t, x, y, yaw_deg, odo x, y, yaw_deg]


def plot_runs(runs: Sequence[tuple[str, World, dict[str, Any]]], climb_limit_m: float) -> Any:
    """A matplotlib figure with one row per ``(title, world, result)``; the caller saves it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(runs), 2, figsize=(9.0, 3.4 * len(runs)), squeeze=False)
    for (top, dist), (title, world, result) in zip(axes, runs, strict=True):
        _top_view(top, title, world, result, climb_limit_m)
        _distance_over_time(dist, result)
    fig.tight_layout()
    return fig


def _top_view(ax: Any, title: str, world: World, result: dict[str, Any],
              climb_limit_m: float) -> None:
    from matplotlib.patches import Polygon

    for j in world.joists:
        c, s = math.cos(j.yaw), math.sin(j.yaw)
        hw, hl = j.width / 2, j.length / 2
        corners = [(j.x + a * hw * c - b * hl * s, j.y + a * hw * s + b * hl * c)
                   for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        ax.add_patch(Polygon(corners, closed=True, alpha=0.9,
                             color=CLIMB_COLOUR if j.height < climb_limit_m else HIGH_COLOUR))
    traj = [row for row in result.get("trajectory") or [] if row[_TRUTH_COLUMN] is not None]
    if traj:
        ax.plot([r[1] for r in traj], [r[2] for r in traj], "-", color="#1f5fbf",
                label="ground truth")
        odo = [r for r in traj if r[_ODOMETRY_COLUMN] is not None]
        ax.plot([r[4] for r in odo], [r[5] for r in odo], "--", color="#7f7f7f",
                label="odometry")
    labelled = False
    for e in result.get("estimates") or []:
        pose = _odometry_pose_at(traj, e["t"])
        if pose is None or "p0" not in e:
            continue
        x, y, yaw = pose[0], pose[1], math.radians(pose[2])
        c, s = math.cos(yaw), math.sin(yaw)
        pts = [(x + c * px - s * py, y + s * px + c * py) for px, py in (e["p0"], e["p1"])]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "-", color="#d62728", lw=0.8,
                alpha=0.5, label=None if labelled else "estimated near edge")
        labelled = True
    ax.set_aspect("equal")
    ax.set_xlabel("world x (m)")
    ax.set_ylabel("world y (m)")
    ax.set_title(f"{title}: {result.get('status')} / {result.get('outcome')}", fontsize=9)
    ax.legend(loc="best", fontsize=7)
    ax.grid(alpha=0.3)


def _distance_over_time(ax: Any, result: dict[str, Any]) -> None:
    est = [e for e in result.get("estimates") or [] if e.get("truth")]
    if est:
        ax.plot([e["t"] for e in est], [e["distance"] for e in est], "o", ms=3,
                label="estimate (compensated)")
        ax.plot([e["t"] for e in est], [e["truth"]["distance"] for e in est], "-",
                label="ground truth")
        ax.legend(loc="best", fontsize=7)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("distance to near face (m)")
    ax.grid(alpha=0.3)


def _odometry_pose_at(traj: list[list[Any]], t: float) -> tuple[float, float, float] | None:
    """The odometry pose (x, y, yaw_deg) of the trajectory sample nearest ``t``."""
    if not traj:
        return None
    row = min(traj, key=lambda r: abs(r[0] - t))
    k = _ODOMETRY_COLUMN
    return None if row[k] is None else (row[k], row[k + 1], row[k + 2])
