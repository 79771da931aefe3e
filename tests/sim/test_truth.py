"""The judge itself: TruthTracker on hand-built scenes with a probe body moved by teleport.

The probe is a torso box (the robot's 0.26 x 0.14 x 0.04 m) with six foot spheres and
one shin sphere on fixed joints; gravity is off so that it stays where it is put.
Physics runs at 200 Hz and the tracker samples every 4th step (50 Hz), as the backend.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator

import numpy as np
import pybullet as p
import pytest
from joistbt_pybullet.truth import EPISODE_GAP_S, RobotLinks, TruthTracker
from pybullet_utils import bullet_client

from joistbt.world import Joist

DT = 1.0 / 200  # s: physics step
EVERY = 4  # physics steps per tracker sample
TORSO_HALF = (0.13, 0.07, 0.02)  # m
FEET = [(x, y, -0.05) for x in (-0.1, 0.1) for y in (-0.1, 0.0, 0.1)]  # m, in the torso frame
SHIN = (0.2, 0.0, -0.05)  # m: a shin sphere ahead of the torso
# a short joist across the x axis: centre line x = 0.5 m, far face x = 0.52 m, ends y = +/-0.2 m
JOIST = Joist(x=0.5, y=0.0, yaw=0.0, height=0.10, width=0.04, length=0.40)
HIGH = 0.20  # m: torso centre height that clears the joist (underside 0.18 m, feet 0.14 m)


class Scene:
    """A floor, one joist and the probe, with a tracker watching them."""

    def __init__(self, joist: Joist = JOIST) -> None:
        self.c = c = bullet_client.BulletClient(connection_mode=p.DIRECT)
        c.setGravity(0, 0, 0)
        c.setPhysicsEngineParameter(fixedTimeStep=DT)
        self.floor = c.createMultiBody(0, c.createCollisionShape(p.GEOM_PLANE))
        half = [joist.width / 2, joist.length / 2, joist.height / 2]
        self.joist = c.createMultiBody(0, c.createCollisionShape(p.GEOM_BOX, halfExtents=half),
                                       -1, [joist.x, joist.y, joist.height / 2],
                                       p.getQuaternionFromEuler([0, 0, joist.yaw]))
        self.yaw = joist.yaw  # the probe faces square to the joist
        foot = c.createCollisionShape(p.GEOM_SPHERE, radius=0.01)
        shin = c.createCollisionShape(p.GEOM_SPHERE, radius=0.015)
        n = len(FEET) + 1
        self.robot = c.createMultiBody(
            1.0, c.createCollisionShape(p.GEOM_BOX, halfExtents=list(TORSO_HALF)), -1,
            [0.0, 0.0, HIGH], [0, 0, 0, 1],
            linkMasses=[0.01] * n, linkCollisionShapeIndices=[foot] * len(FEET) + [shin],
            linkVisualShapeIndices=[-1] * n, linkPositions=[*FEET, SHIN],
            linkOrientations=[[0, 0, 0, 1]] * n, linkInertialFramePositions=[[0, 0, 0]] * n,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * n, linkParentIndices=[0] * n,
            linkJointTypes=[p.JOINT_FIXED] * n, linkJointAxis=[[0, 0, 1]] * n)
        self.shin = len(FEET)
        links = RobotLinks(body=(-1,), shins=(self.shin,), feet=tuple(range(len(FEET))))
        self.tracker = TruthTracker(c, self.robot, links, self.floor, (joist,), (self.joist,),
                                    (0.0, 0.0))
        self.steps = 0

    @property
    def stamp(self) -> float:
        return self.steps * DT

    def put(self, x: float, y: float, z: float = HIGH) -> None:
        """Teleport the probe, at rest and level."""
        self.c.resetBasePositionAndOrientation(self.robot, [x, y, z],
                                               p.getQuaternionFromEuler([0, 0, self.yaw]))
        self.c.resetBaseVelocity(self.robot, [0, 0, 0], [0, 0, 0])

    def step(self, per_step: bool = True) -> None:
        """One physics step; the tracker's ``step`` after it, ``update`` every 4th."""
        self.c.stepSimulation()
        self.steps += 1
        if per_step:
            self.tracker.step(self.stamp)
        if self.steps % EVERY == 0:
            self.tracker.update(self.stamp)

    def walk(self, *corners: tuple[float, float], z: float = HIGH) -> None:
        """Move the probe along the polyline through ``corners``, 5 mm a step (1 m/s)."""
        for a, b in itertools.pairwise(corners):
            for x, y in _points(np.array(a), np.array(b), 0.005):
                self.put(x, y, z)
                self.step()
        while self.steps % EVERY:  # end on a sample
            self.step()

    def close(self) -> None:
        self.c.disconnect()


def _points(a: np.ndarray, b: np.ndarray, spacing: float) -> Iterator[tuple[float, float]]:
    n = max(1, int(np.ceil(np.linalg.norm(b - a) / spacing)))
    for k in range(1, n + 1):
        x, y = a + (b - a) * k / n
        yield float(x), float(y)


@pytest.fixture
def scene() -> Iterator[Scene]:
    s = Scene()
    yield s
    s.close()


def _crossed(scene: Scene) -> bool:
    return scene.tracker.truth(scene.stamp).joists[0].crossed


def _all_beyond(scene: Scene) -> bool:
    """What the position-only judge looked at: body centre and six feet past the far face."""
    c = scene.c
    pts = [c.getBasePositionAndOrientation(scene.robot)[0]]
    pts += [s[0] for s in c.getLinkStates(scene.robot, list(range(len(FEET))))]
    return all(pt[0] > JOIST.x + JOIST.width / 2 for pt in pts)


# -- crossed: the path, not only where the body ends ----------------------------------------

def test_walking_over_the_joist_crosses_it(scene: Scene) -> None:
    scene.walk((0.0, 0.0), (0.8, 0.0))
    assert _crossed(scene)
    (passage,) = scene.tracker.passages(0)
    assert passage.forward
    assert passage.along == pytest.approx(0.0, abs=1e-9)
    # underside 0.20 - 0.02 = 0.18 m against the 0.10 m top
    assert passage.clearance == pytest.approx(0.08, abs=1e-6)


def test_walking_around_the_end_of_a_short_joist_is_not_crossing_it(scene: Scene) -> None:
    scene.walk((0.0, 0.0), (0.0, 0.6), (0.8, 0.6), (0.8, 0.0))
    assert _all_beyond(scene)  # ends where a crossing would
    assert not _crossed(scene)
    (passage,) = scene.tracker.passages(0)
    assert passage.forward and abs(passage.along) == pytest.approx(0.6, abs=1e-9)


def test_passing_just_inside_the_end_crosses_and_just_outside_does_not(scene: Scene) -> None:
    scene.walk((0.0, 0.19), (0.8, 0.19))
    assert _crossed(scene)
    scene.walk((0.8, 0.19), (0.0, 0.19), (0.0, 0.21), (0.8, 0.21))
    assert not _crossed(scene)


def test_going_over_and_coming_back_is_not_crossing(scene: Scene) -> None:
    scene.walk((0.0, 0.0), (0.8, 0.0))
    assert _crossed(scene)
    scene.walk((0.8, 0.0), (0.0, 0.0))
    assert not _crossed(scene)
    assert [ps.forward for ps in scene.tracker.passages(0)] == [True, False]


def test_coming_back_around_the_end_undoes_the_crossing(scene: Scene) -> None:
    # over, back around one end to the start side, forward around the other end
    scene.walk((0.0, 0.0), (0.8, 0.0), (0.8, 0.6), (0.0, 0.6), (0.0, -0.6), (0.8, -0.6),
               (0.8, 0.0))
    assert _all_beyond(scene)
    assert not _crossed(scene)
    assert [ps.forward for ps in scene.tracker.passages(0)] == [True, False, True]


def test_crossing_again_after_coming_back_counts(scene: Scene) -> None:
    scene.walk((0.0, 0.0), (0.8, 0.0), (0.0, 0.0), (0.8, 0.0))
    assert _crossed(scene)


def test_passing_through_the_joist_below_its_top_is_not_crossing(scene: Scene) -> None:
    # torso centre 0.06 m: its underside 0.04 m, below the 0.10 m top
    scene.walk((0.0, 0.0), (0.8, 0.0), z=0.06)
    scene.put(0.8, 0.0)  # ends standing clear beyond the far face
    scene.step()
    assert _all_beyond(scene)
    assert not _crossed(scene)
    (passage,) = scene.tracker.passages(0)
    # -0.06 m as placed; the step's solver has begun pushing the probe out of the joist
    assert -0.07 < passage.clearance < -0.04


def test_crossed_needs_every_foot_beyond_the_far_face(scene: Scene) -> None:
    # body centre 0.6 m: the rear feet at 0.5 m are still over the joist
    scene.walk((0.0, 0.0), (0.6, 0.0))
    assert not _crossed(scene)
    scene.walk((0.6, 0.0), (0.7, 0.0))
    assert _crossed(scene)


@pytest.mark.parametrize(("heading", "along"), [(60.0, 0.90), (0.0, 0.0)])
def test_a_60_deg_joist_is_crossed_only_on_a_path_between_its_ends(heading: float,
                                                                   along: float) -> None:
    # paper-test-5's joist. Turned square to it (60 deg) and walking straight from the
    # origin passes its centre line 1.04 sin 60 deg = 0.90 m from its middle, beyond its
    # 0.415 m half length; heading for its middle passes it there.
    joist = Joist(x=1.04, y=0.0, yaw=math.radians(60.0), height=0.10, width=0.04, length=0.83)
    s = Scene(joist)
    try:
        h = math.radians(heading)
        end = 1.5 * np.array([math.cos(h), math.sin(h)])
        s.walk((0.0, 0.0), (float(end[0]), float(end[1])))
        (passage,) = s.tracker.passages(0)
        assert passage.forward and abs(passage.along) == pytest.approx(along, abs=0.005)
        assert _crossed(s) is (along < joist.length / 2)
    finally:
        s.close()


# -- gone around, and the time with the joist --------------------------------------------
# The probe's torso is 0.13 m half long: its body is within 0.3 m of the joist when the centre
# is within 0.43 m of the footprint. Samples come every 2 cm of walking (0.02 s).

def _joist_truth(scene: Scene):
    return scene.tracker.truth(scene.stamp).joists[0]


def test_walking_over_the_joist_is_not_going_around_it_and_is_timed(scene: Scene) -> None:
    scene.walk((0.0, 0.0), (0.8, 0.0))
    j = _joist_truth(scene)
    assert (j.crossed, j.gone_around) == (True, False)
    # within 0.43 m of the near face (0.48 m) from x 0.06 m (t 0.06 s); the rear feet, 0.1 m
    # behind the centre, beyond the far face (0.52 m) from x 0.62-0.64 m
    assert j.time_s == pytest.approx(0.58, abs=0.021)


def test_walking_around_the_end_is_going_around_it(scene: Scene) -> None:
    scene.walk((0.0, 0.0), (0.0, 0.6), (0.8, 0.6), (0.8, 0.0))
    j = _joist_truth(scene)
    assert (j.crossed, j.gone_around, j.touched_by_body) == (False, True, False)
    # beside the end (y 0.2 m) at y 0.6 m: within 0.43 m of the footprint from x 0.322 m on
    # (t 0.6 + 0.34 s), all of it beyond the far face from x 0.62-0.64 m
    assert j.time_s == pytest.approx(0.64 - 0.34, abs=0.021)


def test_coming_back_around_the_end_undoes_going_around(scene: Scene) -> None:
    scene.walk((0.0, 0.0), (0.0, 0.6), (0.8, 0.6), (0.0, 0.6))
    j = _joist_truth(scene)
    assert (j.crossed, j.gone_around) == (False, False)


def test_standing_short_of_the_joist_has_no_time_with_it(scene: Scene) -> None:
    scene.walk((0.0, 0.0), (0.0, -0.6))
    j = _joist_truth(scene)
    assert (j.crossed, j.gone_around, j.time_s) == (False, False, None)


# -- contacts latch between samples ---------------------------------------------------------

SHIN_ON_JOIST = (JOIST.x - SHIN[0], 0.0, 0.14)  # shin sphere 1 cm into the joist's top
TORSO_ON_JOIST = (JOIST.x, 0.0, 0.115)  # torso underside 5 mm into the joist's top
AWAY = (0.0, 0.0, 0.14)


def _touch_once(scene: Scene, where: tuple[float, float, float], per_step: bool) -> None:
    """A contact lasting one physics step, between two tracker samples."""
    scene.put(*AWAY)
    scene.step(per_step)  # step 1
    scene.put(*where)
    scene.step(per_step)  # step 2: in contact
    scene.put(*AWAY)
    scene.step(per_step)  # step 3
    scene.step(per_step)  # step 4: sampled, no contact now


def test_a_one_step_shin_touch_between_samples_is_counted(scene: Scene) -> None:
    _touch_once(scene, SHIN_ON_JOIST, per_step=True)
    j = scene.tracker.truth(scene.stamp).joists[0]
    assert j.shin_contacts == 1 and not j.touched_by_body


def test_without_step_a_one_step_touch_between_samples_is_missed(scene: Scene) -> None:
    # what ``step`` is for: the 50 Hz sample sees only the last physics step's contacts
    _touch_once(scene, SHIN_ON_JOIST, per_step=False)
    assert scene.tracker.truth(scene.stamp).joists[0].shin_contacts == 0


def test_a_one_step_torso_touch_between_samples_is_latched(scene: Scene) -> None:
    _touch_once(scene, TORSO_ON_JOIST, per_step=True)
    j = scene.tracker.truth(scene.stamp).joists[0]
    assert j.touched_by_body and j.shin_contacts == 0


def test_update_alone_counts_a_touch_it_samples(scene: Scene) -> None:
    scene.put(*SHIN_ON_JOIST)
    for _ in range(EVERY):
        scene.step(per_step=False)
    assert scene.tracker.truth(scene.stamp).joists[0].shin_contacts == 1


def test_a_long_touch_seen_by_step_and_update_is_one_episode(scene: Scene) -> None:
    scene.put(*SHIN_ON_JOIST)
    for _ in range(5 * EVERY):
        scene.step()
    assert scene.tracker.truth(scene.stamp).joists[0].shin_contacts == 1


@pytest.mark.parametrize(("gap_steps", "episodes"), [(10, 1), (30, 2)])
def test_brief_touches_closer_than_the_gap_are_one_episode(scene: Scene, gap_steps: int,
                                                           episodes: int) -> None:
    assert 10 * DT < EPISODE_GAP_S < 30 * DT
    _touch_once(scene, SHIN_ON_JOIST, per_step=True)
    for _ in range(gap_steps - 3):
        scene.step()
    _touch_once(scene, SHIN_ON_JOIST, per_step=True)
    assert scene.tracker.truth(scene.stamp).joists[0].shin_contacts == episodes
