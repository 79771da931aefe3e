"""Experiment 2 (Table 2.3): the occlusion shadow behind a joist and the width read from the map.

The report's robot walked from 1 m up to a 10 cm x 4 cm joist until its front
feet touched it, its SLAM map fusing every frame; then the NaN region behind
the joist and the joist's width were counted off the grid by hand. Here the
same approach is ray-cast frame by frame through the L515 model, fused in an
``ElevationMap`` with the true poses, and the final map is measured per column
across the joist: the unknown run behind the far face, and the width of the
cells at least half the joist's height when the unknown cells are taken as
floor, filled by Telea inpainting, or filled by the occlusion-aware fill.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from joistbt.experiments.base import Context, Figure, Section, Table, fmt
from joistbt.locomotion.geometry import load_robot
from joistbt.perception.camera import CameraIntrinsics, CameraMount
from joistbt.perception.cloud import depth_to_points
from joistbt.perception.elevation import ElevationGrid, ElevationMap, GridSpec
from joistbt.perception.fill import fill_occlusion, fill_telea
from joistbt.perception.scenes import Box, Scene, SensorNoise, render_depth
from joistbt.pose import Pose2D

NAME = "shadow"
TITLE = "Experiment 2: pitch, occlusion shadow and joist width (Table 2.3)"
DEFAULT = True

PITCHES_DEG = (90.0, 75.0, 60.0)
JOIST_HEIGHT = 0.10
JOIST_WIDTH = 0.04
START_M = 1.0  # near face ahead of base_footprint at the start
# Table 2.3: W_NaN, width with NaN as floor, width after inpainting (m), per pitch.
REPORT: dict[float, tuple[float, float, float]] = {90.0: (0.20, 0.02, 0.13),
                                                   75.0: (0.15, 0.02, 0.10),
                                                   60.0: (0.13, 0.03, 0.08)}


def unavailable() -> str | None:
    return None


@dataclass(frozen=True)
class ShadowResult:
    """Medians over the central columns of the final map (m)."""

    pitch_deg: float
    nan_width: float
    width_nan_floor: float
    width_telea: float
    width_occlusion: float
    frames: int
    stop_distance: float


def _run_width(column: np.ndarray, threshold: float) -> tuple[int, int] | None:
    """First and last index of the longest run of cells >= threshold in one column."""
    above = np.nan_to_num(column, nan=-1.0) >= threshold
    if not above.any():
        return None
    idx = np.flatnonzero(above)
    runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
    best = max(runs, key=len)
    return int(best[0]), int(best[-1])


def measure(grid: ElevationGrid, filled: dict[str, np.ndarray], half_band_m: float = 0.25,
            height: float = JOIST_HEIGHT) -> dict[str, float]:
    """Median NaN-run length behind the joist and joist widths per fill over the central columns.

    Rows run from far (row 0) to near, so "behind" the joist is toward smaller rows.
    """
    spec = grid.spec
    res = spec.resolution
    _, cols = spec.xy_to_cell(np.array([half_band_m, -half_band_m]), np.zeros(2))
    c0, c1 = sorted(round(float(c)) for c in cols)
    nan_runs: list[float] = []
    widths: dict[str, list[float]] = {k: [] for k in ("nan_floor", *filled)}
    floor0 = np.nan_to_num(grid.heights, nan=0.0)
    layers = {"nan_floor": floor0, **filled}
    for c in range(max(0, c0), min(spec.cols, c1 + 1)):
        col = grid.heights[:, c]
        run = _run_width(floor0[:, c], height / 2.0)
        if run is None:
            continue
        far_row = run[0]
        n = 0
        r = far_row - 1
        while r >= 0 and np.isnan(col[r]):
            n += 1
            r -= 1
        nan_runs.append(n * res)
        for key, layer in layers.items():
            w = _run_width(layer[:, c], height / 2.0)
            widths[key].append((w[1] - w[0] + 1) * res if w else 0.0)
    med = {k: float(np.median(v)) if v else math.nan for k, v in widths.items()}
    med["nan_width"] = float(np.median(nan_runs)) if nan_runs else math.nan
    return med


def approach(pitch_deg: float, seed: int = 0, step_m: float = 0.05,
             resolution: tuple[int, int] = (640, 480)) -> tuple[ElevationGrid, int, float]:
    """Fuse the frames of a walk from ``START_M`` to the front feet touching the joist.

    Returns the final map cropped around the joist (from base_footprint, 1.2 m
    forward), the number of frames and the final near-face distance (m).
    """
    robot = load_robot()
    front = robot.leg("left_front")
    foot_x = front.x + robot.stance.foot_radius * math.cos(front.yaw)
    stop = foot_x + 0.01
    joist = Box(x=START_M + JOIST_WIDTH / 2.0, y=0.0, yaw=0.0, height=JOIST_HEIGHT,
                width=JOIST_WIDTH, length=0.83)
    mount = CameraMount(pitch=math.radians(pitch_deg))
    intr = CameraIntrinsics.from_fov(*resolution)
    fused = ElevationMap(size=4.0)
    travel = np.arange(0.0, START_M - stop + 1e-9, step_m)
    if travel[-1] < START_M - stop - 1e-6:
        travel = np.append(travel, START_M - stop)
    for i, x in enumerate(travel):
        pose = Pose2D(float(x), 0.0, 0.0)
        frame = render_depth(Scene([joist], robot=pose), intrinsics=intr, mount=mount,
                             noise=SensorNoise(), seed=seed * 1000 + i, stamp=float(i))
        fused.integrate(depth_to_points(frame, mount.transform()), pose)
    final = Pose2D(float(travel[-1]), 0.0, 0.0)
    spec = GridSpec(x_near=0.0, forward=1.2, lateral=1.2)
    return fused.crop(final, spec), len(travel), START_M - float(travel[-1])


def run_pitch(pitch_deg: float, seed: int = 0, quick: bool = False
              ) -> tuple[ShadowResult, ElevationGrid, dict[str, np.ndarray]]:
    """One pitch: the approach, both fills and the measurements."""
    grid, frames, stop = approach(pitch_deg, seed, step_m=0.10 if quick else 0.05,
                                  resolution=(320, 240) if quick else (640, 480))
    filled = {"telea": fill_telea(grid), "occlusion": fill_occlusion(grid)}
    m = measure(grid, filled)
    res = ShadowResult(pitch_deg, m["nan_width"], m["nan_floor"], m["telea"], m["occlusion"],
                       frames, stop)
    return res, grid, filled


def _pitch_task(task: tuple[float, int, bool]
                ) -> tuple[ShadowResult, ElevationGrid, dict[str, np.ndarray]]:
    return run_pitch(*task)


def run(ctx: Context) -> Section:
    from joistbt.experiments.parallel import TaskError

    out = ctx.map(_pitch_task, [(p, ctx.seed, ctx.quick) for p in PITCHES_DEG],
                  label="shadow: pitches")
    bad = [o for o in out if isinstance(o, TaskError)]
    if bad:
        raise RuntimeError(f"shadow approach failed: {bad[0]}")
    results = [o[0] for o in out]
    grids = [(o[1], o[2]) for o in out]
    rows = []
    headline: dict[str, float] = {}
    for r in results:
        rep = REPORT[r.pitch_deg]
        rows.append([f"{r.pitch_deg:g}", fmt(rep[0]), fmt(r.nan_width), fmt(rep[1]),
                     fmt(r.width_nan_floor), fmt(rep[2]), fmt(r.width_telea),
                     fmt(r.width_occlusion), fmt(JOIST_WIDTH)])
        key = f"{r.pitch_deg:g}"
        headline[f"nan_width_{key}_m"] = r.nan_width
        headline[f"width_nan_floor_{key}_m"] = r.width_nan_floor
        headline[f"width_telea_{key}_m"] = r.width_telea
        headline[f"width_occlusion_{key}_m"] = r.width_occlusion
    table = Table(
        "Table 2.3: NaN region behind the joist and estimated joist width (m), true width 0.04",
        ["pitch (deg)", "report W_NaN", "ours W_NaN", "report w (NaN = floor)",
         "ours w (NaN = floor)", "report w' (inpainted)", "ours w' (Telea)",
         "ours w (occlusion fill)", "true width"],
        rows,
        note=(f"Ours: median over the columns within 0.25 m of the centre line of the map fused "
              f"over {results[0].frames} frames from {START_M:g} m until the near face was "
              f"{results[0].stop_distance:.2f} m ahead of base_footprint (the front feet); width = "
              "cells at least half the joist's height."))
    return Section(
        name=NAME, title=TITLE,
        method=("A 10 cm x 4 cm joist, perpendicular, approached from 1 m in steps of "
                f"{'0.10' if ctx.quick else '0.05'} m; each step a ray-cast L515 frame "
                "(noise, dropout and floor reflections on) fused into the elevation map; the "
                "final map measured per column, for pitch 90, 75 and 60 deg."),
        tables=[table], figures=[_plot(ctx, results, grids)],
        reading=_reading(results), headline=headline,
        verdict=(f"the shadow behind the joist shrinks with pitch as in the report (ours "
                 f"{'/'.join(f'{r.nan_width:.2f}' for r in results)} m, the report "
                 "0.20/0.15/0.13 m at 90/75/60 deg); "
                 "Telea widens the 4 cm joist to "
                 f"{'/'.join(f'{r.width_telea:.2f}' for r in results)} m as the report's did, "
                 "the occlusion-aware fill (joistbt's default) keeps it at "
                 f"{'/'.join(f'{r.width_occlusion:.2f}' for r in results)} m."))


def _reading(results: list[ShadowResult]) -> list[str]:
    by = {r.pitch_deg: r for r in results}
    nan = "/".join(f"{by[p].nan_width:.2f}" for p in PITCHES_DEG)
    tel = "/".join(f"{by[p].width_telea:.2f}" for p in PITCHES_DEG)
    occ = "/".join(f"{by[p].width_occlusion:.2f}" for p in PITCHES_DEG)
    return [
        f"The shadow shrinks as the camera looks down, as the report found ({nan} m at 90/75/60 "
        "deg against 0.20/0.15/0.13 m): the fused map keeps the view of the floor behind the "
        "joist from the closest distance the lower edge of the view allowed. Ours is narrower "
        "at 75 and 60 deg; our guess is that the report's SLAM map kept less of the late, close "
        "views.",
        f"Telea inpainting widens the joist into its shadow ({tel} m against the true 0.04 m), "
        "which is the report's w' effect; the occlusion-aware fill, which fills each unknown "
        "run along the camera ray with the lower of its two known neighbours, keeps the width "
        f"at {occ} m at every pitch without assuming that unknown means floor.",
        f"Both read the 4 cm joist one or two cells wide of the truth "
        f"({by[75.0].width_nan_floor:.2f} m with NaN as floor at 75 deg): the 1 cm cells "
        "straddling the faces average points of the vertical faces with the top and the floor. "
        "The report's 2-3 cm (an underestimate) came from its SLAM map, which we do not model.",
    ]


def _plot(ctx: Context, results: list[ShadowResult],
          grids: list[tuple[ElevationGrid, dict[str, np.ndarray]]]) -> Figure:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from joistbt.experiments.report import save_figure

    fig, axes = plt.subplots(3, 3, figsize=(7.0, 5.6), sharex=True, sharey=True)
    for i, (r, (grid, filled)) in enumerate(zip(results, grids, strict=True)):
        spec = grid.spec
        x_lo, x_hi = 0.0, 0.6  # ahead of base_footprint: joist at the front feet, shadow behind
        y_half = 0.3
        r0, c0 = spec.xy_to_cell(np.array(x_hi + r.stop_distance), np.array(y_half))
        r1, c1 = spec.xy_to_cell(np.array(x_lo + r.stop_distance - 0.1), np.array(-y_half))
        sl = (slice(max(0, int(r0)), int(r1)), slice(max(0, int(c0)), int(c1)))
        for j, (title, layer) in enumerate((("map (NaN green)", grid.heights),
                                            ("Telea", filled["telea"]),
                                            ("occlusion fill", filled["occlusion"]))):
            ax = axes[i, j]
            img = layer[sl]
            shade = np.clip((np.nan_to_num(img, nan=0.0) + 0.04) / 0.16, 0.0, 1.0)
            rgb = plt.cm.gray(shade)[..., :3]  # floor dark grey, the joist's top white
            rgb[np.isnan(img)] = (0.1, 0.75, 0.2)
            ax.imshow(rgb, interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
            if i == 0:
                ax.set_title(title, fontsize=9)
            if j == 0:
                ax.set_ylabel(f"pitch {r.pitch_deg:g}", fontsize=9)
    fig.suptitle("Fused map around the joist (1 cm cells, far side up, brighter = higher)",
                 fontsize=9)
    return save_figure(fig, ctx, "shadow", "The final fused map around the joist per pitch: "
                       "raw with unknown cells in green, Telea-filled, occlusion-filled.")
