"""Stage 5: the closest joist from the grid's lines, and moving an estimate by odometry.

``JoistDetector`` runs the whole pipeline (points -> grid -> fill -> lines ->
estimate); ``analyse`` keeps every intermediate for figures and tests, and
``detect`` returns only the ``JoistEstimate``. ``compensate`` is the report's
J - O latency fix done as a rigid 2-D transform, so turning is handled too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from joistbt.perception.camera import DepthFrame
from joistbt.perception.cloud import depth_to_points
from joistbt.perception.elevation import ElevationGrid, ElevationMap, GridSpec, grid_from_points
from joistbt.perception.fill import FILL_METHODS, fill_nan
from joistbt.perception.finders import LINE_FINDERS, LineFinder, make_line_finder
from joistbt.perception.lines import (
    CrossProfile,
    EdgeDrawingSettings,
    cross_profiles,
    height_image,
    merge_duplicates,
)
from joistbt.pose import Pose2D


def wrap_half_turn(a: float) -> float:
    """An undirected line's angle in (-pi/2, pi/2]."""
    w = math.remainder(a, math.pi)
    return math.pi / 2.0 if w <= -math.pi / 2.0 else w


@dataclass(frozen=True)
class JoistEstimate:
    """The closest joist's near edge in ``base_footprint`` at ``stamp`` (s).

    ``distance`` (m) is the perpendicular distance from the origin to the near
    edge's line; ``yaw`` (rad) the joist's yaw, 0 when its long axis is
    perpendicular to the heading, CCW positive, in (-pi/2, pi/2];
    ``height`` (m) its top above the floor; ``width`` (m) from the front and
    back edges, or None when the back edge was not seen; ``p0``, ``p1`` the
    near edge's end points (x, y), ``p0`` the left one (larger y).
    """

    distance: float
    yaw: float
    height: float
    width: float | None
    p0: tuple[float, float]
    p1: tuple[float, float]
    stamp: float = 0.0

    @property
    def yaw_deg(self) -> float:
        return math.degrees(self.yaw)

    @classmethod
    def from_edge(cls, p0: np.ndarray, p1: np.ndarray, height: float, width: float | None,
                  stamp: float = 0.0) -> JoistEstimate:
        """An estimate whose distance and yaw follow from the near edge's end points."""
        a, b = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
        if (b[1], b[0]) > (a[1], a[0]):
            a, b = b, a
        d = b - a
        length = float(np.hypot(*d))
        if length == 0.0:
            raise ValueError("a joist edge needs two distinct end points")
        distance = abs(float(a[0] * d[1] - a[1] * d[0])) / length
        yaw = wrap_half_turn(math.atan2(-d[0], d[1]))
        return cls(distance, yaw, float(height), None if width is None else float(width),
                   (float(a[0]), float(a[1])), (float(b[0]), float(b[1])), float(stamp))


def compensate(est: JoistEstimate, pose_at_capture: Pose2D, pose_now: Pose2D) -> JoistEstimate:
    """``est`` moved into ``base_footprint`` at ``pose_now`` (both poses in one odometry frame)."""
    now_in_capture = pose_now.relative_to(pose_at_capture)
    to_now = now_in_capture.inverse()
    p = to_now.apply(np.array([est.p0, est.p1]))
    return JoistEstimate.from_edge(p[0], p[1], est.height, est.width, est.stamp)


@dataclass(frozen=True)
class DetectorConfig:
    """The detector's settings; the defaults are the report's (docs/design.md section 4).

    The crop starts at the camera's ground projection ``camera_x`` and spans
    ``forward`` x ``lateral`` x ``max_height`` (m) on cells of ``resolution``;
    a line is a joist edge when the stripe of ``stripe_cells`` on its higher
    side averages at least ``min_line_height`` and rises ``min_step`` above
    the other side, and at least ``min_seen`` of its higher stripe was observed;
    a near edge also needs ``min_seen`` of its lower stripe and ``min_side_seen``
    of one of the two (lines along the field of view's border have neither).
    ``fill`` is ``"occlusion"`` (default, measured better in docs/perception.md)
    or ``"telea"`` (the report's). ``line_finder`` names the finder of
    ``joistbt.perception.finders.LINE_FINDERS`` (Edge Drawing, the report's, by
    default), ``edge_drawing`` its settings.
    """

    forward: float = 1.0
    lateral: float = 1.2
    max_height: float = 0.4
    camera_x: float = 0.25
    resolution: float = 0.01
    min_line_height: float = 0.05
    min_step: float = 0.03
    stripe_cells: int = 2
    fill: str = "occlusion"
    floor_tolerance: float = 0.02
    merge_angle_deg: float = 5.0
    merge_offset_cells: float = 2.0
    width_parallel_deg: float = 6.0
    max_width: float = 0.15
    min_seen: float = 0.1
    min_side_seen: float = 0.5
    chain_angle_deg: float = 15.0
    chain_gap: float = 0.05
    line_finder: str = "edge_drawing"
    edge_drawing: EdgeDrawingSettings = field(default_factory=EdgeDrawingSettings)

    def __post_init__(self) -> None:
        for name in ("forward", "lateral", "max_height", "resolution", "max_width"):
            if not getattr(self, name) > 0:
                raise ValueError(f"DetectorConfig.{name} must be > 0, found {getattr(self, name)}")
        if self.fill not in FILL_METHODS:
            raise ValueError(f"DetectorConfig.fill must be one of {', '.join(FILL_METHODS)}, "
                             f"found {self.fill!r}")
        if self.line_finder not in LINE_FINDERS:
            raise ValueError(f"DetectorConfig.line_finder must be one of "
                             f"{', '.join(LINE_FINDERS)}, found {self.line_finder!r}")

    def grid_spec(self) -> GridSpec:
        return GridSpec(self.camera_x, self.forward, self.lateral, self.max_height,
                        self.resolution, self.floor_tolerance)


@dataclass(frozen=True)
class EdgeLine:
    """One merged line in ``base_footprint``: its two sides' heights and what the filter said.

    ``front`` is true when its higher side is away from the robot (a near
    edge); ``kept`` when it passed the height filter; ``top`` the height just
    behind it on the higher side.
    """

    p0: tuple[float, float]
    p1: tuple[float, float]
    low: float
    high: float
    top: float
    front: bool
    kept: bool
    offset: float  # perpendicular distance from the origin (m)
    normal: tuple[float, float]  # unit normal pointing away from the origin

    def segment_distance(self) -> float:
        """Distance from the origin to the nearest point of the segment (m)."""
        a, b = np.array(self.p0), np.array(self.p1)
        d = b - a
        t = float(np.clip(-(a @ d) / max(d @ d, 1e-12), 0.0, 1.0))
        return float(np.hypot(*(a + t * d)))


@dataclass(frozen=True)
class DetectionResult:
    """Every intermediate of one run: raw grid, filled heights, 8-bit image, lines, estimate."""

    grid: ElevationGrid
    filled: np.ndarray
    image: np.ndarray
    segments_px: np.ndarray  # merged line finder segments (col0, row0, col1, row1)
    lines: tuple[EdgeLine, ...]
    estimate: JoistEstimate | None
    guard_tripped: bool
    # every joist whose near edge the frame shows, the closest (``estimate``) first
    estimates: tuple[JoistEstimate, ...] = ()


class JoistDetector:
    """The report's three-stage joist detector, from points, a depth frame or a fused map."""

    def __init__(self, config: DetectorConfig | None = None) -> None:
        self.config = config or DetectorConfig()
        self.spec = self.config.grid_spec()
        self.edges: LineFinder = make_line_finder(self.config.line_finder,
                                                  self.config.edge_drawing)

    # --- entry points -------------------------------------------------------------------
    def detect(self, points: np.ndarray, stamp: float = 0.0) -> JoistEstimate | None:
        """The closest joist in ``points`` ((N, 3) in ``base_footprint``, NaN rows allowed)."""
        return self.analyse(points, stamp).estimate

    def detect_frame(self, frame: DepthFrame, camera_pose: np.ndarray) -> JoistEstimate | None:
        """The closest joist in one depth frame seen from ``camera_pose`` (4x4 in
        base_footprint); the estimate carries ``frame.stamp``."""
        return self.detect(depth_to_points(frame, camera_pose), frame.stamp)

    def detect_grid(self, grid: ElevationGrid, stamp: float = 0.0) -> JoistEstimate | None:
        """The closest joist on an elevation grid (e.g. an ``ElevationMap`` crop)."""
        return self.analyse_grid(grid, stamp).estimate

    def detect_map(self, elevation_map: ElevationMap, pose: Pose2D,
                   stamp: float = 0.0) -> JoistEstimate | None:
        """The closest joist in the fused map, seen from ``base_footprint`` at world ``pose``."""
        return self.detect_grid(elevation_map.crop(pose, self.spec), stamp)

    # --- the pipeline -------------------------------------------------------------------
    def analyse(self, points: np.ndarray, stamp: float = 0.0) -> DetectionResult:
        """Run every stage on ``points`` and keep the intermediates."""
        pts = _as_points(points)
        return self.analyse_grid(grid_from_points(pts, self.spec), stamp)

    def analyse_grid(self, grid: ElevationGrid, stamp: float = 0.0) -> DetectionResult:
        cfg = self.config
        filled = fill_nan(grid, cfg.fill)
        image = height_image(filled, cfg.max_height)
        trips = self.edges.guard_trips
        raw = self.edges.detect(image)
        segs = merge_duplicates(raw, cfg.merge_angle_deg, cfg.merge_offset_cells)
        lines = tuple(self._measure(filled, segs, grid.heights))
        estimates = self._joists(lines, stamp)
        return DetectionResult(grid, filled, image, segs, lines,
                               estimates[0] if estimates else None,
                               self.edges.guard_trips > trips, estimates)

    def _measure(self, filled: np.ndarray, segs: np.ndarray, raw: np.ndarray) -> list[EdgeLine]:
        cfg = self.config
        profiles = cross_profiles(filled, segs, cfg.stripe_cells, raw)
        if not profiles:
            return []
        ends, normals = self._edge_ends(np.asarray(segs, dtype=float).reshape(-1, 4), profiles)
        out = []
        for (ax, ay, bx, by), (ux, uy, off, plus_away), prof in zip(
                ends.tolist(), normals.tolist(), profiles, strict=True):
            if ax == bx and ay == by:
                continue
            plus_high = prof.plus >= prof.minus
            high, low = (prof.plus, prof.minus) if plus_high else (prof.minus, prof.plus)
            top = prof.plus_near if plus_high else prof.minus_near
            high_seen, low_seen = ((prof.plus_seen, prof.minus_seen) if plus_high
                                   else (prof.minus_seen, prof.plus_seen))
            front = (plus_away > 0) == plus_high
            # An edge needs its top observed, and a near edge its floor side too, one of them
            # well (far away the floor rows are 3 cm apart, near the face is dense): lines
            # along the field of view's border, between seen and never-seen cells, are not.
            seen_ok = high_seen >= cfg.min_seen and (not front or (
                low_seen >= cfg.min_seen and max(low_seen, high_seen) >= cfg.min_side_seen))
            # The raised side's height: its 2-cell stripe (the report's Eq. 2.1, along the
            # line), or the top behind it where depth noise has spread the face into a ramp
            # wider than the stripe (joists 2 m and more away).
            raised = max(high, top)
            kept = seen_ok and raised >= cfg.min_line_height and raised - low >= cfg.min_step
            out.append(EdgeLine((ax, ay), (bx, by), low, high, top, front, kept, off, (ux, uy)))
        return out

    def _edge_ends(self, segs: np.ndarray, profiles: list[CrossProfile]
                   ) -> tuple[np.ndarray, np.ndarray]:
        """Every segment moved onto its profile's crossing, in ``base_footprint``, at once.

        Returns (K, 4) end points (x0, y0, x1, y1) and (K, 4) rows (ux, uy, offset,
        plus_away): the unit normal pointing away from the origin, the line's distance
        from it, and > 0 when the profile's plus side lies away from the robot.
        """
        shift = np.array([p.shift for p in profiles])[:, None]
        n_px = np.array([p.normal for p in profiles])  # (col, row)
        a = segs[:, :2] + shift * n_px
        b = segs[:, 2:] + shift * n_px
        ax, ay = self.spec.cell_to_xy(a[:, 1], a[:, 0])
        bx, by = self.spec.cell_to_xy(b[:, 1], b[:, 0])
        dx, dy = bx - ax, by - ay
        with np.errstate(invalid="ignore", divide="ignore"):  # zero-length: skipped later
            length = np.hypot(dx, dy)
            ux, uy = -dy / length, dx / length
        off = ux * ax + uy * ay
        flip = off < 0
        ux, uy, off = np.where(flip, -ux, ux), np.where(flip, -uy, uy), np.where(flip, -off, off)
        plus_away = -n_px[:, 1] * ux - n_px[:, 0] * uy  # (col, row) -> (x, y)
        return (np.column_stack([ax, ay, bx, by]),
                np.column_stack([ux, uy, off, plus_away]))

    def _closest(self, lines: tuple[EdgeLine, ...], stamp: float) -> JoistEstimate | None:
        joists = self._joists(lines, stamp, limit=1)
        return joists[0] if joists else None

    def _joists(self, lines: tuple[EdgeLine, ...], stamp: float,
                limit: int | None = None) -> tuple[JoistEstimate, ...]:
        """One estimate per joist: the closest near-edge piece joined with the pieces that
        continue it, then the closest of the pieces left, and so on (at most ``limit``)."""
        fronts = [ln for ln in lines if ln.kept and ln.front]
        fronts = [ln for ln in fronts if not self._is_end_face(ln, fronts)] or fronts
        out: list[JoistEstimate] = []
        while fronts and (limit is None or len(out) < limit):
            group = self._chain_group(min(fronts, key=EdgeLine.segment_distance), fronts)
            near = self._align_to_back(self._fit(group), lines)
            out.append(JoistEstimate.from_edge(np.array(near.p0), np.array(near.p1), near.top,
                                               self._width(near, lines), stamp))
            fronts = [ln for ln in fronts if all(ln is not g for g in group)]
        return tuple(out)

    def _is_end_face(self, line: EdgeLine, fronts: list[EdgeLine]) -> bool:
        """Whether ``line`` is the floor edge of a joist's end: a near-edge piece at most half
        as long as another that it meets at one end (within ``chain_gap``) at a corner
        (more than ``chain_angle_deg`` apart). Seen obliquely, an end can lie a few mm
        closer than the long face and would otherwise be taken for it."""
        cfg = self.config
        a, b = np.array(line.p0), np.array(line.p1)
        length = float(np.hypot(*(b - a)))
        d = (b - a) / max(length, 1e-12)
        cos_max = math.cos(math.radians(cfg.chain_angle_deg))
        for other in fronts:
            if other is line:
                continue
            c, e = np.array(other.p0), np.array(other.p1)
            lo = float(np.hypot(*(e - c)))
            if lo < 2.0 * length or abs(d @ (e - c)) / max(lo, 1e-12) >= cos_max:
                continue
            gap = min(float(np.hypot(*(p - q))) for p in (a, b) for q in (c, e))
            if gap <= cfg.chain_gap:
                return True
        return False

    def _align_to_back(self, near: EdgeLine, lines: tuple[EdgeLine, ...]) -> EdgeLine:
        """Turn ``near`` to the direction of a longer back edge of the same joist.

        A joist's faces are parallel; when the back edge behind the near piece
        (within ``chain_angle_deg``, 1-15 cm behind, overlapping) is at least
        twice as long, its direction is the better yaw, and the near edge keeps
        its position (its midpoint).
        """
        cfg = self.config
        a, b = np.array(near.p0), np.array(near.p1)
        length = float(np.hypot(*(b - a)))
        d = (b - a) / length
        mid = (a + b) / 2.0
        n = np.array(near.normal)
        cos_max = math.cos(math.radians(cfg.chain_angle_deg))
        best, best_len = None, length
        for ln in lines:
            if not ln.kept or ln.front:
                continue
            c, e = np.array(ln.p0), np.array(ln.p1)
            le = float(np.hypot(*(e - c)))
            de = (e - c) / max(le, 1e-12)
            if abs(d @ de) < cos_max or le <= max(best_len, 2.0 * length):
                continue
            behind = float(((c + e) / 2.0 - mid) @ n)
            ne = np.array([-de[1], de[0]])
            off = abs(float((mid - c) @ ne))  # near's midpoint to the back line
            t = sorted([(c - mid) @ d, (e - mid) @ d])
            if not (cfg.resolution < off <= cfg.max_width and behind > 0
                    and t[0] <= length and t[1] >= -length):
                continue
            best, best_len = de, le
        if best is None:
            return near
        if best @ d < 0:
            best = -best
        p0 = mid + best * ((a - mid) @ best)
        p1 = mid + best * ((b - mid) @ best)
        u = np.array([-best[1], best[0]])
        off = float(u @ p0)
        if off < 0:
            u, off = -u, -off
        return EdgeLine((float(p0[0]), float(p0[1])), (float(p1[0]), float(p1[1])), near.low,
                        near.high, near.top, True, True, off, (float(u[0]), float(u[1])))

    def _chain(self, near: EdgeLine, fronts: list[EdgeLine]) -> EdgeLine:
        """``near`` joined with the near-edge pieces that continue it, refitted as one line.

        Far away the face is a noisy ramp and Edge Drawing breaks one edge into
        short pieces whose angles scatter (4-13 deg); the closest piece alone
        gives a poor yaw, and a yaw error times the distance from the seen
        piece to the line's foot is a distance error.
        """
        return self._fit(self._chain_group(near, fronts))

    def _chain_group(self, near: EdgeLine, fronts: list[EdgeLine]) -> list[EdgeLine]:
        """``near`` and the near-edge pieces of ``fronts`` that continue it (within
        ``chain_angle_deg`` of its direction, ends within ``chain_gap``), ``near`` first."""
        cfg = self.config
        group = [near]
        cos_max = math.cos(math.radians(cfg.chain_angle_deg))
        grew = True
        while grew:
            grew = False
            ends = np.array([p for ln in group for p in (ln.p0, ln.p1)])
            d0 = np.array(near.p1) - np.array(near.p0)
            d0 /= np.hypot(*d0)
            for ln in fronts:
                if ln in group:
                    continue
                d = np.array(ln.p1) - np.array(ln.p0)
                d /= max(np.hypot(*d), 1e-12)
                if abs(d @ d0) < cos_max:
                    continue
                gap = min(float(np.hypot(*(ends - np.array(p)).T).min()) for p in (ln.p0, ln.p1))
                if gap <= cfg.chain_gap:
                    group.append(ln)
                    grew = True
        return group

    @staticmethod
    def _fit(group: list[EdgeLine]) -> EdgeLine:
        """One line through the pieces of ``group`` (length-weighted principal axis); a
        single piece is itself."""
        near = group[0]
        if len(group) == 1:
            return near
        pts, weights = [], []
        for ln in group:
            a, b = np.array(ln.p0), np.array(ln.p1)
            t = np.linspace(0.0, 1.0, 9)[:, None]
            pts.append(a + t * (b - a))
            weights.append(np.full(9, np.hypot(*(b - a))))
        pts_a, w = np.vstack(pts), np.concatenate(weights)
        centre = (pts_a * w[:, None]).sum(axis=0) / w.sum()
        cov = ((pts_a - centre) * w[:, None]).T @ (pts_a - centre)
        direction = np.linalg.eigh(cov)[1][:, -1]
        t = (pts_a - centre) @ direction
        p0, p1 = centre + direction * t.min(), centre + direction * t.max()
        u = np.array([-direction[1], direction[0]])
        off = float(u @ p0)
        if off < 0:
            u, off = -u, -off
        return EdgeLine((float(p0[0]), float(p0[1])), (float(p1[0]), float(p1[1])),
                        near.low, near.high, max(ln.top for ln in group), True, True, off,
                        (float(u[0]), float(u[1])))

    def _width(self, near: EdgeLine, lines: tuple[EdgeLine, ...]) -> float | None:
        """Distance to the back edge behind ``near``: parallel, facing it, overlapping."""
        cfg = self.config
        a, b = np.array(near.p0), np.array(near.p1)
        d = (b - a) / np.hypot(*(b - a))
        n = np.array(near.normal)
        cos_max = math.cos(math.radians(cfg.width_parallel_deg))
        best = None
        for ln in lines:
            if not ln.kept or ln.front:
                continue
            c, e = np.array(ln.p0), np.array(ln.p1)
            de = (e - c) / max(np.hypot(*(e - c)), 1e-12)
            if abs(d @ de) < cos_max:
                continue
            w = float(np.mean([(c - a) @ n, (e - a) @ n]))
            if not cfg.resolution < w <= cfg.max_width:
                continue
            t = sorted([(c - a) @ d, (e - a) @ d])
            if t[1] < 0 or t[0] > float(np.hypot(*(b - a))):
                continue
            if best is None or w < best:
                best = w
        return best


def _as_points(points: np.ndarray) -> np.ndarray:
    """``points`` as a float (N, 3) array, or ValueError naming the expected shape."""
    try:
        pts = np.asarray(points)
        if pts.dtype.kind not in "f":
            pts = pts.astype(np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"points must be an (N, 3) array of numbers, found {type(points)!r}") \
            from exc
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must be an (N, 3) array (x, y, z in base_footprint), "
                         f"found shape {pts.shape}")
    return pts


__all__ = ["DetectionResult", "DetectorConfig", "EdgeLine", "JoistDetector", "JoistEstimate",
           "compensate"]
