"""One mission's result (the result JSON of docs/design.md section 5) summed up against the
simulator's ground truth: the first estimate, the estimates' errors, shin contacts and what
the simulator says happened. Used by the results page's per-test table and its tests."""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class RunSummary:
    """Errors are estimate minus truth at the same moment (m; yaw in deg), over every
    estimate that has a ground truth; NaN when there is none."""

    estimates: int
    first: dict[str, Any] | None
    distance_mae: float
    yaw_mae_deg: float
    height_mae: float
    shin_contacts: int


def _errors(estimates: list[dict[str, Any]], key: str) -> list[float]:
    return [e[key] - e["truth"][key] for e in estimates
            if e.get("truth") and e.get(key) is not None and key in e["truth"]]


def _mean_abs(values: list[float]) -> float:
    return statistics.mean(abs(v) for v in values) if values else math.nan


def summarize(result: dict[str, Any]) -> RunSummary:
    """The summary of one run's result."""
    est = result.get("estimates") or []
    return RunSummary(
        estimates=len(est), first=est[0] if est else None,
        distance_mae=_mean_abs(_errors(est, "distance")),
        yaw_mae_deg=_mean_abs(_errors(est, "yaw_deg")),
        height_mae=_mean_abs(_errors(est, "height")),
        shin_contacts=sum(int(j.get("shin_contacts", 0)) for j in result.get("joists") or []))


def first_words(s: RunSummary) -> str:
    """'1.00 m, -0.1 deg, 0.103 m (t 0.6 s)': the first estimate handed to the tree."""
    f = s.first
    if f is None:
        return "none"
    return (f"{f['distance']:.2f} m, {f['yaw_deg']:+.1f} deg, {f['height']:.3f} m "
            f"(t {f['t']:.1f} s)")


def error_words(s: RunSummary) -> str:
    """'0.9 cm / 0.4 deg / 0.2 cm': mean absolute distance / yaw / height errors."""
    if not s.estimates or math.isnan(s.distance_mae):
        return "—"
    return (f"{s.distance_mae * 100:.1f} cm / {s.yaw_mae_deg:.1f} deg / "
            f"{s.height_mae * 100:.1f} cm")


def truth_words(result: dict[str, Any]) -> str:
    """What the simulator says of the first joist: crossed or not, body contact, a fall, and
    where the robot ended sideways when it did not cross."""
    joists = result.get("joists") or []
    if not joists:
        return "—"
    j = joists[0]
    words = ["crossed" if j["crossed"] else "not crossed",
             "body touched" if j["touched_by_body"] else "body clear"]
    if result.get("fell"):
        words.append("FELL")
    pose = result.get("final_pose")
    if not j["crossed"] and pose:
        words.append(f"y {pose['y']:+.2f} m")
    return ", ".join(words)
