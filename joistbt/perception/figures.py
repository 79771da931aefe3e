"""Figures in the style of the report's Appendix A, drawn with OpenCV and written as PNG.

Three views of one run: the raw grid with unknown (NaN) cells in green, the
filled grid, and the lines on it (all in red, those the height filter kept in
blue, the chosen near edge thicker). Grey levels use the crop's fixed height,
as the detector's own image does, with the floor shown grey rather than black;
the camera is at the bottom middle.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from joistbt.perception.joist import DetectionResult

_SCALE = 4  # screen pixels per cell
_RED, _BLUE, _GREEN, _WHITE = (0, 0, 255), (255, 80, 0), (0, 200, 0), (255, 255, 255)


_FLOOR_GREY = 60  # the floor shows grey and the joist brighter, as in the report's figures


def _grey(heights: np.ndarray, max_height: float) -> np.ndarray:
    """Heights on a fixed scale: the floor (0 m) grey, ``max_height`` white."""
    rel = np.clip(np.nan_to_num(heights, nan=0.0) / max_height, 0.0, 1.0)
    img = (_FLOOR_GREY + rel * (255 - _FLOOR_GREY)).astype(np.uint8)
    big = cv2.resize(img, None, fx=_SCALE, fy=_SCALE, interpolation=cv2.INTER_NEAREST)
    return cv2.cvtColor(big, cv2.COLOR_GRAY2BGR)


def raw_view(result: DetectionResult) -> np.ndarray:
    """The grid as measured: heights in grey, NaN cells green."""
    img = _grey(result.grid.heights, result.grid.spec.max_height)
    nan = np.isnan(result.grid.heights)
    big = cv2.resize(nan.astype(np.uint8), None, fx=_SCALE, fy=_SCALE,
                     interpolation=cv2.INTER_NEAREST).astype(bool)
    img[big] = _GREEN
    return img


def filled_view(result: DetectionResult) -> np.ndarray:
    """The grid after the NaN fill."""
    return _grey(result.filled, result.grid.spec.max_height)


def lines_view(result: DetectionResult) -> np.ndarray:
    """All lines in red, kept lines in blue, the chosen near edge thick, on the filled grid."""
    img = filled_view(result)
    spec = result.grid.spec

    def px(p: tuple[float, float]) -> tuple[int, int]:
        r, c = spec.xy_to_cell(np.array(p[0]), np.array(p[1]))
        return round((float(c) + 0.5) * _SCALE), round((float(r) + 0.5) * _SCALE)

    for ln in result.lines:
        cv2.line(img, px(ln.p0), px(ln.p1), _BLUE if ln.kept else _RED, 2, cv2.LINE_AA)
    est = result.estimate
    if est is not None:
        cv2.line(img, px(est.p0), px(est.p1), _BLUE, 5, cv2.LINE_AA)
    return img


def _titled(img: np.ndarray, title: str) -> np.ndarray:
    bar = np.zeros((28, img.shape[1], 3), dtype=np.uint8)
    cv2.putText(bar, title, (6, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.55, _WHITE, 1, cv2.LINE_AA)
    return np.vstack([bar, img])


def write_figures(result: DetectionResult, out_dir: str | Path, prefix: str = "") -> list[Path]:
    """Write raw.png, filled.png, lines.png and all three side by side (panel.png)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    views = {"raw": (raw_view(result), "raw grid (NaN green)"),
             "filled": (filled_view(result), "filled grid"),
             "lines": (lines_view(result), "lines: all red, kept blue")}
    paths = []
    for name, (img, _) in views.items():
        p = out / f"{prefix}{name}.png"
        cv2.imwrite(str(p), img)
        paths.append(p)
    gap = np.full((views["raw"][0].shape[0] + 28, 8, 3), 255, dtype=np.uint8)
    parts = []
    for img, title in views.values():
        parts += [_titled(img, title), gap]
    p = out / f"{prefix}panel.png"
    cv2.imwrite(str(p), np.hstack(parts[:-1]))
    paths.append(p)
    return paths
