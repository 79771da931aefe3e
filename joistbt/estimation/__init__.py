"""State estimation: the robot's pose and its camera's pose from its own sensors only.

Leg odometry (``legs``), the camera IMU's attitude (``attitude``), the floor in depth
frames (``floor``) and the frames' scan registration (``registration``) are fused by
``StateEstimator`` (``estimator``). The same code runs on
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
from joistbt.estimation.registration import RegistrationConfig, ScanRegistration

__all__ = [
    "SOURCES",
    "AttitudeConfig",
    "AttitudeFilter",
    "EstimatorConfig",
    "LegOdometry",
    "LegStep",
    "RegistrationConfig",
    "ScanRegistration",
    "SensorProblem",
    "StateEstimator",
]
