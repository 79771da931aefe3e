"""The line-finder registry: every finder behind one interface, selectable in DetectorConfig."""

from __future__ import annotations

import math

import numpy as np
import pytest

from joistbt.perception import (
    LINE_FINDERS,
    DetectorConfig,
    EdgeDrawingLines,
    JoistDetector,
    make_line_finder,
)
from joistbt.perception.camera import CameraMount
from joistbt.perception.scenes import Box, Scene, render_depth

MOUNT = CameraMount().transform()


def _step() -> np.ndarray:
    """An 8-bit image with one straight step across it."""
    image = np.zeros((100, 120), dtype=np.uint8)
    image[40:, :] = 60
    return image


def test_the_four_finders_are_registered_and_edge_drawing_is_the_default():
    assert list(LINE_FINDERS) == ["edge_drawing", "hough", "lsd", "fast_line_detector"]
    assert DetectorConfig().line_finder == "edge_drawing"
    assert isinstance(JoistDetector().edges, EdgeDrawingLines)


@pytest.mark.parametrize("name", list(LINE_FINDERS))
def test_every_finder_returns_segments_in_pixels(name):
    finder = make_line_finder(name)
    segs = finder.detect(_step())
    assert segs.ndim == 2 and segs.shape[1] == 4 and len(segs) >= 1
    assert finder.guard_trips == 0
    rows = segs[:, [1, 3]]
    assert np.all(np.abs(rows - 39.5) < 2.0)  # the step between rows 39 and 40


def test_an_unknown_finder_is_an_error_naming_the_known_ones():
    with pytest.raises(ValueError, match=r"DetectorConfig\.line_finder must be one of "
                                         "edge_drawing, hough, lsd, fast_line_detector, "
                                         "found 'canny'"):
        DetectorConfig(line_finder="canny")
    with pytest.raises(ValueError, match="unknown line finder 'canny' "
                                         r"\(known: edge_drawing, hough, lsd"):
        make_line_finder("canny")


@pytest.mark.parametrize("name", list(LINE_FINDERS))
def test_the_detector_finds_a_joist_with_every_finder(name):
    box = Box(0.9, 0.0, math.radians(10.0), 0.10, 0.04)
    frame = render_depth(Scene([box]), seed=2)
    e = JoistDetector(DetectorConfig(line_finder=name)).detect_frame(frame, MOUNT)
    assert e is not None
    assert abs(e.height - 0.10) < 0.01
    assert abs(e.distance - box.near_edge_distance()) < 0.02
