"""joistbt: behaviour-tree missions for a hexapod that sees, measures and climbs attic joists.

Data flows one way: backend -> perception -> blackboard -> conditions -> actions
-> locomotion -> backend. ``perception`` and ``locomotion`` know nothing of py_trees.
"""

import os

# A controller multiplies small matrices; OpenBLAS' worker threads only spin on them
# (measured: a simulated run's CPU doubled on 2 cores). Set before numpy loads; a user's
# own setting wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

__version__ = "0.1.0"
