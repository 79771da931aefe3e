"""The L515's depth errors, applied to a clean simulated depth image.

Range noise grows with distance (Gaussian, ``depth_std_at_1m`` x range; the L515
gives about 2.5 mm at 1 m), a constant range bias, random dropouts (0 = no data,
as the RealSense SDK reports them), and specular reflections: floor pixels whose
mirrored ray hits a joist return the longer path, so their points appear below
the floor as the joist's mirror image (the report's Figure 2.7), and flying pixels:
where the beam straddles a depth edge (a joist's top against the floor behind it) the
L515 returns a range between the two surfaces.
"""

from __future__ import annotations

import numpy as np

from joistbt.world import Joist, NoiseSettings

DEPTH_UNIT = 0.00025  # m: the L515's depth unit (0.25 mm)
# A depth edge: neighbouring pixels whose depths differ by more than EDGE_RATIO of the nearer
# and EDGE_MIN_JUMP. The floor's own per-pixel change stays under 11 % out to the L515's 9 m
# (0.23 deg a pixel at 320x240, 2.2 deg below the horizon); a joist of height h against the
# floor behind it jumps h / (camera height - h), 21 % for a 6 cm joist under a 0.35 m camera.
EDGE_RATIO = 0.15
EDGE_MIN_JUMP = 0.03  # m
FLYING_REACH = 2  # px: pixels this close to an edge may fly; their sides come from this far


def depth_edges(depth: np.ndarray) -> np.ndarray:
    """Pixels (bool, same shape) on either side of a depth edge between valid (> 0) pixels."""
    edge = np.zeros(depth.shape, dtype=bool)
    for axis in (0, 1):
        a = depth[:-1] if axis == 0 else depth[:, :-1]
        b = depth[1:] if axis == 0 else depth[:, 1:]
        near, far = np.minimum(a, b), np.maximum(a, b)
        jump = (near > 0) & (far - near > np.maximum(EDGE_RATIO * near, EDGE_MIN_JUMP))
        if axis == 0:
            edge[:-1] |= jump
            edge[1:] |= jump
        else:
            edge[:, :-1] |= jump
            edge[:, 1:] |= jump
    return edge


def flying_pixels(depth: np.ndarray, fraction: float, rng: np.random.Generator) -> np.ndarray:
    """Flat indices of the pixels made to fly, changed in place in ``depth`` (0 = invalid).

    Each valid pixel within FLYING_REACH of a depth edge flies with probability
    ``fraction``: its depth becomes a uniform mix of its own and the other side's, the
    nearest or the farthest valid depth within FLYING_REACH of it, whichever is further
    from its own.
    """
    edge = depth_edges(depth)
    band = edge.copy()  # grown by one pixel: within 2 px of the edge itself
    band[1:] |= edge[:-1]
    band[:-1] |= edge[1:]
    band[:, 1:] |= edge[:, :-1]
    band[:, :-1] |= edge[:, 1:]
    band &= depth > 0
    candidates = np.flatnonzero(band)
    chosen = candidates[rng.random(candidates.size) < fraction]
    if chosen.size == 0:
        return chosen
    h, w = depth.shape
    rows, cols = np.divmod(chosen, w)
    reach = range(-FLYING_REACH, FLYING_REACH + 1)
    # each row and column offset clipped once (np.clip's call costs more than its work)
    near_rows = [np.clip(rows + dy, 0, h - 1) for dy in reach]
    near_cols = [np.clip(cols + dx, 0, w - 1) for dx in reach]
    sides = np.stack([depth[r, c] for r in near_rows for c in near_cols])
    sides = np.where(sides > 0, sides, np.nan)
    near, far = np.fmin.reduce(sides, axis=0), np.fmax.reduce(sides, axis=0)
    flat = depth.reshape(-1)
    own = flat[chosen]
    other = np.where(own - near < far - own, far, near)
    flat[chosen] = own + rng.random(chosen.size, dtype=np.float32) * (other - own)
    return chosen


def reflection_ranges(origin: np.ndarray, dirs: np.ndarray, floor_t: np.ndarray,
                      joists: tuple[Joist, ...]) -> np.ndarray:
    """Extra path length (m) of each ray's specular bounce off the floor into a joist,
    NaN where the bounce misses every joist. ``dirs`` (N, 3) unit rays in world,
    ``floor_t`` (N,) range to the floor along each ray."""
    n = len(dirs)
    best = np.full(n, np.nan)
    if n == 0:
        return best
    # column by column (an (N, 3) array's rows cost numpy a loop each); the floor hit's
    # height is never needed, and the mirrored ray is (dx, dy, -dz)
    dx, dy, dz = dirs[:, 0], dirs[:, 1], dirs[:, 2]
    hit_x, hit_y = origin[0] + dx * floor_t, origin[1] + dy * floor_t
    for j in joists:
        (ax, ay), (lx, ly) = j.axes()
        rx, ry = hit_x - j.x, hit_y - j.y
        circle = j.length / 2 + j.width / 2 + j.height * 4.0
        close = np.flatnonzero(rx ** 2 + ry ** 2 <= circle * circle)
        if close.size == 0:
            continue
        rx, ry = rx[close], ry[close]
        # the joist frame: u across (width), v along (length), z up
        pu, pv = rx * ax + ry * ay, rx * lx + ry * ly
        # a bounce reaches at most height * horizontal / vertical before rising past the top
        gap = np.hypot(np.maximum(np.abs(pu) - j.width / 2, 0.0),
                       np.maximum(np.abs(pv) - j.length / 2, 0.0))
        with np.errstate(divide="ignore"):
            reach = j.height * np.hypot(dx[close], dy[close]) / np.abs(dz[close])
        sub = gap <= reach
        near = close[sub]
        pu, pv = pu[sub], pv[sub]
        if near.size == 0:
            continue
        mx, my, mz = dx[near], dy[near], -dz[near]
        du, dv = mx * ax + my * ay, mx * lx + my * ly
        k = near.size
        t_lo = np.zeros(k)
        t_hi = np.full(k, np.inf)
        for pos, d, half in ((pu, du, j.width / 2), (pv, dv, j.length / 2)):
            with np.errstate(divide="ignore", invalid="ignore"):
                t1, t2 = (-half - pos) / d, (half - pos) / d
            inside = np.abs(pos) <= half
            parallel = np.abs(d) < 1e-12
            lo = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
            hi = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
            t_lo, t_hi = np.maximum(t_lo, lo), np.minimum(t_hi, hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            t_top = np.where(mz > 0, j.height / mz, np.inf)
        t_hi = np.minimum(t_hi, t_top)
        ok = (t_lo <= t_hi) & (t_lo > 1e-6) & np.isfinite(t_lo)
        old = best[near]
        best[near] = np.where(ok & ~(old <= t_lo), t_lo, old)
    return best


class DepthNoise:
    """Applies the world's NoiseSettings with its own seeded generator."""

    def __init__(self, settings: NoiseSettings, seed: int = 0) -> None:
        self.settings = settings
        # SFC64: its normals cost 0.7 ms a 320x240 frame against PCG64's 1.1 ms
        self.rng = np.random.Generator(np.random.SFC64(seed))

    def apply(self, depth: np.ndarray, reflected_extra: np.ndarray | None = None,
              ray_cos: np.ndarray | None = None) -> np.ndarray:
        """Noisy copy of ``depth`` (m along the optical axis, 0 = invalid).

        ``reflected_extra`` (same shape, NaN = none) is the extra range of each pixel's
        floor bounce; ``ray_cos`` the cosine between each pixel's ray and the optical axis,
        turning range into axial depth.
        """
        s = self.settings
        out = np.array(depth, dtype=np.float32)  # float32 resolves 0.25 mm units to 9 m
        valid = out > 0
        if s.flying_pixels > 0:
            flying_pixels(out, s.flying_pixels, self.rng)
        if reflected_extra is not None and s.reflections > 0 and ray_cos is not None:
            candidates = np.flatnonzero(np.isfinite(reflected_extra) & valid)
            glossy = candidates[self.rng.random(candidates.size) < s.reflections]
            flat = out.reshape(-1)
            flat[glossy] += reflected_extra.reshape(-1)[glossy] * ray_cos.reshape(-1)[glossy]
        if s.depth_std_at_1m > 0:
            noise = self.rng.standard_normal(out.shape).astype(np.float32)
            noise *= out
            noise *= np.float32(s.depth_std_at_1m)
            out += noise
        if s.bias:
            out += np.float32(s.bias)
        out *= np.float32(1.0 / DEPTH_UNIT)
        np.rint(out, out=out)
        out *= np.float32(DEPTH_UNIT)
        if s.dropout > 0:
            valid &= self.rng.random(out.shape, dtype=np.float32) >= s.dropout
        out[~valid] = 0.0
        return out
