"""The random-attic study's judge: what each attic calls for, and every way a run can miss it,
on hand-made results (the study's runs are whole traverses, made by ``make docs``)."""

from __future__ import annotations

import pytest

from joistbt.experiments import attic_study as study
from joistbt.experiments.attics import attics
from joistbt.experiments.parallel import TaskError

ATTICS = attics(50, 0)


def first(want: str, spacing: float | None = None):
    return next(a for a in ATTICS if study.expected(a) == want
                and (spacing is None or a.spacing == spacing))


def result(a, outcome, status="FAILURE", crossed=(), around=(), touched=(), **kw):
    joists = [{"index": i, "crossed": i in crossed, "touched_by_body": i in touched,
               "shin_contacts": 0, "gone_around": i in around, "time_s": None}
              for i in range(len(a.world.joists))]
    return {"status": status, "outcome": outcome, "reason": kw.pop("reason", ""),
            "fell": kw.pop("fell", False), "faults": kw.pop("faults", []), "joists": joists,
            "sim_time_s": 100.0, **kw}


def test_what_an_attic_calls_for_follows_its_spacing_and_heights():
    assert study.expected(ATTICS[0]) == "refuse"  # 0.4 m, three climbable joists
    assert study.expected(ATTICS[2]) == "stop"  # 0.4 m, too high from the first joist on
    assert study.expected(ATTICS[4]) == "stop"  # 0.6 m, too high
    goal = first("goal")
    assert goal.spacing == 0.6 and "blocked" not in goal.expected
    wants = [study.expected(a) for a in ATTICS]
    assert (wants.count("goal"), wants.count("refuse"), wants.count("stop")) == (9, 17, 24)


def test_reaching_the_goal_counts_only_with_every_joist_handled():
    a = first("goal")
    climbs = {i for i, e in enumerate(a.expected) if e == "climb"}
    arounds = {i for i, e in enumerate(a.expected) if e == "around"}
    ok = result(a, "reached_goal", "SUCCESS", crossed=climbs, around=arounds)
    assert study.judge(a, ok) == ""
    short = result(a, "reached_goal", "SUCCESS", crossed=climbs - {min(climbs)}, around=arounds)
    assert study.judge(a, short) == "reached the goal without crossing a joist it could climb"
    assert study.judge(a, {**ok, "fell": True}) == "fell"
    touched = result(a, "reached_goal", "SUCCESS", crossed=climbs, around=arounds,
                     touched={min(climbs)})
    assert study.judge(a, touched) == "the body touched a joist"
    stuck = result(a, "climbed", reason="ClimbMiddle: ClimbRefused: climb middle: could not")
    assert study.judge(a, stuck) == "climb refused in ClimbMiddle"
    assert study.judge(a, result(a, "climbed", reason="time limit 900 s reached")) == \
        "time limit"
    assert study.judge(a, TaskError("ValueError", "boom")) == "run raised ValueError"


def test_a_04_m_attic_is_refused_before_any_climb_and_a_high_joist_stops_the_robot():
    a = first("refuse")
    assert study.judge(a, result(a, "refused", reason="RoomBeyondJoist: joist 2 lies")) == ""
    assert study.judge(a, result(a, "refused", crossed={0})) == \
        "climbed a joist with too little floor beyond it"
    shins = result(a, "refused")
    shins["joists"][0]["shin_contacts"] = 3
    assert study.judge(a, shins) == "refused after climbing"
    assert study.judge(a, result(a, "climbed", reason="ClimbBack: held")) == \
        "climbed instead of refuse (ClimbBack)"
    b = first("stop", spacing=0.6)
    blocked = b.expected.index("blocked")
    climbs = {i for i, e in enumerate(b.expected[:blocked]) if e == "climb"}
    stopped = result(b, "stopped", crossed=climbs,
                     reason="SidestepUntilClear: joist not clear after 2.50 m")
    assert study.judge(b, stopped) == ""
    over = result(b, "climbed", crossed=climbs | {blocked})
    assert study.judge(b, over) == "crossed a joist too high to climb"


def test_a_refusal_is_due_at_the_first_joist_with_too_little_floor_beyond_it():
    # attic 1: 0.4 m on centre, but the run turns 20 deg after the first joist, which
    # leaves 0.79 m of floor beyond it and 0.37 m beyond the second
    a = ATTICS[1]
    assert [round(g, 2) for g in a.gaps[:2]] == [0.79, 0.37]
    assert study._plan(a, study.MIN_GAP_M, a.expected) == ("refuse", 1)
    assert study.judge(a, result(a, "refused", crossed={0})) == ""
    assert study.judge(a, result(a, "refused")) == "refused before the joist it should"
    assert study.judge(a, result(a, "refused", crossed={0, 1})) == \
        "climbed a joist with too little floor beyond it"


def test_a_gap_near_the_robots_minimum_may_be_refused_or_crossed():
    # attic 4 is blocked from its first joist: replace its heights so every joist is
    # climbable, and its 0.53-0.55 m gaps (0.6 m on centre, 5-7 cm joists) are crossed
    from dataclasses import replace

    a = ATTICS[4]
    low = replace(a, world=replace(a.world, joists=tuple(
        replace(j, height=0.08) for j in a.world.joists)))
    assert study.expected(low) == "goal"
    edge = min(low.gaps)
    assert study.MIN_GAP_M < edge < study.MIN_GAP_M + study.GAP_BAND_M
    k = low.gaps.index(edge)
    refused = result(low, "refused", crossed=set(range(k)))
    assert study.judge(low, refused) == ""  # within the band: refusing there is fine too
    assert study.judge(low, result(low, "refused")) == (
        "refused instead of goal (FAILURE)" if k else "")


@pytest.mark.parametrize("name", ["attics"])
def test_the_study_is_an_experiment_of_the_results_page(name):
    from joistbt.experiments import EXPERIMENTS, default_names

    assert EXPERIMENTS[name] == "attic_study" and name in default_names()
    assert study.DEFAULT_ATTICS >= 50
