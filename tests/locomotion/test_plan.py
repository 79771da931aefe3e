"""plan.polyline_stops: a swing that comes to rest at each of its waypoints."""

import numpy as np

from joistbt.locomotion.plan import polyline, polyline_stops


def test_polyline_stops_passes_each_waypoint_at_rest():
    # up 0.1, across 0.3, down 0.1: the corners are reached at time fractions 0.2 and 0.8
    pts = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.1], [0.3, 0.0, 0.1], [0.3, 0.0, 0.0]])
    at = polyline_stops(pts, np.array([0.0, 0.2, 0.8, 1.0]))
    assert np.allclose(at, pts, atol=1e-12)
    # at rest at a corner: the step just before and after moves by O(dt^3)
    dt = 1e-3
    near = polyline_stops(pts, np.array([0.2 - dt, 0.2, 0.2 + dt]))
    assert np.abs(np.diff(near, axis=0)).max() < 1e-6
    # half way along the top segment the foot is at its middle, at the segment's peak speed
    assert np.allclose(polyline_stops(pts, np.array([0.5]))[0], [0.15, 0.0, 0.1], atol=1e-12)


def test_polyline_stops_traces_the_same_path_as_polyline():
    pts = np.array([[0.0, 0.0, 0.0], [0.05, 0.02, 0.15], [0.2, 0.02, 0.15], [0.25, 0.0, 0.0]])
    tau = np.linspace(0.0, 1.0, 101)
    a, b = polyline_stops(pts, tau), polyline(pts, tau)
    # every sample of one lies on the other's polyline: compare by arc length order
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    dense = polyline(pts, np.linspace(0.0, 1.0, 20001))
    for p in a:
        assert np.min(np.linalg.norm(dense - p, axis=1)) < seg.sum() / 10000
    assert np.allclose(a[[0, -1]], b[[0, -1]])


def test_polyline_stops_of_a_point_stays_there():
    pts = np.array([[0.1, 0.2, 0.0], [0.1, 0.2, 0.0]])
    assert np.allclose(polyline_stops(pts, np.array([0.0, 0.5, 1.0])), pts[0])
