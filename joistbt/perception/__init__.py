"""joistbt.perception: depth frame -> points -> elevation grid -> filled grid -> lines -> joist.

The contract of docs/design.md section 4::

    from joistbt.perception import JoistDetector, DetectorConfig
    est = JoistDetector(DetectorConfig()).detect(points)   # JoistEstimate | None
"""

from joistbt.perception.cloud import depth_to_points
from joistbt.perception.elevation import ElevationGrid, ElevationMap, GridSpec, grid_from_points
from joistbt.perception.fill import fill_nan, fill_occlusion, fill_telea
from joistbt.perception.joist import (
    DetectionResult,
    DetectorConfig,
    EdgeLine,
    JoistDetector,
    JoistEstimate,
    compensate,
)
from joistbt.perception.lines import EdgeDrawingLines, EdgeDrawingSettings
from joistbt.perception.sync import pair_with_odometry

__all__ = [
    "DetectionResult",
    "DetectorConfig",
    "EdgeDrawingLines",
    "EdgeDrawingSettings",
    "EdgeLine",
    "ElevationGrid",
    "ElevationMap",
    "GridSpec",
    "JoistDetector",
    "JoistEstimate",
    "compensate",
    "depth_to_points",
    "fill_nan",
    "fill_occlusion",
    "fill_telea",
    "grid_from_points",
    "pair_with_odometry",
]
