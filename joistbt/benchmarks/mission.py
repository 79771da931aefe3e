"""``joistbt bench mission``: wall time of each of the report's seven tests as a simulated
mission, simulated/wall ratio, and the tree's own tick overhead; ``--docs`` also writes
docs/results.md (the table beside the report's Tables 2.5/2.6) with a figure per test.

Numbers are printed, never asserted (timed tests flake on a shared machine).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
from pathlib import Path
from typing import Any

NAME = "mission"
HELP = "wall time, sim/wall ratio and tick overhead of the seven paper tests as missions"

PAPER = {  # Table 2.5 setup and what the report's robot did (section 2.5.4)
    "paper-test-1": ("1 m", "0 deg", "10 cm", "detected at 0.65 m; climbed"),
    "paper-test-2": ("1.5 m", "0 deg", "10 cm", "detected at 0.95, 0.56, 0.35 m; climbed"),
    "paper-test-3": ("1 m", "0 deg", "18 cm", "detected at 0.68 m, height 0.15 m; moved sideways"),
    "paper-test-4": ("1 m", "45 deg", "10 cm", "detected at 0.5 m, yaw 41.5 deg; climbed"),
    "paper-test-5": ("1 m", "60 deg", "10 cm",
                     "0.59 m / 41.5 deg, then 0.53 m / 58.9 deg; climbed"),
    "paper-test-6": ("1 m", "75 deg", "10 cm",
                     "0.66 m / 73.9 deg, then 0.46 m / 72.5 deg; climbed"),
    "paper-test-7": ("2.7 m", "0 deg", "18 cm", "6 distance estimates, error -0.07..+0.16 m; "
                     "moved sideways"),
}
WORLDS = tuple(PAPER)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--worlds", nargs="+", default=list(WORLDS), metavar="WORLD",
                   help="worlds to run (default the seven paper tests)")
    p.add_argument("--mission", default="trees/cross_joist.yaml", help="mission file")
    p.add_argument("--faults", action="store_true",
                   help="also run each with 30 %% frame drop, 2 s latency, 2 %% odometry drift")
    p.add_argument("--attics", action="store_true",
                   help="also run the attic worlds with trees/traverse_attic.yaml")
    p.add_argument("--out", type=Path, default=Path("out/bench-mission"),
                   help="where the result JSON of each run goes")
    p.add_argument("--from", dest="source", type=Path, metavar="DIR",
                   help="do not run: render --docs from result files already in DIR (as the "
                   "mission-run tests leave them with JOISTBT_RESULTS_DIR=DIR)")
    p.add_argument("--docs", type=Path, metavar="MD",
                   help="write the results page (e.g. docs/results.md) and its figures")


def _settings(world: Any, mission: str, out: Path, tag: str) -> Any:
    from joistbt.session import RunSettings

    name = world if isinstance(world, str) else world.name
    return RunSettings(mission=mission, world=world, record_gif=False,
                       detector={"forward": 3.0} if name == "paper-test-7" else {},
                       result_path=out / f"{name}{tag}.json")


def faulty_world(name: str) -> Any:
    """The world with issue 6's faults (frame drop 30 %, latency 2 s, drift 2 %)."""
    import dataclasses

    from joistbt.world import load_world

    w = load_world(name)
    return dataclasses.replace(w, camera=dataclasses.replace(w.camera, drop_rate=0.3),
                               latency_s=2.0,
                               odometry=dataclasses.replace(w.odometry, scale_error=0.02))


def run(args: argparse.Namespace) -> int:
    from joistbt.session import run_mission

    if args.source is not None:
        rows = load_rows(args.source, args.worlds)
        attics = [(p.stem, json.loads(p.read_text()))
                  for p in sorted(args.source.glob("attic-*.json"))]
        if not rows and not attics:
            print(f"no result files in {args.source}")
            return 1
        if args.docs:
            write_results_page(args.docs, rows, f"joistbt bench mission --from {args.source} "
                               f"--docs {args.docs}", attics)
            print(f"wrote {args.docs} from {len(rows) + len(attics)} results")
        return 0

    rows: list[tuple[str, dict[str, Any]]] = []
    variants = [("", False)] + ([("-faults", True)] if args.faults else [])
    header = (f"{'world':<16}{'faults':<8}{'outcome':<13}{'status':<9}{'sim s':>7}{'wall s':>8}"
              f"{'sim/wall':>9}{'ticks':>7}{'tree ms':>9}{'percep s':>9}{'plan s':>8}"
              f"{'physics s':>10}")
    print(header)
    for world in args.worlds:
        for tag, faults in variants:
            w = faulty_world(world) if faults else world
            result = run_mission(_settings(w, args.mission, args.out, tag)).result
            rows.append((world + tag, result))
            sim, wall = result["sim_time_s"], result["wall_time_s"]
            timing = result.get("backend_timing_s", {})
            print(f"{world:<16}{'yes' if faults else 'no':<8}{result['outcome']:<13}"
                  f"{result['status']:<9}{sim:7.1f}{wall:8.1f}{sim / wall:9.1f}"
                  f"{result['ticks']:7d}{result['tick_overhead_ms']:9.3f}"
                  f"{result['perception']['detect_wall_s']:9.2f}"
                  f"{result.get('planning_wall_s', 0.0):8.2f}"
                  f"{timing.get('physics', float('nan')):10.2f}", flush=True)
    attic_rows: list[tuple[str, dict[str, Any]]] = []
    if args.attics:
        from joistbt.world import builtin_worlds

        for world in [w for w in builtin_worlds() if w.startswith("attic-")]:
            settings = _settings(world, "trees/traverse_attic.yaml", args.out, "")
            result = run_mission(settings).result
            attic_rows.append((world, result))
            sim, wall = result["sim_time_s"], result["wall_time_s"]
            print(f"{world:<16}{'no':<8}{result['outcome']:<13}{result['status']:<9}{sim:7.1f}"
                  f"{wall:8.1f}{sim / wall:9.1f}{result['ticks']:7d}"
                  f"{result['tick_overhead_ms']:9.3f}", flush=True)
    rows_all = rows + attic_rows
    walls = [r["wall_time_s"] for _, r in rows_all]
    ratios = [r["sim_time_s"] / r["wall_time_s"] for _, r in rows_all]
    tick_ms = [r["tick_overhead_ms"] for _, r in rows_all]
    print(f"wall time per run: median {statistics.median(walls):.1f} s, max {max(walls):.1f} s "
          f"(goal < 10 s); sim/wall median {statistics.median(ratios):.1f}x, "
          f"min {min(ratios):.1f}x (goal >= 10x); tree tick overhead median "
          f"{statistics.median(tick_ms):.3f} ms")
    if args.docs:
        flags = [*(["--faults"] if args.faults else []), *(["--attics"] if args.attics else [])]
        write_results_page(args.docs, rows, " ".join(["joistbt bench mission", *flags, "--docs",
                                                      str(args.docs)]), attic_rows)
        print(f"wrote {args.docs}")
    return 0


# -- the results page ----------------------------------------------------------------------
def _summary(result: dict[str, Any]) -> dict[str, Any]:
    est = [e for e in result["estimates"] if e.get("truth")]
    first = result["estimates"][0] if result["estimates"] else None

    def mean_abs(key: str) -> float:
        vals = [abs(e[key] - e["truth"][key]) for e in est if e.get(key) is not None]
        return statistics.mean(vals) if vals else math.nan

    def worst(key: str) -> float:
        vals = [e[key] - e["truth"][key] for e in est if e.get(key) is not None]
        return max(vals, key=abs) if vals else math.nan

    shins = sum(j["shin_contacts"] for j in result["joists"])
    return {"first": first, "n": len(result["estimates"]), "d_mae": mean_abs("distance"),
            "d_worst": worst("distance"), "yaw_mae": mean_abs("yaw_deg"),
            "h_mae": mean_abs("height"), "h_worst": worst("height"), "shins": shins}


def _truth_words(result: dict[str, Any]) -> str:
    j = result["joists"][0] if result["joists"] else None
    if j is None:
        return "-"
    words = ["crossed" if j["crossed"] else "not crossed"]
    words.append("body touched" if j["touched_by_body"] else "body clear")
    if result["fell"]:
        words.append("FELL")
    if not j["crossed"] and result.get("final_pose"):
        words.append(f"y {result['final_pose']['y']:+.2f} m")
    return ", ".join(words)


def write_results_page(path: Path, rows: list[tuple[str, dict[str, Any]]], command: str,
                       attic_rows: list[tuple[str, dict[str, Any]]] | None = None) -> None:
    img_dir = path.parent / "img" / "results"
    img_dir.mkdir(parents=True, exist_ok=True)
    lines = ["# Results: the report's Experiment 4 as simulated missions", "",
             "Each of the report's seven tests (its Table 2.5) runs as `trees/cross_joist.yaml` "
             "in the PyBullet simulator (`joistbt run --world paper-test-N`); what happened is "
             "judged by the simulator's ground truth, not by the robot's belief. Produced by:", "",
             f"    .venv/bin/{command}", "",
             "Columns: the report's setup and result; ours: the tree's status and outcome, ground "
             "truth (crossed = body centre and all six feet past the far face), the first "
             "estimate (distance from `base_footprint` to the near edge, yaw, height), the mean "
             "absolute error of all estimates against ground truth at the same moment (distance "
             "/ yaw / height), shin contacts with the joist, simulated and wall time.", "",
             "| test | report: setup | report: result | status / outcome | ground truth | "
             "first estimate | error d / yaw / h (mean abs) | shin contacts | sim s | wall s |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for name, r in rows:
        base = name.removesuffix("-faults")
        setup = PAPER.get(base, ("", "", "", ""))
        s = _summary(r)
        f = s["first"]
        first = (f"{f['distance']:.2f} m, {f['yaw_deg']:+.1f} deg, {f['height']:.3f} m "
                 f"(t {f['t']:.1f} s)" if f else "none")
        err = (f"{s['d_mae'] * 100:.1f} cm / {s['yaw_mae']:.1f} deg / {s['h_mae'] * 100:.1f} cm"
               if s["n"] else "-")
        label = name.replace("paper-test-", "Test ") + (" (faults)" if name.endswith("faults")
                                                        else "")
        lines.append(f"| {label} | {setup[0]}, {setup[1]}, {setup[2]} | {setup[3]} | "
                     f"{r['status']} / {r['outcome']} | {_truth_words(r)} | {first} | {err} | "
                     f"{s['shins']} | {r['sim_time_s']:.1f} | {r['wall_time_s']:.1f} |")
    failing = [(n, r) for n, r in rows if r["status"] != "SUCCESS"]
    if failing:
        lines += ["", "Runs that did not succeed, with the reason the run gave:", ""]
        lines += [f"- {n}: {r['reason']}" for n, r in failing]
    t7 = next((r for n, r in rows if n == "paper-test-7"), None)
    if t7 is not None and t7["estimates"]:
        lines += ["", "## Test 7: distance estimates against ground truth (beside Table 2.6)", "",
                  "The report took 6 tape-measured estimates while walking from 2.7 m; its errors "
                  "were -0.07 .. +0.16 m. Ours, every estimate against the simulator's truth at "
                  "the moment the estimate became available (compensated for latency by "
                  "odometry):", "", "| t (s) | estimated (m) | ground truth (m) | error (m) |",
                  "|---|---|---|---|"]
        picks = t7["estimates"][:: max(1, len(t7["estimates"]) // 12)]
        for e in picks:
            if e.get("truth"):
                lines.append(f"| {e['t']:.1f} | {e['distance']:.3f} | "
                             f"{e['truth']['distance']:.3f} | "
                             f"{e['distance'] - e['truth']['distance']:+.3f} |")
    if attic_rows:
        lines += ["", "## Attic traverses (trees/traverse_attic.yaml)", "",
                  "Several joists of mixed heights and yaws before a goal line: climb the low "
                  "ones, go around the high ones. Ground truth per joist in world-file order.", "",
                  "| world | status / outcome | what the tree did | joists (truth) | sim s "
                  "| wall s |",
                  "|---|---|---|---|---|---|"]
        for name, r in attic_rows:
            joists = "; ".join(
                f"{j['index']}: {'past' if j['crossed'] else 'not past'}, "
                f"{'TOUCHED' if j['touched_by_body'] else 'body clear'}, {j['shin_contacts']} shin"
                for j in r["joists"])
            lines.append(f"| {name} | {r['status']} / {r['outcome']} | "
                         f"{', '.join(r.get('outcomes', [])) or '-'} | {joists} | "
                         f"{r['sim_time_s']:.1f} | {r['wall_time_s']:.1f} |")
        failing = [(n, r) for n, r in attic_rows if r["status"] != "SUCCESS"]
        lines += [f"- {n}: {r['reason']}" for n, r in failing]
    lines += ["", "## How the runs are set up and judged", "",
              "- World files `joistbt/worlds/paper-test-N.yaml` (the simulation's reading of Table "
              "2.5: near face 1.0 / 1.5 / 2.7 m ahead along the heading), the L515 at 320x240 and "
              "5 Hz with depth noise, dropouts and floor reflections, 0.35 s perception latency, "
              "odometry at 5 Hz with 2 % scale error and 1 deg/m heading drift.",
              "- Faults (rows marked so): 30 % of frames dropped, 2 s perception latency (the "
              "report's grid-map delay), 2 % odometry drift. The tree must still do what the "
              "report's robot did, or stop safely; the body must never touch the joist.",
              "- Perception runs on every frame (`JoistDetector`, the report's 1.0 x 1.2 x 0.4 m "
              "crop; Test 7 with its 3.0 m crop); the estimate handed to the tree is moved by the "
              "odometry travelled since the frame was captured. A joist that has come too close "
              "for the camera to see (its near edge inside the blind zone under the camera, about "
              "0.71 m ahead of the body centre) stays the closest joist until the climb is over.",
              "- Yawed joists (Tests 4-6): `AlignYaw` turns by the estimated yaw and turns again "
              "by what is left once odometry has caught up (the feet slip: 74.8 deg commanded "
              "came out 67.6 deg); the paper worlds put the joist's middle on the heading line, "
              "so once square to it the robot stands off its end and `ApproachJoist` first steps "
              "sideways in front of the part it has seen, then walks up to it.",
              "- Ground truth is the simulator's: `crossed` when the body centre and all six feet "
              "are past the far face, `touched_by_body` any contact of torso, camera or coxa "
              "brackets with the joist, `shin_contacts` contact episodes of femur or tibia."]
    lines += ["", "## Figures", "",
              "Per run: left, the path seen from above (ground truth solid, odometry dashed, "
              "joists as boxes, each estimate's near edge drawn where the robot believed it); "
              "right, estimated and true distance to the near face over time.", ""]
    for name, r in rows + (attic_rows or []):
        png = img_dir / f"{name}.png"
        plot_run(r, png, title=name)
        lines.append(f"![{name}](img/results/{png.name})")
        lines.append("")
    path.write_text("\n".join(lines) + "\n")


def plot_run(result: dict[str, Any], png: Path, title: str) -> None:
    """Top view of the run and distance estimates against truth over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    from joistbt.world import load_world

    world = load_world(result["world"])
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4.2))
    for j in world.joists:
        c, s = math.cos(j.yaw), math.sin(j.yaw)
        n, t = (c, s), (-s, c)
        hw, hl = j.width / 2, j.length / 2
        corners = [(j.x + a * hw * n[0] + b * hl * t[0], j.y + a * hw * n[1] + b * hl * t[1])
                   for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        colour = "#c98b4a" if j.height < 0.14 else "#8a4b1a"
        ax.add_patch(Polygon(corners, closed=True, color=colour, alpha=0.9))
    traj = [row for row in result.get("trajectory", []) if row[1] is not None]
    if traj:
        ax.plot([r[1] for r in traj], [r[2] for r in traj], "-", color="#1f5fbf",
                label="ground truth")
        odo = [r for r in traj if r[4] is not None]
        ax.plot([r[4] for r in odo], [r[5] for r in odo], "--", color="#7f7f7f",
                label="odometry")
    for k, e in enumerate(result["estimates"]):
        pose = _pose_at(traj, e["t"], odometry=True)
        if pose is None or "p0" not in e:
            continue
        x, y, yaw = pose[0], pose[1], math.radians(pose[2])
        c, s = math.cos(yaw), math.sin(yaw)
        pts = [(x + c * px - s * py, y + s * px + c * py) for px, py in (e["p0"], e["p1"])]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "-", color="#d62728", lw=0.8,
                alpha=0.5, label="estimated near edge" if k == 0 else None)
    ax.set_aspect("equal")
    ax.set_xlabel("world x (m)")
    ax.set_ylabel("world y (m)")
    ax.set_title(f"{title}: {result['status']} / {result['outcome']}")
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    est = [e for e in result["estimates"] if e.get("truth")]
    if est:
        bx.plot([e["t"] for e in est], [e["distance"] for e in est], "o", ms=3,
                label="estimate (compensated)")
        bx.plot([e["t"] for e in est], [e["truth"]["distance"] for e in est], "-",
                label="ground truth")
    bx.set_xlabel("time (s)")
    bx.set_ylabel("distance to near face (m)")
    bx.grid(alpha=0.3)
    bx.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=90)
    plt.close(fig)


def _pose_at(traj: list[list[Any]], t: float, odometry: bool) -> tuple[float, float, float] | None:
    if not traj:
        return None
    row = min(traj, key=lambda r: abs(r[0] - t))
    k = 4 if odometry else 1
    return None if row[k] is None else (row[k], row[k + 1], row[k + 2])


def load_rows(out: Path, worlds: list[str]) -> list[tuple[str, dict[str, Any]]]:
    """Results already written by a run (for re-rendering the page without re-running)."""
    rows = []
    for w in worlds:
        for tag in ("", "-faults"):
            p = out / f"{w}{tag}.json"
            if p.exists():
                rows.append((w + tag, json.loads(p.read_text())))
    return rows
