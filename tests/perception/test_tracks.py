"""Joist tracks: detections from moving poses matched to the joist they continue, parallel
joists kept apart, the next joist in the path chosen among confirmed, uncrossed ones."""

from __future__ import annotations

import math

import numpy as np
import pytest

from joistbt.perception import JoistEstimate
from joistbt.perception.tracks import JoistTracks, beside, in_box, residuals
from joistbt.pose import Pose2D


def edge(x: float, y0: float = 0.6, y1: float = -0.6, yaw_deg: float = 0.0,
         stamp: float = 0.0) -> JoistEstimate:
    """A near edge through (x, ·) from y0 to y1, turned by ``yaw_deg`` about (x, 0)."""
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    pts = np.array([[-s * y0 + x, c * y0], [-s * y1 + x, c * y1]])
    return JoistEstimate.from_edge(pts[0], pts[1], 0.10, 0.04, stamp)


def seen_from(x_world: float, pose: Pose2D, **kw) -> JoistEstimate:
    """The square joist whose near edge is at world x ``x_world``, as seen from ``pose``
    (walking along +X, no turn)."""
    return edge(x_world - pose.x, **kw)


def test_one_joist_seen_from_three_poses_is_one_track():
    tracks = JoistTracks()
    for k, x in enumerate((0.0, 0.2, 0.4)):
        pose = Pose2D(x, 0.0, 0.0)
        assert tracks.update([seen_from(1.0, pose)], pose, stamp=float(k)) == [1]
    (track,) = tracks.tracks
    assert (track.id, track.seen, track.confirmed) == (1, 3, True)
    assert (track.first_seen, track.last_seen) == (0.0, 2.0)
    assert track.estimate.distance == pytest.approx(1.0)
    assert track.offset_std_m == pytest.approx(0.0, abs=1e-12)
    # in base_footprint from a pose 0.7 m on: 0.3 m ahead
    assert track.seen_from(Pose2D(0.7, 0.0, 0.0)).distance == pytest.approx(0.3)


def test_joists_06_m_apart_are_two_tracks_and_one_frame_never_merges_two():
    tracks = JoistTracks()
    pose = Pose2D(0.0, 0.0, 0.0)
    assert tracks.update([seen_from(1.0, pose), seen_from(1.6, pose)], pose, 0.0) == [1, 2]
    pose = Pose2D(0.3, 0.0, 0.0)
    assert tracks.update([seen_from(1.0, pose), seen_from(1.6, pose)], pose, 0.5) == [1, 2]
    # two pieces of one edge in one frame: the second starts a track of its own
    assert tracks.update([seen_from(1.0, pose), seen_from(1.02, pose)], pose, 1.0) == [1, 3]


def test_a_yawed_reading_beyond_the_gate_or_a_collinear_joist_far_along_is_new():
    tracks = JoistTracks(gate_yaw_deg=20.0, gate_offset_m=0.10, gap_m=0.5)
    pose = Pose2D(0.0, 0.0, 0.0)
    tracks.update([edge(1.0)], pose, 0.0)
    assert tracks.match(edge(1.05, yaw_deg=15.0)).id == 1
    assert tracks.match(edge(1.0, yaw_deg=25.0)) is None
    assert tracks.match(edge(1.12)) is None  # 0.12 m behind its line
    assert tracks.match(edge(1.0, y0=-1.05, y1=-1.6)) is not None  # 0.45 m past its end
    assert tracks.match(edge(1.0, y0=-1.15, y1=-1.6)) is None  # 0.55 m past it


def test_residuals_are_the_offset_the_turn_and_the_overlap():
    offset, turn, overlap = residuals(edge(1.0), edge(1.03, y0=0.2, y1=-1.0, yaw_deg=2.0))
    # its midpoint (y -0.4) lies 0.03 m + 0.4 sin 2 deg farther from the robot
    assert offset == pytest.approx(0.03 + 0.4 * math.sin(math.radians(2.0)))
    assert math.degrees(turn) == pytest.approx(2.0)
    assert overlap == pytest.approx(0.8, abs=0.02)


def test_the_spread_of_the_detections_is_the_tracks_uncertainty():
    tracks = JoistTracks()
    pose = Pose2D(0.0, 0.0, 0.0)
    for k, x in enumerate((1.0, 1.02, 1.0, 1.02, 1.0)):
        tracks.update([edge(x)], pose, float(k))
    (track,) = tracks.tracks
    # four residuals of +-0.02 m about the previous reading
    assert track.offset_std_m == pytest.approx(0.02, abs=1e-3)
    assert track.summary()["offset_std_m"] == pytest.approx(0.02, abs=1e-3)


def test_the_next_joist_in_the_path_is_confirmed_uncrossed_ahead_and_nearest():
    tracks = JoistTracks()
    pose = Pose2D(0.0, 0.0, 0.0)
    for stamp in (0.0, 0.3):
        tracks.update([seen_from(1.0, pose), seen_from(1.6, pose),
                       seen_from(2.2, pose, y0=1.6, y1=1.0)], pose, stamp)
    tracks.update([seen_from(0.5, pose)], pose, 0.6)  # seen once: not confirmed
    assert [t.id for t in tracks.tracks] == [1, 2, 3, 4]
    assert tracks.next_in_path(pose, 0.35).id == 1
    tracks.mark_crossed(1)
    # from just past the first joist: the one 0.6 m on, not the one beside the path
    assert tracks.next_in_path(Pose2D(1.3, 0.0, 0.0), 0.35).id == 2
    assert tracks.next_in_path(Pose2D(1.3, 0.0, 0.0), 0.35, exclude=2) is None
    assert tracks.next_in_path(Pose2D(1.7, 0.0, 0.0), 0.35) is None  # all behind
    assert tracks.get(1).crossed and tracks.get(1).seen == 2
    tracks.drop(2)
    assert tracks.get(2) is None


def test_after_a_climb_every_joist_behind_in_the_path_is_marked_crossed():
    tracks = JoistTracks()
    pose = Pose2D(0.0, 0.0, 0.0)
    tracks.update([seen_from(0.5, pose), seen_from(1.1, pose), seen_from(0.2, pose, y0=1.4,
                                                                          y1=0.9)], pose, 0.0)
    assert tracks.mark_passed(Pose2D(0.8, 0.0, 0.0), 0.35) == [1]  # not the one beside
    assert [t.crossed for t in tracks.tracks] == [True, False, False]
    assert tracks.mark_passed(Pose2D(0.8, 0.0, 0.0), 0.35) == []
    assert tracks.mark_passed(Pose2D(1.2, 0.0, 0.0), 0.35) == [2]


def test_a_near_edge_passes_through_a_box_or_misses_it():
    est = edge(0.5, y0=0.3, y1=-0.3)
    assert in_box(est, 0.4, 0.6, -0.1, 0.1)  # crosses it
    assert in_box(est, 0.4, 0.6, 0.2, 0.5)  # one end inside
    assert not in_box(est, 0.6, 0.9, -1.0, 1.0)  # beyond it
    assert not in_box(est, 0.4, 0.6, 0.35, 0.9)  # beside its end
    slanted = edge(0.5, y0=0.3, y1=-0.3, yaw_deg=45.0)
    assert in_box(slanted, 0.6, 0.8, -0.3, -0.1) and not in_box(slanted, 0.6, 0.8, 0.1, 0.3)


def test_a_joist_stepped_clear_of_is_beside_and_one_in_the_path_is_not():
    tracks = JoistTracks()
    pose = Pose2D(0.0, 0.0, 0.0)
    tracks.update([seen_from(0.8, pose, y0=-0.45, y1=-1.05),   # end 0.45 m right: beside
                   seen_from(1.6, pose),                       # across the path
                   seen_from(0.5, pose, y0=1.9, y1=1.5)], pose, 0.0)  # far off to the left
    assert [t.id for t in beside(tracks.tracks, pose, 0.23, 0.4)] == [1]
    tracks.mark_crossed(1)
    assert beside(tracks.tracks, pose, 0.23, 0.4) == []


def test_a_track_keeps_the_median_width_through_frames_that_measure_none():
    from dataclasses import replace

    tracks = JoistTracks()
    widths = (0.086, 0.093, 0.102, None, None)  # close up, no back edge found
    for k, w in enumerate(widths):
        pose = Pose2D(0.1 * k, 0.0, 0.0)
        tracks.update([replace(seen_from(1.0, pose), width=w)], pose, stamp=float(k))
        (track,) = tracks.tracks
        measured = [x for x in widths[:k + 1] if x is not None]
        assert track.widths == tuple(measured)
        assert track.estimate.width == pytest.approx(float(np.median(measured)))
    assert track.width == pytest.approx(0.093)
    assert track.seen_from(Pose2D(0.5, 0.0, 0.0)).width == pytest.approx(0.093)
