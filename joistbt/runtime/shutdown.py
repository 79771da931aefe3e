"""What a stop signal (Ctrl-C, SIGTERM, SIGHUP) does to the robot, and the robot's use from
opening to closing with that stop in place.

On a ``ServoBackend`` (the real robot, the co-simulation) the robot holds, sits down slowly
and turns its torque off, so it rests on its body; a second signal skips the rest of the
sitting. On a simulator it holds: the robot stays standing where it stopped, which is
where the result finds it. Everything goes through the backend's protocol calls
(``joistbt.backend.Backend``, ``ServoBackend``); the sit is planned by locomotion.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Iterator

import numpy as np

from joistbt import signals
from joistbt.backend import Backend, BackendFault, ServoBackend
from joistbt.errors import JoistbtError
from joistbt.locomotion import Motion, PoseParams, RobotModel, sit_down
from joistbt.runtime.poses import play_and_settle, stand_up_here

SIT_FOOTPRINT_TOLERANCE = 1e-6  # m: the stop's sit puts every foot on the sitting footprint


def sit_motion(robot: RobotModel, start: np.ndarray,
               params: PoseParams | None = None) -> Motion:
    """The stop's sit from joint angles ``start``, ending exactly in the sitting pose the robot
    rests on at torque off: every foot is placed on the sitting footprint (the default
    footprint tolerance would leave a foot up to 1 mm off it unmoved, and its joints a few
    counts off)."""
    exact = dataclasses.replace(params or PoseParams(),
                                footprint_tolerance=SIT_FOOTPRINT_TOLERANCE)
    return sit_down(robot, start, params=exact)


def stop_and_sit(backend: ServoBackend, robot: RobotModel,
                 params: PoseParams | None = None) -> str:
    """After a stop signal: hold; unless a fault stopped the robot, wait until the servos are
    still, read them all afresh, and sit down slowly from there; then torque off. A second
    signal during the sit skips the rest of it (hold, wait until still, torque off).

    Returns what was done, for the run's reason (``sat down, torque off``, ...)."""
    backend.recover_link()
    first = signals.count()

    def again() -> bool:
        return signals.count() > max(first, 1)

    done = "sat down, torque off"
    try:
        backend.hold()
        if backend.faults():
            done = "held (a fault: no sitting), torque off"
        else:
            backend.warn("interrupted: sitting down slowly, then torque off")
            _still_and_read(backend)
            motion = sit_motion(robot, backend.joint_state().positions, params)
            play_and_settle(backend, robot, motion, stop=again)
            if again():
                done = "held (a second signal skipped the sitting), torque off"
                backend.hold()
                with contextlib.suppress(BackendFault, JoistbtError):
                    backend.settle(timeout=1.0)
    except (KeyboardInterrupt, BackendFault, JoistbtError):
        done = "held (sitting cut short), torque off"
        backend.recover_link()
        with contextlib.suppress(Exception):
            backend.hold()
    finally:
        backend.recover_link()
        backend.torque_off()
    if backend.link_lost():
        done = "nothing sent: the bus is lost (each servo stays at its last goal)"
    return done


def _still_and_read(backend: ServoBackend) -> None:
    """After the hold: tick until the servos are still, then read all afresh, so the sit is
    planned from where the robot stopped, not from reads taken while it moved (a mix of
    moments that would pull some servos back at the sit's start and misplace the feet the
    sit plans from). A servo that cannot reach its hold goal is sat down from where it is."""
    backend.settle()
    backend.read_all()
    if backend.faults():
        raise BackendFault(backend.faults())


def safe_stop(backend: Backend, robot: RobotModel, params: PoseParams | None = None) -> str:
    """The stop after a signal, once the tree stopped and the robot holds: a ServoBackend
    sits down and turns its torque off; a simulator stays held. Says which."""
    if isinstance(backend, ServoBackend):
        return stop_and_sit(backend, robot, params)
    return "held"


@contextlib.contextmanager
def opened(backend: Backend, robot: RobotModel, params: PoseParams | None = None,
           stand: bool = True) -> Iterator[Backend]:
    """``with opened(backend, robot):`` opens the backend, stands a ServoBackend up from
    wherever its legs are (unless ``stand`` is False), and closes it at the end.

    A stop signal (KeyboardInterrupt) during the stand-up or the block sits a ServoBackend
    down, torque off, before it closes (one during the backend's own start-up, before the
    robot stood, only turns the torque off). ``params`` set the stand's and sit's speeds."""
    with backend:
        if not isinstance(backend, ServoBackend):
            yield backend
            return
        try:
            if stand:
                stand_up_here(backend, robot, params)
            yield backend
        except KeyboardInterrupt:
            stop_and_sit(backend, robot, params)
            raise
