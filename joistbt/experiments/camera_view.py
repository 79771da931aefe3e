"""Experiment 1 (Table 2.2): how far ahead the L515 sees the floor at pitch 60, 75 and 90 deg.

Two answers side by side: the pinhole model (each image row's ray met with the
floor) and the simulated L515's depth image of an empty floor turned into points,
whose nearest and farthest valid floor points are measured along the heading
from the camera's ground projection, as the report's tape measure was.
"""

from __future__ import annotations

import math

import numpy as np

from joistbt.experiments.base import Context, Figure, Section, Table, fmt
from joistbt.perception.camera import (
    L515_MAX_RANGE_M,
    L515_MIN_RANGE_M,
    CameraIntrinsics,
    CameraMount,
)

NAME = "camera-view"
TITLE = "Experiment 1: camera pitch and view (Table 2.2)"
DEFAULT = True

PITCHES_DEG = (90.0, 75.0, 60.0)
HEIGHT_M = 0.35
TAPE_M = 4.0  # the report could measure no farther than 4 m
# Table 2.2: nearest / farthest visible floor (m); None = beyond the 4 m tape.
REPORT: dict[float, tuple[float, float | None]] = {90.0: (0.7, None), 75.0: (0.4, None),
                                                   60.0: (0.25, 1.5)}


def unavailable() -> str | None:
    return None


def pinhole_floor_band(pitch: float, height: float = HEIGHT_M,
                       intrinsics: CameraIntrinsics | None = None,
                       max_range: float = L515_MAX_RANGE_M) -> tuple[float, float]:
    """Nearest and farthest floor distance (m, along the heading from the camera's ground
    projection) seen by any image row; inf when the top row's ray never meets the floor
    within ``max_range`` of depth."""
    intr = intrinsics or CameraIntrinsics.from_fov()
    rot = CameraMount(height=height, pitch=pitch).rotation()
    rows = np.arange(intr.height, dtype=float)
    rays = np.stack([np.zeros_like(rows), (rows - intr.cy) / intr.fy, np.ones_like(rows)])
    world = rot @ rays  # (3, H) in base_footprint; optical z component is 1, so t = depth
    down = world[2] < 0
    t = np.full(rows.shape, np.inf)
    t[down] = height / -world[2][down]
    ok = down & (t >= L515_MIN_RANGE_M) & (t <= max_range)
    if not ok.any():
        return math.inf, math.inf
    dist = t[ok] * world[0][ok]
    far = math.inf if (~down).any() or (down & (t > max_range)).any() else float(dist.max())
    return float(dist.min()), far


def _far_cell(value: float | None) -> str:
    """The report's cells are '>4' past its tape; ours give the number, or 'horizon'."""
    if value is None:
        return f">{TAPE_M:g}"
    if math.isinf(value):
        return "horizon"
    return fmt(value, 2)


def run(ctx: Context) -> Section:
    rows = []
    headline: dict[str, float] = {}
    sim = _simulated_bands(ctx)
    for pitch_deg in PITCHES_DEG:
        near, far = pinhole_floor_band(math.radians(pitch_deg))
        rep_near, rep_far = REPORT[pitch_deg]
        sim_near, sim_far = sim.get(pitch_deg, (math.nan, math.nan))
        rows.append([f"{pitch_deg:g}", fmt(rep_near), _far_cell(rep_far), fmt(near),
                     _far_cell(far), fmt(sim_near), _far_cell(sim_far)])
        headline[f"near_{pitch_deg:g}_m"] = near if math.isnan(sim_near) else sim_near
        headline[f"far_{pitch_deg:g}_m"] = far if math.isnan(sim_far) else sim_far
    table = Table(
        "Table 2.2: nearest / farthest visible floor (m) at 0.35 m height, from the camera's "
        "ground projection",
        ["pitch (deg)", "report nearest", "report farthest", "pinhole nearest",
         "pinhole farthest", "simulated L515 nearest", "simulated L515 farthest"],
        rows,
        note=f"'>{TAPE_M:g}': beyond the report's 4 m tape; 'horizon': the view's upper edge is "
             f"at or above the horizon, so the floor is seen to the L515's "
             f"{L515_MAX_RANGE_M:g} m range.")
    figures = [_plot(ctx)]
    return Section(
        name=NAME, title=TITLE,
        method=("The camera 0.35 m above the floor with the L515's 70 x 55 deg field of view; "
                "for each pitch the nearest and farthest floor distances ahead, once from the "
                "pinhole model and once from the PyBullet L515's depth image of an empty floor "
                "seen from the standing robot (points within 5 cm of the centre line)."),
        tables=[table], figures=figures, reading=_reading(headline), headline=headline,
        verdict=(f"the nearest visible floor matches the report within "
                 f"{max(abs(headline[f'near_{p:g}_m'] - REPORT[p][0]) for p in PITCHES_DEG):.2f}"
                 " m at all three pitches; its 1.5 m far limit at 60 deg is not reproduced (the "
                 f"simulated L515 sees the floor to {headline['far_60_m']:.1f} m)."))


def simulated_floor_band(pitch_deg: float, resolution: tuple[int, int] = (640, 480),
                         strip_m: float = 0.05) -> tuple[float, float]:
    """Nearest and farthest floor point (m ahead of the camera's ground projection) within
    ``strip_m`` of the centre line, in one frame of the PyBullet L515 on the standing robot
    in an empty world; the camera pose is the floor fit of that frame, so the body's real
    height and tilt count, as the robot itself measures them."""
    from joistbt_pybullet import PyBulletBackend

    from joistbt.estimation.floor import fit_floor
    from joistbt.perception.cloud import depth_to_points
    from joistbt.world import CameraSettings, World

    world = World(name=f"empty-floor-pitch-{pitch_deg:g}", joists=(),
                  camera=CameraSettings(pitch=math.radians(pitch_deg), width=resolution[0],
                                        height=resolution[1]))
    with PyBulletBackend(world=world) as backend:
        frame = None
        while frame is None or frame.stamp < 0.5:  # settled on its feet, a fresh frame
            backend.advance(0.1)
            frame = backend.depth_frame()
    fit = fit_floor(frame, CameraMount(pitch=math.radians(pitch_deg)).transform())
    if fit is None:
        return math.nan, math.nan
    pts = depth_to_points(frame, fit.camera_pose(0.0, 0.0))  # x, y from the camera
    floor = pts[(np.abs(pts[:, 2]) < 0.01) & (np.abs(pts[:, 1]) < strip_m)]
    if len(floor) == 0:
        return math.nan, math.nan
    ahead = floor[:, 0]
    return float(ahead.min()), float(ahead.max())


def _band_task(task: tuple[float, tuple[int, int]]) -> tuple[float, float]:
    return simulated_floor_band(*task)


def _simulated_bands(ctx: Context) -> dict[float, tuple[float, float]]:
    """Each pitch's simulated floor band, one physics run per pitch (in parallel, or on Ray)."""
    from joistbt.experiments.parallel import TaskError

    try:
        import joistbt_pybullet  # noqa: F401
    except ImportError:
        return {}
    res = (320, 240) if ctx.quick else (640, 480)
    bands = ctx.map(_band_task, [(p, res) for p in PITCHES_DEG], label="camera-view: pitches")
    bad = [b for b in bands if isinstance(b, TaskError)]
    if bad:
        raise RuntimeError(f"simulated floor band failed: {bad[0]}")
    return dict(zip(PITCHES_DEG, bands, strict=True))


def _reading(h: dict[str, float]) -> list[str]:
    text = [
        f"The nearest distances of the simulated L515 agree with the report within a few "
        "centimetres "
        f"({h['near_90_m']:.2f}/{h['near_75_m']:.2f}/{h['near_60_m']:.2f} m against "
        "0.7/0.4/0.25 m): they follow from the lower edge of a 55 deg view alone.",
    ]
    far60 = h["far_60_m"]
    text.append(
        f"The farthest floor at 60 deg does not: the depth image sees the floor out to "
        f"{far60:.1f} m (the pinhole model's upper edge), not 1.5 m. Geometry does not explain "
        "the report's number: even the L515's narrower RGB view (43 deg vertical), off which "
        "the report read its distances, would reach 2.3 m. Its 1.5 m is most likely how far a "
        "tape could be read at a grazing angle: a practical limit, not the camera's.")
    return text


def _plot(ctx: Context) -> Figure:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from joistbt.experiments.report import save_figure

    pitches = np.arange(30.0, 90.5, 0.5)
    bands = [pinhole_floor_band(math.radians(p)) for p in pitches]
    near = np.array([b[0] for b in bands])
    far = np.array([min(b[1], 10.0) for b in bands])
    fig, ax = plt.subplots(figsize=(5.5, 3.2))
    ax.fill_between(pitches, near, far, color="#9ecae1", alpha=0.6, label="visible floor (pinhole)")
    ax.plot(pitches, near, color="#08519c")
    for p, (rn, rf) in REPORT.items():
        ax.plot(p, rn, "o", color="#d62728")
        ax.plot(p, rf if rf is not None else TAPE_M, "^" if rf is None else "o", color="#d62728")
    ax.plot([], [], "o", color="#d62728", label="report (triangle: > 4 m)")
    ax.set_xlabel("camera pitch (deg, 90 = looking ahead)")
    ax.set_ylabel("distance ahead of camera (m)")
    ax.set_yscale("log")
    ax.set_ylim(0.1, 10.0)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    return save_figure(fig, ctx, "camera_view", "Visible floor band against pitch, camera 0.35 m "
                       "above the floor; the report's measurements in red.")
