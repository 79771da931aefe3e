"""joistbt.runtime: what runs a mission on a robot.

The perception pipeline (depth frames and estimated poses to the blackboard's estimate),
the moves adapter (a leaf's request to a planned locomotion Motion), the mission context
the leaves reach them through, the tick loop (``execution``), whole pose moves played
outside it (``poses``), a real robot's stand-up after opening and its sit-down on a stop
signal (``shutdown``), and one run end to end (``session``); ``scripted`` is a climb
without a tree, for the simulator.
"""
