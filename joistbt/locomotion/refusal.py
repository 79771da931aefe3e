"""The one exception a motion planner raises when it cannot make a motion from here.

``KinematicsError`` (a foot target no leg reaches) and ``ClimbRefused`` (a joist that
cannot be climbed from this stance) are both ``MotionRefused``; a leaf turns a refusal
into FAILURE with the message, while any other exception is a bug that stops the run.
"""

from __future__ import annotations

from joistbt.errors import JoistbtError


class MotionRefused(JoistbtError):
    """A motion the planner cannot make from the present stance; the message says why."""
