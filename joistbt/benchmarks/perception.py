"""``joistbt bench perception``: per-stage speed of the joist detector, and its accuracy sweep.

Speed: median times on one 640x480 ray-cast frame on one core
(``cv2.setNumThreads(1)``), beside a plain copy of the same cloud, and the
per-frame costs outside ``detect`` at the simulator's 320x240 with a camera pose
that changes every frame, as on a walk, the floor fit among them. Accuracy
(``--accuracy``): seeded random crossing joists (centre 0.8-1.3 m ahead,
within 0.15 m of the heading line, yaw -60..60 deg, 0.08-0.20 m high,
0.04-0.06 m wide, 0.83 m long), both NaN fills on the same scenes. The scenes are
rendered from the camera's true mount, pitched ``--mount-pitch-error-deg`` off the
nominal one, and turned into points with the pose ``--pose`` names: ``estimated`` (the
floor fit of each frame, its prior the nominal mount: what the robot can know),
``nominal`` (the nominal mount, uncorrected) or ``true`` (the renderer's, privileged).
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import cv2
import numpy as np

from joistbt import arguments as num

if TYPE_CHECKING:
    from joistbt.perception.camera import DepthFrame
    from joistbt.perception.elevation import GridSpec
    from joistbt.perception.scenes import Box
    from joistbt.pose import Pose2D

NAME = "perception"
HELP = "joist detector: per-stage median times on one frame (and --accuracy sweep)"

# The report's pipeline per frame (section 2.4): cloud 0.2 s + grid map 1.5-2 s + lines 0.15 s.
REPORT_SECONDS = 0.2 + 1.5 + 0.15
POSES = ("estimated", "nominal", "true")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--repeat", type=num.positive_count, default=200,
                   help="timed runs per stage (median)")
    p.add_argument("--accuracy", action="store_true", help="also run the accuracy sweep")
    p.add_argument("--scenes", type=num.positive_count, default=40,
                   help="scenes in the accuracy sweep")
    p.add_argument("--seed", type=num.seed, default=1, help="seed of the accuracy sweep")
    p.add_argument("--forward", type=num.real(0.1, 9.0), default=1.0, help="crop length ahead (m)")
    p.add_argument("--ahead", type=num.real(0.0, 9.0), nargs=2, default=(0.8, 1.3),
                   metavar=("MIN", "MAX"),
                   help="range of the joist centres ahead of base_footprint (m)")
    p.add_argument("--camera", default="640x480", metavar="WxH",
                   help="depth image size of the accuracy sweep (the simulator's is 320x240)")
    p.add_argument("--pose", choices=POSES, default="estimated",
                   help="camera pose the accuracy sweep turns depth into points with: the "
                        "floor fit's (default), the nominal mount's, or the true one")
    p.add_argument("--mount-pitch-error-deg", type=num.real(-45.0, 45.0), default=0.0,
                   metavar="DEG",
                   help="the camera really sits this much more pitched than the nominal "
                        "mount the robot assumes (accuracy sweep)")


_MINIMA: dict[int, float] = {}


def _median_ms(fn: Callable[[], object], repeat: int) -> float:
    """Median wall time (ms) of ``fn``; the minimum is kept in ``_MINIMA`` for the report."""
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    med = float(np.median(times)) * 1e3
    _MINIMA[id(fn)] = float(np.min(times)) * 1e3
    return med


def _timed(fn: Callable[[], object], repeat: int) -> tuple[float, float]:
    """(median, minimum) wall time in ms; the minimum is what an idle core would give."""
    med = _median_ms(fn, repeat)
    return med, _MINIMA.pop(id(fn))


def _walking(camera_pose: np.ndarray, n: int = 64) -> tuple[list[np.ndarray], list[Pose2D]]:
    """``n`` copies of ``camera_pose`` that roll and bob a little each (as the body does on
    a walk), and ``n`` world poses 2 cm and 0.5 deg apart, for the per-frame costs."""
    from joistbt.pose import Pose2D

    cameras: list[np.ndarray] = []
    poses: list[Pose2D] = []
    for k in range(n):
        a = math.radians(0.1 * (k - n / 2))
        roll = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, math.cos(a), -math.sin(a), 0.0],
                         [0.0, math.sin(a), math.cos(a), 0.001 * (k % 8)], [0.0, 0.0, 0.0, 1.0]])
        cameras.append(roll @ camera_pose)
        poses.append(Pose2D(0.02 * k, 0.0, math.radians(0.5 * k)))
    return cameras, poses


def _cycling(fn: Callable[..., object], *args: Sequence[object]) -> Callable[[], object]:
    """``fn`` on the next of the ``args`` lists' items each call."""
    k = [0]

    def call() -> object:
        k[0] = (k[0] + 1) % len(args[0])
        return fn(*(a[k[0]] for a in args))
    return call


def speed(repeat: int, forward: float) -> None:
    from joistbt.estimation.floor import fit_floor
    from joistbt.perception import DetectorConfig, ElevationMap, JoistDetector, depth_to_points
    from joistbt.perception.camera import CameraIntrinsics, CameraMount
    from joistbt.perception.elevation import grid_from_points
    from joistbt.perception.fill import fill_nan
    from joistbt.perception.lines import height_image, merge_duplicates
    from joistbt.perception.scenes import Box, Scene, render_depth

    cv2.setNumThreads(1)
    scene = Scene([Box(1.0, 0.05, math.radians(20.0), 0.10, 0.04)])
    mount = CameraMount().transform()
    frame = render_depth(scene, seed=0)
    sim_frame = render_depth(scene, intrinsics=CameraIntrinsics.from_fov(320, 240), seed=0)
    cameras, world_poses = _walking(mount)
    sim_frames = [sim_frame] * len(cameras)
    sim_clouds = [depth_to_points(sim_frame, c) for c in cameras]
    fused = ElevationMap()
    points = depth_to_points(frame, mount)
    det = JoistDetector(DetectorConfig(forward=forward))
    cfg, spec = det.config, det.spec
    grid = grid_from_points(points, spec)
    filled = fill_nan(grid, cfg.fill)
    image = height_image(filled, cfg.max_height)
    raw = det.edges.detect(image)
    segs = merge_duplicates(raw, cfg.merge_angle_deg, cfg.merge_offset_cells)
    seen = grid.heights  # the raw grid: NaN = not observed
    lines = tuple(det._measure(filled, segs, seen))

    stages = [
        ("plain copy of the cloud", points.copy),
        ("1 grid: points -> elevation grid", lambda: grid_from_points(points, spec)),
        ("2 fill: occlusion-aware min-fill", lambda: fill_nan(grid, "occlusion")),
        ("  (fill: Telea, for comparison)", lambda: fill_nan(grid, "telea")),
        ("3 lines: 8-bit image + Edge Drawing",
         lambda: det.edges.detect(height_image(filled, cfg.max_height))),
        ("4 merge + measure + closest",
         lambda: det._closest(tuple(det._measure(filled, merge_duplicates(
             raw, cfg.merge_angle_deg, cfg.merge_offset_cells), seen)), 0.0)),
        ("end to end: JoistDetector.detect", lambda: det.detect(points)),
        ("(depth image -> points, not in detect)", lambda: depth_to_points(frame, mount)),
        ("(same, 320x240, new camera pose each)",
         _cycling(depth_to_points, sim_frames, cameras)),
        ("(floor fit, 320x240, new prior each)", _cycling(fit_floor, sim_frames, cameras)),
        ("(ElevationMap.integrate, 320x240)", _cycling(fused.integrate, sim_clouds, world_poses)),
    ]
    times = {name: _timed(fn, repeat) for name, fn in stages}
    copy_ms = times["plain copy of the cloud"]
    end = times["end to end: JoistDetector.detect"]
    cloud = times["(depth image -> points, not in detect)"]
    print(f"one {frame.intrinsics.width}x{frame.intrinsics.height} frame, {len(points)} points, "
          f"crop {cfg.forward} x {cfg.lateral} m at {cfg.resolution} m, fill {cfg.fill}, "
          f"1 thread, {repeat} runs")
    print(f"{len(lines)} lines, {sum(ln.kept for ln in lines)} kept")
    print(f"  {'stage':<40s} {'median':>9s} {'min':>9s}")
    for name, (med, low) in times.items():
        print(f"  {name:<40s} {med:6.3f} ms {low:6.3f} ms")
    print(f"detect / copy: {end[0] / copy_ms[0]:.1f} x (median), {end[1] / copy_ms[1]:.1f} x (min)")
    print(f"report's pipeline ~{REPORT_SECONDS:.2f} s per frame: detect is "
          f"{REPORT_SECONDS * 1e3 / end[0]:.0f} x faster (median; "
          f"{REPORT_SECONDS * 1e3 / (end[0] + cloud[0]):.0f} x with the cloud step)")
    fit = times["(floor fit, 320x240, new prior each)"]
    sim_cloud = times["(same, 320x240, new camera pose each)"]
    print(f"floor fit / 320x240 cloud step: {fit[0] / sim_cloud[0]:.2f} x (median), "
          f"{fit[1] / sim_cloud[1]:.2f} x (min)")


def _top_extent(filled: np.ndarray, spec: GridSpec, box: Box) -> float | None:
    """How far the filled top reaches behind the near face (m): Table 2.3's joist width."""
    c, s = math.cos(box.yaw), math.sin(box.yaw)
    n = np.array([c, s]) if c * box.x + s * box.y > 0 else -np.array([c, s])
    along = np.array([-s, c])
    centre = np.array([box.x, box.y])
    face = centre - n * box.width / 2.0
    extents = []
    for t in np.linspace(-0.3, 0.3, 13):
        offs = np.arange(-0.05, 0.40, 0.0025)
        xy = face + along * t + offs[:, None] * n
        r, cc = spec.xy_to_cell(xy[:, 0], xy[:, 1])
        r, cc = np.rint(r).astype(int), np.rint(cc).astype(int)
        ok = (r >= 0) & (r < spec.rows) & (cc >= 0) & (cc < spec.cols)
        if not ok.all():
            continue
        high = filled[r, cc] > box.height / 2.0
        start = np.flatnonzero(high & (offs >= -0.02))
        if start.size == 0:
            continue
        i = start[0]
        j = i
        while j + 1 < len(high) and high[j + 1]:
            j += 1
        extents.append(offs[j] - offs[i] + 0.0025)
    return float(np.median(extents)) if extents else None


def _camera(text: str) -> tuple[int, int]:
    from joistbt.errors import JoistbtError

    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise JoistbtError(f"--camera: expected WIDTHxHEIGHT such as 640x480, found {text!r}") \
            from None
    if w < 16 or h < 16:
        raise JoistbtError(f"--camera: expected at least 16x16 pixels, found {text!r}")
    return w, h


def _pct(values: list[float], scale: float, digits: int = 2) -> str:
    """p50 / p90 / max of ``values`` times ``scale``, as the tables print them."""
    if not values:
        return "   n/a     n/a     n/a"
    return "  ".join(f"{np.percentile(values, p) * scale:6.{digits}f}" for p in (50, 90, 100))


def _camera_poses(frames: list[DepthFrame], pose: str, true_pose: np.ndarray
                  ) -> list[np.ndarray]:
    """The camera pose each frame's points are made with, and the floor fit's report."""
    from joistbt.estimation.floor import fit_floor
    from joistbt.perception.camera import CameraMount

    nominal = CameraMount()
    if pose == "true":
        print("camera pose: the renderer's true one (privileged)")
        return [true_pose] * len(frames)
    if pose == "nominal":
        print("camera pose: the nominal mount, uncorrected")
        return [nominal.transform()] * len(frames)
    poses, heights, tilts, times = [], [], [], []
    true_up = true_pose[2, :3]  # the floor normal in the optical frame
    for f in frames:
        t0 = time.perf_counter()
        fit = fit_floor(f, nominal.transform())
        times.append(time.perf_counter() - t0)
        if fit is None:
            poses.append(nominal.transform())
            continue
        poses.append(fit.camera_pose(nominal.x, nominal.y))
        heights.append(abs(fit.height - float(true_pose[2, 3])))
        tilts.append(math.degrees(math.acos(min(1.0, float(fit.normal @ true_up)))))
    print(f"camera pose: the floor fit of each frame (prior: the nominal mount), "
          f"{len(heights)}/{len(frames)} fitted, the rest at the nominal mount; "
          f"fit median {np.median(times) * 1e3:.2f} ms")
    print("  floor fit error   p50     p90     max")
    print(f"  height (mm)   {_pct(heights, 1e3)}")
    print(f"  tilt (deg)    {_pct(tilts, 1.0, 3)}")
    return poses


def accuracy(scenes: int, seed: int, forward: float, camera: tuple[int, int] = (640, 480),
             ahead: tuple[float, float] = (0.8, 1.3), pose: str = "estimated",
             mount_pitch_error: float = 0.0) -> None:
    from joistbt.perception import DetectorConfig, JoistDetector, depth_to_points
    from joistbt.perception.camera import CameraIntrinsics, CameraMount
    from joistbt.perception.scenes import Scene, crossing_scene, render_depth

    rng = np.random.default_rng(seed)
    boxes = [crossing_scene(rng, ahead) for _ in range(scenes)]
    intr = CameraIntrinsics.from_fov(*camera)
    mount = CameraMount(pitch=CameraMount().pitch + mount_pitch_error)
    frames = [render_depth(Scene([b]), intrinsics=intr, mount=mount, seed=seed * 1000 + i)
              for i, b in enumerate(boxes)]
    print(f"accuracy over {scenes} ray-cast scenes (seed {seed}, {camera[0]}x{camera[1]}, "
          f"noise 2-5 mm, 2 % dropout, reflections), joists {ahead[0]}-{ahead[1]} m ahead, "
          f"crop forward {forward} m, camera pitched {math.degrees(mount_pitch_error):+.1f} deg "
          "off the nominal mount")
    poses = _camera_poses(frames, pose, mount.transform())
    clouds = [depth_to_points(f, c) for f, c in zip(frames, poses, strict=True)]
    for fill in ("occlusion", "telea"):
        det = JoistDetector(DetectorConfig(fill=fill, forward=forward))
        errs, widths, extents = [], [], []
        for b, pts in zip(boxes, clouds, strict=True):
            res = det.analyse(pts)
            ext = _top_extent(res.filled, det.spec, b)
            if ext is not None:
                extents.append(ext - b.width)
            e = res.estimate
            if e is None:
                continue
            dyaw = (math.degrees(e.yaw - b.yaw) + 90.0) % 180.0 - 90.0
            errs.append((abs(dyaw), abs(e.distance - b.near_edge_distance()),
                         abs(e.height - b.height)))
            if e.width is not None:
                widths.append(e.width - b.width)
        a = np.array(errs) if errs else np.zeros((0, 3))

        def q(col: int, p: float, scale: float, a: np.ndarray = a) -> str:
            return f"{np.percentile(a[:, col], p) * scale:6.2f}" if len(a) else "   n/a"

        w = np.abs(widths)
        print(f"\nfill {fill}: detected {len(errs)}/{scenes} ({100.0 * len(errs) / scenes:.0f} %)")
        print("  error          p50     p90     max")
        print(f"  yaw (deg)   {q(0, 50, 1)}  {q(0, 90, 1)}  {q(0, 100, 1)}")
        print(f"  distance(cm){q(1, 50, 100)}  {q(1, 90, 100)}  {q(1, 100, 100)}")
        print(f"  height (cm) {q(2, 50, 100)}  {q(2, 90, 100)}  {q(2, 100, 100)}")
        if len(w):
            inside = 100.0 * float(np.mean(w <= 0.01))
            print(f"  width: back edge found in {len(w)}/{len(errs)}; |error| p90 "
                  f"{np.percentile(w, 90) * 100:.2f} cm, max {w.max() * 100:.2f} cm, "
                  f"{inside:.0f} % within 1 cm")
        else:
            print(f"  width: back edge found in 0/{len(errs)}")
        if extents:
            ex = np.array(extents) * 100
            print(f"  filled top behind the near face minus true width (Table 2.3's w'): "
                  f"median {np.median(ex):+.1f} cm, p90 {np.percentile(ex, 90):+.1f} cm")
    print("\nreport, Table 2.4 (6 real joists): yaw error 1-8 deg, height error 0.5-1.9 cm; "
          "Table 2.3: 4 cm joist read as 8-13 cm wide after Telea inpainting")


def run(args: argparse.Namespace) -> int:
    camera = _camera(args.camera)
    speed(max(1, args.repeat), args.forward)
    if args.accuracy:
        print()
        lo, hi = sorted(args.ahead)
        if lo <= 0:
            from joistbt.errors import JoistbtError
            raise JoistbtError(f"--ahead: expected distances > 0 m, found {lo} {hi}")
        accuracy(max(1, args.scenes), args.seed, args.forward, camera, (lo, hi), args.pose,
                 math.radians(args.mount_pitch_error_deg))
    return 0
