"""MotionRunner on a recording backend: targets follow the motion, speeds never 0, halts safe,
odometry reckons the commanded displacement."""


import numpy as np
import pytest

from joistbt.locomotion import MotionRunner, stand_pose, walk
from joistbt.locomotion.geometry import LEG_NAMES

from .fakes import RecordingBackend


def _play(runner, backend, dt=0.02, until=None):
    while runner.busy and (until is None or backend.t < until - 1e-9):
        runner.step()
        backend.t += dt


def test_runner_plays_a_walk_and_reckons_it(robot):
    backend = RecordingBackend()
    backend.t = 5.0
    runner = MotionRunner(backend, robot, rate_hz=50.0)
    m = walk(robot, 0.3)
    runner.submit(m)
    assert runner.busy and runner.progress == 0.0
    _play(runner, backend)
    assert not runner.busy and runner.progress == 1.0
    stamps = [t for t, _ in backend.commands]
    assert stamps[0] == 5.0
    first = backend.commands[0][1]
    assert np.array_equal(first.positions, stand_pose(robot))
    assert np.allclose(backend.commands[-1][1].positions, m.end)
    for t, cmd in backend.commands:
        assert np.allclose(cmd.positions, m.joints(t - 5.0))
        assert cmd.velocities is not None and np.all(cmd.velocities > 0)
        assert np.all(cmd.velocities <= robot.servo.max_speed)
    assert backend.advanced == 0


def test_velocity_is_the_speed_over_the_next_period(robot):
    backend = RecordingBackend()
    runner = MotionRunner(backend, robot, rate_hz=50.0)
    m = walk(robot, 0.2)
    runner.submit(m)
    backend.t = 1.1
    runner.step()
    expect = np.abs(m.joints(1.12) - m.joints(1.1)) * 50.0
    got = runner.last_velocities
    moving = expect > runner.min_velocity
    assert moving.any()
    assert np.allclose(got[moving], expect[moving])
    assert np.all(got[~moving] == runner.min_velocity)


def test_planned_contact_is_the_playing_motions_schedule(robot):
    backend = RecordingBackend()
    runner = MotionRunner(backend, robot)
    assert runner.planned_contact() is None  # idle: no schedule
    m = walk(robot, 0.4)
    runner.submit(m)
    _play(runner, backend, until=1.27)  # mid-swing of a tripod
    down = runner.planned_contact()
    t = runner.elapsed
    assert down is not None and down.sum() == 3
    lifted = set(m.lifted_at(t))
    assert np.array_equal(down, m.contact_at(t))
    assert not any(down[k] for k, leg in enumerate(LEG_NAMES) if leg in lifted)


def test_halt_midway_sets_lifted_feet_down_and_stops(robot):
    backend = RecordingBackend()
    runner = MotionRunner(backend, robot)
    m = walk(robot, 0.4)
    runner.submit(m)
    _play(runner, backend, until=1.27)  # mid-swing of a tripod
    t_stop = runner.elapsed
    assert m.lifted_at(t_stop), "the test must stop with legs in the air"
    runner.halt()
    ending = runner.current
    assert ending is not None and ending.name.endswith("/halt")
    assert np.allclose(ending.joints(0.0), m.joints(t_stop))
    assert ending.contact[-1].all() and not ending.lifted_at(ending.duration)
    _play(runner, backend)
    assert not runner.busy
    # every lifted foot went back exactly to where it left the floor
    final = ending.feet[-1]
    assert np.allclose(final[:, 2], 0.0, atol=1e-9)


def test_halt_when_idle_or_standing_is_harmless(robot):
    backend = RecordingBackend()
    runner = MotionRunner(backend, robot)
    runner.halt()
    assert not runner.busy and runner.progress == 0.0
    m = walk(robot, 0.1)
    h = m.halt(0.0)
    assert np.allclose(h.end, m.start)


def test_rate_must_be_positive(robot):
    with pytest.raises(ValueError, match="rate_hz"):
        MotionRunner(RecordingBackend(), robot, rate_hz=0.0)


def test_played_lists_each_motion_with_its_times_and_how_it_ended(robot):
    backend = RecordingBackend()
    backend.t = 2.0
    runner = MotionRunner(backend, robot, rate_hz=50.0)
    first = walk(robot, 0.1)
    runner.submit(first)
    _play(runner, backend)  # played to its end
    done_at = backend.t - 0.02  # the step that sent its end
    second = walk(robot, 0.4)
    runner.submit(second)
    _play(runner, backend, until=done_at + 1.3)
    halted_from = backend.t
    runner.halt()  # its safe stop plays, then it counts as halted
    _play(runner, backend)
    runner.submit(walk(robot, 0.2))
    runner.submit(walk(robot, 0.3))  # replaces the one before where it stands
    p = runner.played
    assert [m.how for m in p] == ["done", "halted", "replaced", ""]
    assert [m.name for m in p] == ["walk +0.100 m", "walk +0.400 m", "walk +0.200 m",
                                   "walk +0.300 m"]
    assert (p[0].start, p[0].planned_s) == (2.0, first.duration)
    assert p[0].end == pytest.approx(2.0 + first.duration, abs=0.02)
    assert p[1].start == pytest.approx(done_at + 0.02) and p[1].end > halted_from
    assert p[2].start == p[2].end == p[3].start and p[3].end is None
