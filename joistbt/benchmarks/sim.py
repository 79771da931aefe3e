"""``joistbt bench sim``: how much faster than real time the simulator runs the scripted climb.

The whole scripted climb of ``joistbt sim-climb`` with the simulated L515 on at the
world's rate and resolution, and the perception pipeline (depth_to_points +
JoistDetector) run on every delivered frame, as a mission would. Prints simulated
seconds per wall second and per CPU second (the machine may be shared), and where
the time went: physics, rendering, perception, motion planning, the rest.
"""

from __future__ import annotations

import argparse
import time

from joistbt import arguments as num

NAME = "sim"
HELP = "simulated seconds per wall second for the scripted climb, camera and perception on"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--world", default="paper-test-1", help="built-in name or world file")
    parser.add_argument("--no-perception", action="store_true",
                        help="render frames but do not run the detector on them")
    parser.add_argument("--solver-iterations", type=num.whole(1, 10_000), default=None,
                        help="PyBullet solver iterations (default: the backend's 50)")
    parser.add_argument("--solver", choices=("dantzig", "pgs"), default=None,
                        help="PyBullet constraint solver (default: the backend's dantzig)")
    parser.add_argument("--physics-hz", type=num.whole(25, 10_000), default=None,
                        help="physics steps per second (default: the backend's 200)")
    parser.add_argument("--seed", type=num.seed, default=0)


def run(args: argparse.Namespace) -> int:
    import cv2
    from joistbt_pybullet import PyBulletBackend

    from joistbt.perception import DetectorConfig, JoistDetector, depth_to_points
    from joistbt.runtime.scripted import print_run, scripted_climb
    from joistbt.world import load_world

    cv2.setNumThreads(1)  # one core: the detector's OpenCV calls run in this thread
    world = load_world(args.world)
    options: dict[str, int | str] = {}
    if args.solver is not None:
        options["solver"] = args.solver
    if args.solver_iterations is not None:
        options["solver_iterations"] = args.solver_iterations
    if args.physics_hz is not None:
        options["physics_hz"] = args.physics_hz
    from joistbt.estimation.floor import floor_camera_pose
    from joistbt.perception.camera import CameraMount, DepthFrame

    detector = JoistDetector(DetectorConfig())
    prior = CameraMount().transform()
    perception = {"time": 0.0, "cpu": 0.0, "frames": 0, "found": 0}

    def on_frame(frame: DepthFrame) -> None:
        if args.no_perception:
            return
        t0, c0 = time.perf_counter(), time.thread_time()
        est = detector.detect(depth_to_points(frame, floor_camera_pose(frame, prior)))
        perception["time"] += time.perf_counter() - t0
        perception["cpu"] += time.thread_time() - c0
        perception["frames"] += 1
        perception["found"] += est is not None

    cpu0, wall0 = time.process_time(), time.perf_counter()
    with PyBulletBackend(world, seed=args.seed, camera=True, **options) as backend:
        result = scripted_climb(backend, on_frame=on_frame)
        frames = backend.camera.intrinsics
        rate = world.camera.rate_hz
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    print_run(result)
    sim = result.sim_time_s
    t = result.timing
    wall_parts = {"physics": t.get("physics", 0.0), "rendering": t.get("rendering", 0.0),
                  "perception": perception["time"], "planning": t.get("planning", 0.0)}
    cpu_parts = {"physics": t.get("physics_cpu", 0.0), "rendering": t.get("rendering_cpu", 0.0),
                 "perception": perception["cpu"], "planning": t.get("planning_cpu", 0.0)}
    wall_parts["other"] = max(0.0, wall - sum(wall_parts.values()))
    cpu_parts["other"] = max(0.0, cpu - sum(cpu_parts.values()))
    print(f"camera {frames.width}x{frames.height} at {rate:g} Hz; perception on "
          f"{perception['frames']} frames, a joist found in {perception['found']}")
    print(f"simulated {sim:.1f} s in {wall:.1f} s wall ({sim / wall:.1f}x real time), "
          f"{cpu:.1f} s CPU ({sim / cpu:.1f}x per CPU second)")
    print(f"  {'part':<10} {'wall s':>7} {'CPU s':>7} {'CPU %':>6}  sim s per CPU s alone")
    for name, seconds in wall_parts.items():
        c = cpu_parts[name]
        alone = f"{sim / c:.1f}x" if c > 0 else "-"
        print(f"  {name:<10} {seconds:7.2f} {c:7.2f} {100 * c / cpu:6.1f}  {alone}")
    sim_only = cpu - cpu_parts["planning"] - cpu_parts["perception"]
    print(f"the simulator alone (physics + rendering + control): {sim / sim_only:.1f}x per CPU "
          "second")
    return 0
