"""``joistbt perceive``: the joist detector on a saved cloud or a generated scene, with figures."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from joistbt import arguments as num
from joistbt.commands._outputs import check_output_folder
from joistbt.errors import JoistbtError


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser("perceive", help="detect the closest joist in a cloud or a generated scene "
                       "and write Appendix-A style figures")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--cloud", metavar="FILE", help="points (N x 3, base_footprint, m) as .npy, "
                     "or .npz holding 'points' (or a single array)")
    src.add_argument("--scene", action="store_true",
                     help="ray-cast a floor with one joist (the default when no --cloud)")
    p.add_argument("--x", type=num.real(-10.0, 10.0), default=1.0,
                   help="joist centre ahead of base_footprint (m)")
    p.add_argument("--y", type=num.real(-10.0, 10.0), default=0.0,
                   help="joist centre to the left (m)")
    p.add_argument("--yaw-deg", type=num.real(-90.0, 90.0), default=20.0,
                   help="joist yaw (deg, 0 = across)")
    p.add_argument("--height", type=num.real(high=1.0), default=0.10,
                   help="joist height (m)")
    p.add_argument("--width", type=num.real(high=1.0), default=0.04,
                   help="joist width (m)")
    p.add_argument("--length", type=num.real(high=10.0), default=0.83,
                   help="joist length (m)")
    p.add_argument("--seed", type=num.seed, default=0, help="noise seed of the generated scene")
    p.add_argument("--fill", choices=("occlusion", "telea"), default="occlusion",
                   help="NaN fill (default occlusion-aware min-fill)")
    p.add_argument("--forward", type=num.real(0.1, 9.0), default=1.0, help="crop length ahead (m)")
    p.add_argument("--out", metavar="DIR", default="out/perceive", help="where to write PNGs")
    p.set_defaults(func=run)


def _load_cloud(path: str) -> np.ndarray:
    f = Path(path)
    if f.exists() and not f.is_file():
        raise JoistbtError(f"--cloud {path}: is not a regular file (a folder, device or FIFO "
                           "is not read)")
    if not f.is_file():
        raise JoistbtError(f"--cloud {path}: no such file")
    try:
        data = np.load(f, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise JoistbtError(f"--cloud {path}: not a .npy/.npz file ({exc})") from exc
    if isinstance(data, np.lib.npyio.NpzFile):
        names = list(data.keys())
        if "points" in names:
            arr = data["points"]
        elif len(names) == 1:
            arr = data[names[0]]
        else:
            raise JoistbtError(f"--cloud {path}: expected an array named 'points', "
                               f"found {', '.join(names) or 'nothing'}")
    else:
        arr = data
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.dtype.kind not in "fiu":
        raise JoistbtError(f"--cloud {path}: expected an N x 3 array of numbers, found shape "
                           f"{arr.shape} of {arr.dtype}")
    return arr


def run(args: argparse.Namespace) -> int:
    from joistbt.perception import DetectorConfig, JoistDetector, depth_to_points
    from joistbt.perception.figures import write_figures
    from joistbt.perception.scenes import Box, Scene, render_depth

    for name in ("height", "width", "length", "forward"):
        if not getattr(args, name) > 0:
            raise JoistbtError(f"--{name} must be > 0, found {getattr(args, name)}")
    if not -90.0 < args.yaw_deg <= 90.0:
        raise JoistbtError(f"--yaw-deg must be in (-90, 90], found {args.yaw_deg}")
    check_output_folder("--out", args.out)
    det = JoistDetector(DetectorConfig(fill=args.fill, forward=args.forward))
    truth = None
    if args.cloud:
        points = _load_cloud(args.cloud)
        source = f"cloud {args.cloud} ({len(points)} points)"
    else:
        truth = Box(args.x, args.y, math.radians(args.yaw_deg), args.height, args.width,
                    args.length)
        from joistbt.estimation.floor import floor_camera_pose
        from joistbt.perception.camera import CameraMount

        frame = render_depth(Scene([truth]), seed=args.seed)
        points = depth_to_points(frame, floor_camera_pose(frame, CameraMount().transform()))
        source = (f"scene: joist at x={args.x:.2f} y={args.y:.2f} m, yaw {args.yaw_deg:.1f} deg, "
                  f"{args.height:.3f} x {args.width:.3f} x {args.length:.2f} m, seed {args.seed} "
                  f"({len(points)} points)")
    result = det.analyse(points)
    paths = write_figures(result, args.out)
    est = result.estimate
    kept = sum(ln.kept for ln in result.lines)
    print(source)
    print(f"lines: {len(result.lines)} found, {kept} kept by the height filter "
          f"(fill: {args.fill})")
    if est is None:
        print("joist: none detected")
    else:
        width = "not seen" if est.width is None else f"{est.width:.3f} m"
        print(f"joist: distance {est.distance:.3f} m, yaw {est.yaw_deg:+.1f} deg, "
              f"height {est.height:.3f} m, width {width}")
        if truth is not None:
            print(f"truth: distance {truth.near_edge_distance():.3f} m, yaw "
                  f"{math.degrees(truth.yaw):+.1f} deg, height {truth.height:.3f} m, "
                  f"width {truth.width:.3f} m")
    print("figures: " + ", ".join(str(p) for p in paths))
    return 0
