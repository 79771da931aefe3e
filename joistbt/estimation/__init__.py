"""State estimation: the robot's pose and its camera's pose from its own sensors only.

Leg odometry (``legs``), the camera IMU's attitude (``attitude``) and the floor in depth
frames (``floor``) are fused by ``StateEstimator`` (``estimator``). The same code runs on
every backend; it never sees ground truth. Knows nothing of py_trees.
"""

from joistbt.estimation.attitude import AttitudeConfig, AttitudeFilter
from joistbt.estimation.estimator import (
    SOURCES,
    EstimatorConfig,
    SensorProblem,
    StateEstimator,
)
from joistbt.estimation.legs import LegOdometry, LegStep

__all__ = [
    "SOURCES",
    "AttitudeConfig",
    "AttitudeFilter",
    "EstimatorConfig",
    "LegOdometry",
    "LegStep",
    "SensorProblem",
    "StateEstimator",
]
