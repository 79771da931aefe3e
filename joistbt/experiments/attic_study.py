"""Experiment 7: the traverse mission over random attics (``joistbt.experiments.attics``).

Each attic is 3-6 long joists 0.4 or 0.6 m on centre, sometimes a yawed run, a short high
beam or clutter between the joists (``joistbt worlds --attic``). What the robot should do
follows from the attic: reach the goal line over joists 0.6 m apart that it can climb
(going around a beam), refuse a joist with too little floor beyond it to stand on (0.4 m
on centre: a 0.36 m gap, shorter than its feet) before any move to climb it, and stop,
untouched, at a long joist too high to climb: its ends lie outside the lane the mission
may use. Every run is judged by the simulator's path-aware ground truth.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

from joistbt.experiments import missions
from joistbt.experiments.attics import Attic, attics
from joistbt.experiments.base import Context, Section, Table, fmt
from joistbt.experiments.missions import CLIMB_LIMIT_M
from joistbt.experiments.parallel import TaskError

NAME = "attics"
TITLE = "Experiment 7: traverses of random attics (beyond the report)"
DEFAULT = True

DEFAULT_ATTICS = 50
QUICK_ATTICS = 1
TIME_LIMIT_S = 900.0  # six climbs at about 70 s each, a beam, the walks between


MIN_GAP_M = 0.50  # lib/climb.yaml's min_gap: the floor the robot stands on between joists
GAP_BAND_M = 0.03  # a gap this close to MIN_GAP_M may go either way (measured within 2 cm)
HEIGHT_BAND_M = 0.005  # a joist this close to the climb threshold may be climbed or not


def expected(a: Attic) -> str:
    """What the robot should do in attic ``a``: "goal", "refuse" (a joist it can climb with
    too little floor beyond it, before a joist too high) or "stop" (a long joist too high
    to climb before the goal)."""
    return _plan(a, MIN_GAP_M, a.expected)[0]


def _plan(a: Attic, min_gap: float, wants: tuple[str, ...]) -> tuple[str, int | None]:
    """(what the robot should do, the index of the joist it stops or refuses at) when gaps
    shorter than ``min_gap`` are refused and each joist asks for ``wants``: the first joist
    too high to go around, or the first climbable one with too little floor beyond it,
    decides."""
    for k, (want, gap) in enumerate(zip(wants, a.gaps, strict=True)):
        if want == "blocked":
            return "stop", k
        if want == "climb" and gap < min_gap:
            return "refuse", k
    return "goal", None


def judge(a: Attic, r: dict[str, Any] | TaskError) -> str:
    """'' when the run did what attic ``a`` calls for, else the one cause of its failure. A
    gap within GAP_BAND_M of MIN_GAP_M may be refused or crossed, a joist within
    HEIGHT_BAND_M of the climb threshold climbed or not."""
    broke = missions.run_failure(r)
    if broke or isinstance(r, TaskError):
        return broke
    truths = r.get("joists") or []
    if any(j["touched_by_body"] for j in truths):
        return "the body touched a joist"
    readings = {a.expected: None}  # the exact reading first: its cause is the one reported
    readings.update({a.wants(CLIMB_LIMIT_M + d): None for d in (-HEIGHT_BAND_M, HEIGHT_BAND_M)})
    causes = [_missed(truths, r, kinds, *_plan(a, MIN_GAP_M + d, kinds))
              for kinds in readings for d in (0.0, -GAP_BAND_M, GAP_BAND_M)]
    return "" if "" in causes else causes[0]


def _missed(truths: list[dict[str, Any]], r: dict[str, Any], kinds: tuple[str, ...],
            want: str, at: int | None) -> str:
    """'' when run ``r`` did ``want`` (at joist ``at``) in an attic whose joists ask for
    ``kinds``, else why not."""
    outcome, reason = r.get("outcome"), str(r.get("reason") or "")
    if want == "goal" and r.get("status") == "SUCCESS" and outcome == "reached_goal":
        for kind, j in zip(kinds, truths, strict=True):
            if kind == "climb" and not j["crossed"]:
                return "reached the goal without crossing a joist it could climb"
            if kind == "around" and (j["crossed"] or not j["gone_around"]):
                return "reached the goal without going around a beam"
        return ""
    if want in ("refuse", "stop") and at is not None and r.get("status") != "SUCCESS" \
            and (outcome == "refused" or want == "stop"):
        if truths[at]["crossed"]:
            return ("crossed a joist too high to climb" if want == "stop" else
                    "climbed a joist with too little floor beyond it")
        if want == "refuse" and truths[at]["shin_contacts"]:
            return "refused after climbing"
        before = zip(kinds[:at], truths[:at], strict=True)
        if any(kind == "climb" and not j["crossed"] for kind, j in before):
            return f"{'refused' if want == 'refuse' else 'stopped'} before the joist it should"
        if any(j["crossed"] for j in truths[at + 1:]):
            return "refused after climbing"
        return ""
    if "time limit" in reason:
        return "time limit"
    if "ClimbRefused" in reason:
        stage = reason.split(":")[0].strip()
        return f"climb refused in {stage}"
    head = reason.split(":")[0].strip() or str(r.get("status"))
    return f"{outcome} instead of {want} ({head})"


def unavailable() -> str | None:
    return missions.unavailable()


def run(ctx: Context) -> Section:
    n = QUICK_ATTICS if ctx.quick else DEFAULT_ATTICS
    study = attics(n, ctx.seed)
    tasks = [{"label": a.world.name, "world": a.world, "mission": "traverse_attic",
              "seed": ctx.seed * 100_000 + a.index, "time_limit_s": TIME_LIMIT_S,
              "run_cache": ctx.run_cache} for a in study]
    results = ctx.map(missions.run_world, tasks, label="attics")
    causes = [judge(a, r) for a, r in zip(study, results, strict=True)]
    runs = [r for r in results if not isinstance(r, TaskError)]
    hours = sum(float(r.get("sim_time_s") or 0.0) for r in runs) / 3600.0
    crossed = sum(sum(bool(j["crossed"]) for j in r.get("joists") or []) for r in runs)
    goal = [a for a in study if expected(a) == "goal"]
    reached = [a for a, r in zip(study, results, strict=True)
               if not isinstance(r, TaskError) and r.get("outcome") == "reached_goal"]
    rows = []
    for want in ("goal", "refuse", "stop"):
        idx = [i for i, a in enumerate(study) if expected(a) == want]
        ok = [i for i in idx if causes[i] == ""]
        time_s = [float(results[i].get("sim_time_s") or 0.0) for i in idx
                  if not isinstance(results[i], TaskError)]
        rows.append([want, str(len(idx)), f"{len(ok)}/{len(idx)}",
                     fmt(sum(time_s) / len(time_s) if time_s else math.nan, 0)])
    t_sum = Table("By what the attic calls for", ["the robot should", "attics", "did so",
                                                  "mean robot time (s)"], rows,
                  note=("goal: reach the goal line, every joist crossed, the beam gone "
                        "around; refuse: cross the joists up to the first with less than "
                        f"{MIN_GAP_M:.2f} m of floor beyond it (0.4 m on centre) and refuse "
                        "that one before any move to climb it; stop: halt, untouched, before "
                        "a long joist too high to climb (the mission goes around only what "
                        "ends within its lane, 0.85 m of the path line). A gap within "
                        f"{GAP_BAND_M * 100:.0f} cm of {MIN_GAP_M:.2f} m may be refused or "
                        "crossed."))
    counts = Counter(c for c in causes if c)
    t_fail = Table("Failures by cause", ["cause", "attics", "attic indices"],
                   [[c, str(k), ", ".join(str(i) for i, cc in enumerate(causes) if cc == c)]
                    for c, k in counts.most_common()] or [["none", "0", ""]])
    succeeded = sum(c == "" for c in causes)
    headline = {"attics": float(n), "success_rate": succeeded / n if n else math.nan,
                "goal_share": len(reached) / n if n else math.nan,
                "goal_attics_reached": (sum(a in reached for a in goal) / len(goal)
                                        if goal else math.nan),
                "joists_crossed_per_hour": crossed / hours if hours else math.nan,
                "robot_hours": hours}
    t_rate = Table("Summary", ["attics", "did what the attic calls for", "reached the goal",
                               "joists crossed", "robot time (h)", "joists crossed per hour"],
                   [[str(n), f"{succeeded} ({fmt(100 * headline['success_rate'], 0)} %)",
                     f"{len(reached)} of {n} (of the {len(goal)} passable at 0.6 m: "
                     f"{sum(a in reached for a in goal)})", str(crossed), fmt(hours, 2),
                     fmt(headline["joists_crossed_per_hour"], 0)]])
    return Section(
        name=NAME, title=TITLE,
        method=(f"{n} random attics (seed {ctx.seed}, `joistbt worlds --attic`): 3-6 long joists "
                "0.4 or 0.6 m on centre, 3.5-9 cm wide, the attic's lumber 6-20 cm high, a "
                "quarter with the last joists a run at 10-25 deg, some with a short 15-20 cm "
                "beam before or after the run and clutter between the joists. Each run is the "
                f"shipped `traverse_attic` mission with a {TIME_LIMIT_S:.0f} s limit, judged "
                "by the simulator's ground truth: crossed and gone around along the path, "
                "the body never touching a joist, never fallen."),
        tables=[t_rate, t_sum, t_fail], reading=_reading(headline, counts, len(goal)),
        headline=headline,
        verdict=(f"{succeeded} of {n} random attics handled as they call for, "
                 f"{len(reached)} reached the goal; {fmt(headline['joists_crossed_per_hour'], 0)}"
                 " joists crossed per hour of robot time; the report crossed one joist."))


def _reading(h: dict[str, float], counts: Counter[str], goal: int) -> list[str]:
    text = [f"{fmt(100 * h['success_rate'], 0)} % of {h['attics']:.0f} random attics were "
            f"handled as they call for; {fmt(100 * h['goal_share'], 0)} % of all reached the "
            f"goal line ({fmt(100 * h['goal_attics_reached'], 0)} % of the {goal} whose joists "
            f"lie 0.6 m apart and are all low enough to climb), at "
            f"{fmt(h['joists_crossed_per_hour'], 0)} joists crossed per hour of robot time."]
    if counts:
        text.append("The failures, most common first: "
                    + ", ".join(f"{c} ({k})" for c, k in counts.most_common(3)) + ".")
    return text
