"""joistbt: behaviour-tree missions for a hexapod that sees, measures and climbs attic joists.

Data flows one way: backend -> perception -> blackboard -> conditions -> actions
-> locomotion -> backend. ``perception`` and ``locomotion`` know nothing of py_trees.
"""

__version__ = "0.1.0"
