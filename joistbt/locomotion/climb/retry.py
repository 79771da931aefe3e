"""Planning a climb stage again with other body advances and footholds when it finds no way over."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from joistbt.locomotion.climb.crawl import Trials
from joistbt.locomotion.climb.joist import ClimbRefused, JoistGeometry
from joistbt.locomotion.climb.params import ClimbParams
from joistbt.locomotion.geometry import RobotModel
from joistbt.locomotion.motion import Motion


def with_finer_steps(plan_stage: Callable[..., Motion], robot: RobotModel, joist: JoistGeometry,
                     start: np.ndarray | None, params: ClimbParams | None) -> Motion:
    """Plan a stage with the default body advance; if the crawl finds no way over, plan it
    again with each of ``retry_advances`` (other body positions to cross from), then with
    each of ``retry_land_margins`` (nearer footholds past a wide or high joist)."""
    p = params or ClimbParams()
    trials: Trials = {}  # shared: each retry starts with the moves the first plan tried
    try:
        return plan_stage(robot, joist, start, p, trials)
    except ClimbRefused as exc:
        if exc.kind != "crawl":
            raise
        first = exc
    tries = [replace(p, advance=a) for a in p.retry_advances]
    for land, middle in p.retry_land_margins:
        tries += [replace(p, land_margin=land, middle_land_margin=middle, advance=a)
                  for a in (p.advance, *p.retry_advances)]
    for q in tries:
        try:
            return plan_stage(robot, joist, start, q, trials)
        except ClimbRefused as exc:
            if exc.kind != "crawl":
                raise
    raise first
