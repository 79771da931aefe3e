"""Running whole simulated missions for the experiments, one per worker task.

A task is a plain dict (picklable, printable); the answer is the mission's
result JSON of docs/design.md section 5 trimmed to what the experiments read.
``run_mission`` in ``joistbt.runtime.session`` is the same entry point ``joistbt run``
uses, so these numbers are what a person running the command would see.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from joistbt.mission.shipped import DEFAULT_MISSION, mission_file

CLIMB_LIMIT_M = 0.14  # the mission's max_climb_height: lower joists are climbed, higher sidestepped
_KEEP = ("world", "status", "outcome", "reason", "fell", "joists", "sim_time_s", "wall_time_s",
         "estimates", "final_pose", "faults", "outcomes", "trajectory", "estimator", "attic_m",
         "attic_m_per_min")


def mission_path() -> Path:
    """The report's mission, the shipped ``cross_joist`` (``joistbt/missions/``)."""
    return mission_file(DEFAULT_MISSION)


def unavailable() -> str | None:
    """Why missions cannot run here, or None."""
    try:
        import joistbt_pybullet  # noqa: F401

        from joistbt.runtime import session  # noqa: F401
    except ImportError as exc:
        return f"the simulated mission is not installed ({exc})"
    if not mission_path().exists():
        return f"the mission file {mission_path()} is missing"
    return None


def run_world(task: dict[str, Any]) -> dict[str, Any]:
    """Run the report's mission (or the shipped ``mission`` the task names) in one world:
    ``task`` has ``world`` (name or World), optional ``detector`` (DetectorConfig
    overrides), ``seed``, ``time_limit_s`` and
    ``run_cache`` (a folder of finished runs to reuse, ``joistbt.experiments.run_cache``);
    the trimmed result comes back with the task's ``label`` and ``cpu_time_s``, the CPU
    seconds the run took (its wall time grows when the machine is shared; this does not)."""
    import cv2

    from joistbt.experiments.run_cache import cached, run_key
    from joistbt.runtime.session import RunSettings, run_mission

    cv2.setNumThreads(1)
    mission = mission_file(task["mission"]) if task.get("mission") else mission_path()
    settings = RunSettings(mission=mission, world=task["world"],
                           seed=int(task.get("seed", 0)),
                           detector=dict(task.get("detector", {})),
                           time_limit_s=float(task.get("time_limit_s", 400.0)),
                           record_frames=False, record_gif=False)
    cache = task.get("run_cache")
    key = "" if cache is None else run_key(settings.mission, task["world"], settings.seed,
                                            settings.detector, settings.time_limit_s)
    cpu0 = time.process_time()
    result = cached(None if cache is None else Path(cache), key,
                    lambda: run_mission(settings).result)
    out = {k: result.get(k) for k in _KEEP}
    out["cpu_time_s"] = time.process_time() - cpu0  # this process's CPU: a world's cost unshared
    out["label"] = task.get("label", "")
    return out



def run_failure(r: Any) -> str:
    """Why a run failed however its mission went ('run raised ValueError', 'fell', 'servo
    fault: overload, right_front_femur'), or '' (``r``: a result or a TaskError)."""
    from joistbt.experiments.parallel import TaskError

    if isinstance(r, TaskError):
        return f"run raised {r.kind}"
    if r.get("fell"):
        return "fell"
    if r.get("faults"):
        return "servo fault: " + fault_kind(str(r["faults"][0]))
    return ""


def fault_kind(fault: str) -> str:
    """'servo 3 (right_front_femur): overload (1.78 N m ...)' -> 'overload, right_front_femur'."""
    head, _, rest = fault.partition("): ")
    joint = head.rpartition("(")[2] if "(" in head else ""
    kind = rest.split(" (")[0] if rest else fault.split(":")[-1].strip()
    return f"{kind}, {joint}" if joint else kind
