"""A recording test double of the Backend: a settable clock and the commands it received."""

from __future__ import annotations

from joistbt.backend import JointTargets


class RecordingBackend:
    name = "recording"

    def __init__(self) -> None:
        self.t = 0.0
        self.commands: list[tuple[float, JointTargets]] = []
        self.advanced = 0

    def now(self) -> float:
        return self.t

    def advance(self, dt: float) -> None:  # the runner must never call this
        self.advanced += 1
        raise AssertionError("MotionRunner called backend.advance")

    def command(self, targets: JointTargets) -> None:
        self.commands.append((self.t, targets))
