"""Run recordings in rerun's format (.rrd): written while a mission runs, streamed to a live
viewer, and read back without one.

``RerunRecorder`` logs a run on the simulation clock (``sim_time``, and ``tick``): the
robot's estimated and true pose with its legs, the world, depth frames, the detector's
grids and lines, the planned footholds and swing paths, servo torques and temperatures,
and the tree's state at every tick with the blackboard values its leaves read
(``entities.ENTITIES`` lists them). ``read_recording`` opens a file with rerun's own
reader, and ``summary_lines`` says what the run did from the file alone.
"""

from __future__ import annotations

from joistbt.recording.entities import ENTITIES, Entity
from joistbt.recording.reader import Recording, read_recording
from joistbt.recording.summary import summary_lines

__all__ = ["ENTITIES", "Entity", "Recording", "read_recording", "summary_lines"]
