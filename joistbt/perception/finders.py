"""Line finders: what turns the 8-bit height image into line segments, selectable by name.

The detector asks a ``LineFinder`` for segments and does everything else itself (merge,
cross-profile, height filter, closest edge), so a finder is swapped without touching the
rest: ``DetectorConfig(line_finder="lsd")``. Edge Drawing (the report's) is the default;
Hough, LSD and the Fast Line Detector are the alternatives the detectors experiment
compares against it (docs/results.md).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol

import cv2
import numpy as np

from joistbt.perception.lines import EdgeDrawingLines, EdgeDrawingSettings

MIN_LENGTH_PX = 10  # Edge Drawing's default minimum line length, given to every finder
CANNY = (20, 60)  # an 8-bit step of 20 levels is 3 cm at the crop's 0.4 m scale


class LineFinder(Protocol):
    """Finds line segments in a 2-D uint8 height image.

    ``detect`` returns (K, 4) segments ``(col0, row0, col1, row1)`` in pixels;
    ``guard_trips`` counts the images a finder had to treat specially (Edge Drawing's
    buffer guard; 0 for the others).
    """

    @property
    def guard_trips(self) -> int: ...

    def detect(self, image: np.ndarray) -> np.ndarray: ...


class HoughLines:
    """Canny edges, then the probabilistic Hough transform (``cv2.HoughLinesP``)."""

    settings = (f"Canny {CANNY[0]}/{CANNY[1]}, rho 1 px, theta 1 deg, 15 votes, "
                f"min length {MIN_LENGTH_PX} px, max gap 3 px")

    def __init__(self) -> None:
        self.guard_trips = 0

    def detect(self, image: np.ndarray) -> np.ndarray:
        edges = cv2.Canny(image, *CANNY)
        lines = cv2.HoughLinesP(edges, 1.0, math.pi / 180.0, 15, minLineLength=MIN_LENGTH_PX,
                                maxLineGap=3)
        return np.zeros((0, 4)) if lines is None else lines.reshape(-1, 4).astype(float)


class LsdLines:
    """The Line Segment Detector (``cv2.createLineSegmentDetector``, standard refinement)."""

    settings = f"LSD_REFINE_STD, OpenCV defaults; segments shorter than {MIN_LENGTH_PX} px dropped"

    def __init__(self) -> None:
        self.guard_trips = 0
        self._lsd = cv2.createLineSegmentDetector(cv2.LSD_REFINE_STD)

    def detect(self, image: np.ndarray) -> np.ndarray:
        lines = self._lsd.detect(image)[0]
        if lines is None:
            return np.zeros((0, 4))
        segs = lines.reshape(-1, 4).astype(float)
        keep = np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1]) >= MIN_LENGTH_PX
        return segs[keep]


class FastLines:
    """The Fast Line Detector (``cv2.ximgproc.createFastLineDetector``, Lee et al. 2014)."""

    settings = (f"length >= {MIN_LENGTH_PX} px, distance 1.41 px, Canny {CANNY[0]}/{CANNY[1]} "
                "aperture 3, merge on")

    def __init__(self) -> None:
        self.guard_trips = 0
        self._fld = cv2.ximgproc.createFastLineDetector(MIN_LENGTH_PX, 1.41421356, CANNY[0],
                                                        CANNY[1], 3, True)

    def detect(self, image: np.ndarray) -> np.ndarray:
        lines = self._fld.detect(image)
        return np.zeros((0, 4)) if lines is None else lines.reshape(-1, 4).astype(float)


# name -> a factory given the detector's Edge Drawing settings (which only Edge Drawing uses)
LINE_FINDERS: dict[str, Callable[[EdgeDrawingSettings], LineFinder]] = {
    "edge_drawing": EdgeDrawingLines,
    "hough": lambda _settings: HoughLines(),
    "lsd": lambda _settings: LsdLines(),
    "fast_line_detector": lambda _settings: FastLines(),
}


def make_line_finder(name: str, edge_drawing: EdgeDrawingSettings | None = None) -> LineFinder:
    """The registered finder ``name`` (a key of ``LINE_FINDERS``)."""
    if name not in LINE_FINDERS:
        raise ValueError(f"unknown line finder {name!r} (known: {', '.join(LINE_FINDERS)})")
    return LINE_FINDERS[name](edge_drawing or EdgeDrawingSettings())
