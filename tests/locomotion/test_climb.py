"""The three-stage climb, checked on every sample with an independent geometric check:
lifted feet clear the joist box by the margin, femurs and tibias and the body clear it,
the CoM stays inside the standing feet, torques stay in budget; out of range and too high
joists are refused with a reason."""

import math
from dataclasses import replace

import numpy as np
import pytest

from joistbt.locomotion import (
    ClimbParams,
    ClimbRefused,
    JoistGeometry,
    climb,
    climb_back,
    climb_front,
    climb_middle,
    stage_distance_range,
    stand_pose,
)
from joistbt.locomotion.climb import BACK, FRONT, MIDDLE
from joistbt.locomotion.plan import rotations
from joistbt.locomotion.stability import centre_of_mass, leg_points_in_plan, margins
from joistbt.locomotion.statics import static_torques

P = ClimbParams()


def _box_distance(w, h, s, z):
    """Distance from points at normal coordinate s (m past the near face) and height z to
    the joist's cross-section [0, w] x [0, h] (the joist is longer than the robot is wide)."""
    ds = np.maximum(np.maximum(0.0 - s, s - w), 0.0)
    dz = np.maximum(np.maximum(0.0 - z, z - h), 0.0)
    return np.hypot(ds, dz)


def _across(joist, p):
    """Normal coordinate of points p (..., >=2) in the stage's plan frame: the near face is the
    line through (distance, 0) at the joist's yaw."""
    c, sn = np.cos(joist.yaw), np.sin(joist.yaw)
    return p[..., 0] * c + p[..., 1] * sn - joist.distance * c


def check_stage(robot, m, joist):
    """Independent check by dense sampling in 3-D (no use of the planner's checks)."""
    w, h = joist.width, joist.height
    col = robot.collision
    pts = leg_points_in_plan(robot, m.body, m.positions)  # (N, 6, 4, 3)
    sphere = pts[:, :, 3] + [0.0, 0.0, col.foot_radius]
    lifted = ~m.contact
    d_foot = _box_distance(w, h, _across(joist, sphere), sphere[..., 2]) - col.foot_radius
    assert d_foot[lifted].min() >= P.clearance - 1e-6, "a lifted foot comes too close"
    t = np.linspace(0.0, 1.0, 25)[None, None, :, None]
    for a, b, radius in ((pts[:, :, 1], pts[:, :, 2], col.femur_radius),
                         (pts[:, :, 2], sphere, col.tibia_radius)):
        seg = a[:, :, None, :] + t * (b - a)[:, :, None, :]
        d = _box_distance(w, h, _across(joist, seg), seg[..., 2]) - radius
        assert d.min() >= P.leg_clearance - 2e-3, "a leg segment comes too close"
    # body box: points on its bottom, top and end faces, placed by the body pose
    bl, bw, bt = robot.body.length / 2, robot.body.width / 2, robot.body.thickness / 2
    u, v = np.meshgrid(np.linspace(-1, 1, 21), np.linspace(-1, 1, 5))
    u, v = u.ravel(), v.ravel()
    local = np.concatenate([np.stack([u * bl, v * bw, 0 * u - bt], 1),
                            np.stack([u * bl, v * bw, 0 * u + bt], 1),
                            np.stack([0 * u - bl, v * bw, u * bt], 1),
                            np.stack([0 * u + bl, v * bw, u * bt], 1)])
    rot = rotations(m.body[:, 3:6])
    world = np.einsum("nij,kj->nki", rot, local) + m.body[:, None, :3]
    d_body = _box_distance(w, h, _across(joist, world), world[..., 2])
    assert d_body.min() >= P.body_clearance - 2e-3, "body too close"
    # standing feet are on the floor, never inside the joist's footprint
    down = m.contact
    assert np.all(np.abs(m.feet[..., 2][down]) < 1e-9)
    fs = _across(joist, m.feet)[down]
    assert not np.any((fs > -0.01) & (fs < w + 0.01))
    # stability on every sample
    com = centre_of_mass(robot, m.body, m.positions)
    assert margins(m.feet, m.contact, com[:, :2]).min() >= P.stability_margin - 1e-9
    # at most one foot in the air at a time (a crawl)
    assert lifted.sum(axis=1).max() == 1
    return static_torques(robot, m, stride=10, share_factor=P.load_share_factor).max()


# the corners of the climbable range and the report's joist (0.10 x 0.04)
JOISTS = [(0.06, 0.03), (0.06, 0.08), (0.10, 0.04), (0.13, 0.03), (0.13, 0.08)]


@pytest.mark.parametrize(("height", "width"), JOISTS)
def test_every_stage_clears_the_joist_and_stays_stable(robot, height, width):
    stages = climb(robot, JoistGeometry(0.25, height, width))
    start = stand_pose(robot)
    distance = 0.25
    for m in stages:
        assert np.array_equal(m.joints(0.0), start)  # chains from where the last one ended
        joist = JoistGeometry(distance, height, width)
        peak = check_stage(robot, m, joist)  # with the 2x uneven share the planner budgets
        assert peak <= P.max_static_torque + 1e-9 < robot.servo.stall_torque_nm
        distance -= m.displacement(m.duration).x
        start = m.end
    # ends standing on the nominal stance, wholly past the joist, body back at stand height
    assert np.allclose(stages[-1].end, stand_pose(robot), atol=1e-9)
    # the far face is behind the back feet, which stand land_margin past it (or the nearest
    # retry margin, which a wide joist needs)
    nearest = min(P.land_margin, *(land for land, _ in P.retry_land_margins))
    assert distance + width <= -(0.212 + nearest) + 1e-3


def test_front_stage_accepts_its_whole_distance_range(robot):
    lo, hi = stage_distance_range(robot, "front", None, 0.04)
    foot = robot.collision.foot_radius
    assert lo == pytest.approx(0.212 + P.clearance + foot, abs=1e-3)
    assert hi == P.max_start_distance
    for d in (lo + 0.002, hi):
        m = climb_front(robot, JoistGeometry(d, 0.10, 0.04))
        check_stage(robot, m, JoistGeometry(d, 0.10, 0.04))
    with pytest.raises(ClimbRefused, match=r"left_front foot is at x=0\.212 m, expected before"):
        climb_front(robot, JoistGeometry(lo - 0.01, 0.10, 0.04))
    with pytest.raises(ClimbRefused, match="too far to start climbing"):
        climb_front(robot, JoistGeometry(hi + 0.05, 0.10, 0.04))


@pytest.fixture(scope="module")
def after_front(robot):
    m = climb_front(robot, JoistGeometry(0.25, 0.10, 0.04))
    return m, 0.25 - m.displacement(m.duration).x


# re-measured distances this much nearer / farther than planned must be accepted; farther is
# limited by the feet that landed past the joist (land margins), nearer by reach
MIDDLE_WINDOW = (-0.03, 0.02)
BACK_WINDOW = (-0.03, 0.01)


def test_middle_stage_accepts_its_range_and_refuses_outside(robot, after_front):
    front, nominal = after_front
    lo, hi = stage_distance_range(robot, "middle", front.end, 0.04)
    assert lo < nominal + MIDDLE_WINDOW[0] and nominal + MIDDLE_WINDOW[1] <= hi + 1e-9
    for d in (nominal + MIDDLE_WINDOW[0], nominal + MIDDLE_WINDOW[1]):
        m = climb_middle(robot, JoistGeometry(d, 0.10, 0.04), front.end)
        check_stage(robot, m, JoistGeometry(d, 0.10, 0.04))
    with pytest.raises(ClimbRefused, match="expected past the joist's far face"):
        climb_middle(robot, JoistGeometry(hi + 0.02, 0.10, 0.04), front.end)
    with pytest.raises(ClimbRefused, match="expected before the joist's near face"):
        climb_middle(robot, JoistGeometry(lo - 0.02, 0.10, 0.04), front.end)


def _tibia_clearance(robot, m, joist):
    """(N, 6) tibia surface distance to the joist's cross-section, densely sampled."""
    col = robot.collision
    pts = leg_points_in_plan(robot, m.body, m.positions)
    sphere = pts[:, :, 3] + [0.0, 0.0, col.foot_radius]
    t = np.linspace(0.0, 1.0, 25)[None, None, :, None]
    a = pts[:, :, 2]
    seg = a[:, :, None, :] + t * (sphere - a)[:, :, None, :]
    d = _box_distance(joist.width, joist.height, _across(joist, seg), seg[..., 2])
    return d.min(axis=2) - col.tibia_radius


def test_middle_stage_starts_from_front_feet_landed_short_of_the_estimate(robot, after_front):
    # the joist re-measured up to the range's far end: the front feet stand only just past
    # its far face and their tibias lean on its far corner (in the estimate); the stage
    # moves them off it, never nearer, and brings the middle legs over
    front, nominal = after_front
    _, hi = stage_distance_range(robot, "middle", front.end, 0.04)
    for d in (nominal + 0.04, hi):
        joist = JoistGeometry(d, 0.10, 0.04)
        m = climb_middle(robot, joist, front.end)
        tibia = _tibia_clearance(robot, m, joist)
        start = tibia[0]
        assert start[list(FRONT)].min() < P.leg_clearance  # the front tibias start too near
        assert np.all(tibia >= np.minimum(start, P.leg_clearance) - 1e-3)
        feet_x = m.feet[-1][list(FRONT + MIDDLE), 0]  # front and middle end past the far face
        assert feet_x.min() > d + 0.04


def test_back_stage_accepts_its_range(robot, after_front):
    front, d2 = after_front
    middle = climb_middle(robot, JoistGeometry(d2, 0.10, 0.04), front.end)
    nominal = d2 - middle.displacement(middle.duration).x
    lo, hi = stage_distance_range(robot, "back", middle.end, 0.04)
    assert lo < nominal + BACK_WINDOW[0] and nominal + BACK_WINDOW[1] <= hi + 1e-9
    for d in (nominal + BACK_WINDOW[0], nominal + BACK_WINDOW[1]):
        m = climb_back(robot, JoistGeometry(d, 0.10, 0.04), middle.end)
        check_stage(robot, m, JoistGeometry(d, 0.10, 0.04))
        assert np.allclose(m.end, stand_pose(robot), atol=1e-9)


def test_faces_of_a_yawed_joist_at_a_lateral_offset():
    j = JoistGeometry(0.30, 0.10, 0.04, yaw=math.atan(0.1))
    assert j.faces_at(0.0) == pytest.approx((0.30, 0.34), abs=1e-12)
    # counter-clockwise yaw: the +y end comes nearer, the -y end goes farther
    assert j.faces_at(0.2) == pytest.approx((0.28, 0.32), abs=1e-12)
    assert j.faces_at(-0.2) == pytest.approx((0.32, 0.36), abs=1e-12)


def test_a_stage_holds_each_foot_to_the_yawed_faces_at_its_own_offset(robot, after_front):
    front, _ = after_front
    yaw = math.radians(5.0)
    lo, hi = stage_distance_range(robot, "middle", front.end, 0.04, yaw=yaw)
    _, hi0 = stage_distance_range(robot, "middle", front.end, 0.04)
    # the front foot on the -y side meets the far face first; the feet stand within the
    # swept box's half span, so the range is wider than the swept box would allow
    assert hi0 - P.half_span * math.tan(yaw) + 0.005 < hi < hi0
    with pytest.raises(ClimbRefused, match=r"right_front foot is at .* expected past"):
        climb_middle(robot, JoistGeometry(hi + 0.001, 0.10, 0.04, yaw), front.end)
    # just inside: where the feet stand is no reason to refuse
    try:
        climb_middle(robot, JoistGeometry(hi - 0.001, 0.10, 0.04, yaw), front.end)
    except ClimbRefused as err:
        assert "expected past" not in str(err)
    with pytest.raises(ClimbRefused, match="expected before the joist's near face"):
        climb_middle(robot, JoistGeometry(lo - 0.001, 0.10, 0.04, yaw), front.end)


def test_a_018_m_joist_is_refused_as_too_high(robot):
    with pytest.raises(ClimbRefused) as err:
        climb_front(robot, JoistGeometry(0.25, 0.18, 0.04))
    msg = str(err.value)
    assert "joist too high: 0.180 m needs the body at 0.215 m" in msg
    assert "maximum body height 0.180 m" in msg and err.value.stage == "front"


@pytest.mark.parametrize(("joist", "reason"), [
    (JoistGeometry(0.25, math.nan, 0.04),
     "the joist estimate is not finite (height nan): nothing to plan from"),
    (JoistGeometry(math.nan, 0.10, 0.04),
     "the joist estimate is not finite (distance nan): nothing to plan from"),
    (JoistGeometry(0.25, 0.10, 0.04, math.inf),
     "the joist estimate is not finite (yaw inf): nothing to plan from"),
    (JoistGeometry(0.25, -0.10, 0.04),
     "joist height and width must be positive, found height -0.100 m, width 0.040 m"),
    (JoistGeometry(0.25, 1.0, 0.04), "joist too high: 1.000 m needs the body at 1.035 m"),
    (JoistGeometry(0.25, 0.10, 0.50),
     "joist too wide: 0.500 m, more than the 0.140 m this robot's climb plans for"),
])
def test_an_absurd_joist_estimate_is_refused_before_any_planning_with_the_reason(
        robot, joist, reason):
    with pytest.raises(ClimbRefused) as err:
        climb_front(robot, joist)
    assert str(err.value).startswith(f"climb front: {reason}")


def test_a_lower_apex_lets_the_back_legs_cross_a_10_cm_wide_joist(robot):
    h, w = 0.10, 0.10
    with pytest.raises(ClimbRefused, match=r"^climb back: could not bring left_back, right_back"):
        climb(robot, JoistGeometry(0.25, h, w))  # the default apex alone
    lower = replace(P, cross_apexes=(0.02, 0.0))
    front, middle, back = climb(robot, JoistGeometry(0.25, h, w), params=lower)
    high, low = (h + P.cross_clearance + a for a in lower.cross_apexes)
    assert front.feet[:, FRONT, 2].max() == pytest.approx(high)
    assert middle.feet[:, MIDDLE, 2].max() == pytest.approx(high)
    # folded under a body already over the joist, a back leg cannot lift its foot so high
    assert back.feet[:, BACK, 2].max() == pytest.approx(low)


def test_the_widest_joist_the_climb_plans_for_is_planned(robot):
    motion = climb_front(robot, JoistGeometry(0.25, 0.10, 0.13))
    assert motion.duration > 0


def test_halting_a_climb_midway_sets_the_foot_back_clear_of_the_joist(robot, after_front):
    front, _ = after_front
    joist = JoistGeometry(0.25, 0.10, 0.04)
    over = [t for t in front.times if front.lifted_at(t)
            and front.feet[front._locate(t)[0], :, 0].max() > joist.distance]
    t = over[len(over) // 2]  # a front foot above the joist
    h = front.halt(t)
    assert np.allclose(h.joints(0.0), front.joints(t))
    assert h.contact[-1].all()
    # retrace: the halt's foot path, mapped back, stays clear of the joist
    shift = front.body_at(t)[0]
    moved = type(h)(h.name, h.times, h.positions, h.body + np.array([shift, 0, 0, 0, 0, 0]),
                    h.feet + np.array([shift, 0, 0]), h.contact, h.swing_start, h.robot)
    check_stage(robot, moved, joist)


def test_a_residual_yaw_is_climbed_with_the_swept_box(robot):
    import math

    joist = JoistGeometry(0.27, 0.10, 0.04, yaw=math.radians(4.0))
    distance = joist.distance
    for m in climb(robot, joist):
        check_stage(robot, m, JoistGeometry(distance, joist.height, joist.width, joist.yaw))
        distance -= m.displacement(m.duration).x
    with pytest.raises(ClimbRefused, match=r"joist yaw 12\.0 deg is more than 10\.0 deg"):
        climb_front(robot, JoistGeometry(0.27, 0.10, 0.04, yaw=math.radians(12.0)))
