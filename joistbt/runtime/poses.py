"""Playing a whole move on a robot outside the tick loop: the start-up stand-up, the sit-down
after a stop signal, and ``joistbt pose stand|sit``.

The move is a locomotion ``Motion`` played by a ``MotionRunner`` that ticks
``backend.advance`` itself, then the servos settle at its end; a fault stops it at once.
The backend only carries the goals out: what the move is, locomotion plans.
"""

from __future__ import annotations

from collections.abc import Callable

from joistbt.backend import Backend, BackendFault, ServoBackend
from joistbt.locomotion import Motion, MotionRunner, PoseParams, RobotModel, stand_up


def play(backend: Backend, robot: RobotModel, motion: Motion, rate_hz: float,
         stop: Callable[[], bool] | None = None) -> bool:
    """Play ``motion`` to its end, one ``advance`` of ``1 / rate_hz`` s per runner step.

    ``stop()`` true before a step ends it early and returns False (the caller holds).
    Raises BackendFault as soon as a fault stops the robot."""
    runner = MotionRunner(backend, robot, rate_hz=rate_hz)
    runner.submit(motion)
    while runner.busy:
        if stop is not None and stop():
            return False
        runner.step()
        backend.advance(1.0 / rate_hz)
        if backend.faults():
            raise BackendFault(backend.faults())
    return True


def play_and_settle(backend: ServoBackend, robot: RobotModel, motion: Motion,
                    stop: Callable[[], bool] | None = None) -> bool:
    """Play ``motion`` at the backend's rate, then wait until every servo is still at its
    goal; False when ``stop()`` ended it early (then nothing waits).

    Raises BackendFault on a fault, or naming every servo that did not reach its goal."""
    if not play(backend, robot, motion, backend.rate_hz, stop):
        return False
    if not backend.settle():
        raise BackendFault(backend.unreached())
    return True


def stand_up_here(backend: ServoBackend, robot: RobotModel,
                  params: PoseParams | None = None) -> None:
    """Stand the robot up slowly from wherever its legs are (``locomotion.stand_up``)."""
    motion = stand_up(robot, backend.joint_state().positions, params=params)
    play_and_settle(backend, robot, motion)
