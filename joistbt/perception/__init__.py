"""joistbt.perception: depth frame -> points -> elevation grid -> filled grid -> lines -> joist.

The contract of docs/design.md section 4::

    from joistbt.perception import JoistDetector, DetectorConfig
    est = JoistDetector(DetectorConfig()).detect(points)   # JoistEstimate | None
"""

from joistbt.perception.cloud import depth_to_points
from joistbt.perception.elevation import ElevationGrid, ElevationMap, GridSpec, grid_from_points
from joistbt.perception.fill import fill_nan, fill_occlusion, fill_telea
from joistbt.perception.finders import LINE_FINDERS, LineFinder, make_line_finder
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
    "LINE_FINDERS",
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
    "LineFinder",
    "compensate",
    "depth_to_points",
    "fill_nan",
    "fill_occlusion",
    "fill_telea",
    "grid_from_points",
    "make_line_finder",
    "pair_with_odometry",
]
