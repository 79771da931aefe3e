"""Co-simulation: DynamixelBackend through the real dynamixel_sdk on a pty whose servos are the
PyBullet robot's joints, with the simulated L515's frames and IMU through the camera path."""

from __future__ import annotations

import json

import numpy as np
import pytest
from joistbt_dynamixel import DynamixelBackend
from joistbt_dynamixel import control_table as ct
from joistbt_dynamixel.cosim import CoSimBackend, PhysicsBus, PhysicsState, cosim_backend

from joistbt.backend import Backend, Fault, JointTargets, RobotPort
from joistbt.locomotion import load_robot, stand_pose
from joistbt.runtime.shutdown import opened
from joistbt.sensors import GRAVITY
from joistbt.world import load_world

ROBOT = load_robot()
FEMUR = ROBOT.joint_names.index("left_front_femur")


def bus_events(backend: CoSimBackend, ev: str) -> list[dict]:
    assert backend.world_link.log is not None
    rows = [json.loads(line) for line in backend.world_link.log.read_text().splitlines()]
    return [r for r in rows if r["ev"] == ev]


def test_the_factory_takes_what_run_mission_passes_and_ignores_the_rest():
    backend = cosim_backend(world=load_world("paper-test-3"), robot=ROBOT, gui=False, seed=3,
                            record=None, rate_hz=20.0, something_new=1)
    assert isinstance(backend, DynamixelBackend) and isinstance(backend, Backend)
    assert backend.rate_hz == 20.0 and backend.world_link.world.name == "paper-test-3"
    assert not backend.world_link.running  # nothing starts before open()
    backend.close()  # safe on a backend that never opened


def test_cosim_stands_moves_a_joint_and_senses(tmp_path):
    """One world process for all (a second would share the two cores with the first)."""
    log = tmp_path / "bus.jsonl"
    backend = cosim_backend(world="paper-test-1", seed=0, torque_ramp_s=0.1, bus_log=log)
    with opened(backend, ROBOT):  # start-up, then the runtime's stand-up
        stands_through_the_bus_and_the_physics_agrees(backend)
        a_joint_command_moves_the_physics_joint_and_reads_back_over_the_bus(backend)
        depth_frames_and_imu_samples_arrive_on_the_backend_clock(backend)
    assert not backend.world_link.running  # closing stopped the world process


def stands_through_the_bus_and_the_physics_agrees(cosim: CoSimBackend) -> None:
    state = cosim.joint_state()
    # loaded, a compliant servo stops a few counts short of its goal (the settle's tolerance)
    assert np.allclose(state.positions, stand_pose(ROBOT), atol=5 * ROBOT.servo.rad_per_count)
    physics = cosim.physics_state()
    assert np.abs(state.positions - physics.positions).max() <= 2 * ROBOT.servo.rad_per_count
    # the start-up went over the pty as Protocol 1.0: pings, compliance, torque ramp
    rx = bus_events(cosim, "rx")
    assert {e["id"] for e in rx if e["inst"] == ct.INST_PING} == set(range(1, 19))
    assert any(e["inst"] == ct.INST_SYNC_WRITE and e["params"][:2] == [24, 1] for e in rx)
    assert not bus_events(cosim, "compliance_differs")
    assert cosim.faults() == []
    truth = cosim.ground_truth()
    assert truth is not None and not truth.fell
    assert not hasattr(RobotPort(cosim), "ground_truth")


def a_joint_command_moves_the_physics_joint_and_reads_back_over_the_bus(cosim: CoSimBackend
                                                                         ) -> None:
    start = cosim.joint_state().positions
    goal = start.copy()
    goal[FEMUR] += 0.15  # lift the left front foot a little
    cosim.command(JointTargets(goal, np.full(18, 1.0)))
    cosim.advance(0.04)
    for _ in range(40):  # up to 1.6 s: 0.15 rad at 1 rad/s takes 0.15 s
        cosim.advance(0.04)
        if abs(cosim.joint_state().positions[FEMUR] - goal[FEMUR]) < 0.02:
            break
    got = cosim.joint_state().positions
    assert got[FEMUR] == pytest.approx(goal[FEMUR], abs=0.02)
    assert cosim.physics_state().positions[FEMUR] == pytest.approx(goal[FEMUR], abs=0.02)
    others = np.arange(18) != FEMUR
    assert np.abs(got[others] - start[others]).max() < 0.05
    # the femur's Present Position came back in status packets of its servo
    sid = ROBOT.servos["left_front_femur"].id
    counts = [e["params"][0] | e["params"][1] << 8 for e in bus_events(cosim, "tx")
              if e["id"] == sid and len(e["params"]) == 6]
    assert abs(counts[-1] - ROBOT.servos["left_front_femur"].to_counts(goal[FEMUR], ROBOT.servo)
               ) <= 5
    cosim.command(JointTargets(start, np.full(18, 1.0)))  # and back down
    for _ in range(25):
        cosim.advance(0.04)
    assert cosim.faults() == []


def depth_frames_and_imu_samples_arrive_on_the_backend_clock(cosim: CoSimBackend) -> None:
    cosim.imu_samples()  # drop what came before
    t0 = cosim.now()
    while cosim.now() - t0 < 1.0:
        cosim.advance(0.04)
    frame = cosim.depth_frame()
    now = cosim.now()
    world = cosim.world_link.world
    assert frame is not None and frame.depth.shape == (world.camera.height, world.camera.width)
    # a frame every 1/3 s, delivered its latency after capture, stamped on the backend clock
    assert now - 1.0 / world.camera.rate_hz - world.latency_s - 1e-6 < frame.stamp <= now
    assert np.isfinite(frame.depth).mean() > 0.5  # the floor ahead, in metres
    samples = cosim.imu_samples()
    stamps = np.array([s.stamp for s in samples])
    assert len(samples) >= 0.8 * world.imu.rate_hz * 1.0  # about a second's worth
    assert np.all(np.diff(stamps) > 0) and t0 - 0.1 < stamps[0] and stamps[-1] <= now
    accel = np.array([s.accel for s in samples])
    assert np.linalg.norm(accel.mean(axis=0)) == pytest.approx(GRAVITY, abs=0.3)
    # specific force points up: the camera looks down and ahead, so +y (image down) reads -g
    assert accel.mean(axis=0)[1] < -0.8 * GRAVITY
    assert np.abs(np.array([s.gyro for s in samples]).mean(axis=0)).max() < 0.05


class StillWorld:
    """A RealTimeWorld stand-in: the physics state is set by the test, targets collected."""

    def __init__(self, positions: np.ndarray) -> None:
        self.posted: list[JointTargets] = []
        self.set(positions)

    def set(self, positions, speeds=None, efforts=None, faults=(), mono=0.0) -> None:
        self.state = PhysicsState(mono, mono, np.asarray(positions, float),
                                  np.zeros(18) if speeds is None else np.asarray(speeds, float),
                                  np.zeros(18) if efforts is None else np.asarray(efforts, float),
                                  tuple(faults))

    def post(self, targets: JointTargets) -> None:
        self.posted.append(targets)


def test_the_physics_bus_maps_registers_to_joints_and_back():
    q = stand_pose(ROBOT)
    world = StillWorld(q)
    model = PhysicsBus(ROBOT, world)
    events: list[tuple[str, dict]] = []
    model.event = lambda ev, **kw: events.append((ev, kw))
    ch = ROBOT.servos["left_front_femur"]
    servo = model.servos[ch.id]
    assert servo.position == ch.to_counts(q[FEMUR], ROBOT.servo)
    # torque off: every joint is held where it is
    model.applied(0.0)
    assert len(world.posted) == 1 and np.allclose(world.posted[0].positions, q,
                                                  atol=ROBOT.servo.rad_per_count)
    # torque on, a goal and a Moving Speed: that joint's target (rad) and speed (rad/s)
    for s in model.servos.values():
        s.write(ct.TORQUE_ENABLE.address, b"\x01")
    goal = ch.to_counts(q[FEMUR] + 0.2, ROBOT.servo)
    servo.write(ct.GOAL_POSITION.address, goal.to_bytes(2, "little") + (100).to_bytes(2, "little"))
    model.applied(0.1)
    target = world.posted[-1]
    assert target.positions[FEMUR] == pytest.approx(q[FEMUR] + 0.2, abs=ROBOT.servo.rad_per_count)
    assert target.velocities[FEMUR] == pytest.approx(100 * 0.111 * 2 * np.pi / 60)
    model.applied(0.2)
    assert len(world.posted) == 2  # nothing new written: nothing posted
    # the physics moves and loads the joint: Present Position, Speed, Load in the servo's sense
    moved = q.copy()
    moved[FEMUR] += 0.1
    speeds, efforts = np.zeros(18), np.zeros(18)
    speeds[FEMUR], efforts[FEMUR] = 0.5, 0.9
    world.set(moved, speeds, efforts, mono=1.0)
    model.refresh(1.0)
    servo.update(1.0, None)
    err, data = servo.read(ct.PRESENT_POSITION.address, 6)
    assert err == 0
    assert data[0] | data[1] << 8 == ch.to_counts(moved[FEMUR], ROBOT.servo)
    speed = ct.decode_speed(data[2] | data[3] << 8)
    load = ct.decode_speed(data[4] | data[5] << 8)
    assert ch.direction * speed * 0.111 * 2 * np.pi / 60 == pytest.approx(0.5, abs=0.006)
    assert ch.direction * load == round(0.9 / ROBOT.servo.stall_torque_nm * 1023)
    # an overload in the physics is the servo's overload bit; alarm shutdown drops its torque
    overload = Fault(1.0, "overload", ch.id, ch.joint, "1.7 N m")
    world.set(moved, faults=[overload], mono=2.0)
    model.refresh(2.0)
    assert servo.error_bits() & ct.ERROR_OVERLOAD and servo.get(ct.TORQUE_LIMIT) == 0
    model.applied(2.0)
    held = world.posted[-1].positions[FEMUR]
    assert held == pytest.approx(moved[FEMUR], abs=ROBOT.servo.rad_per_count)  # held there
    assert ("physics_fault", {"id": ch.id, "kind": "overload", "detail": "1.7 N m"}) in events


def test_heat_and_battery_follow_the_joint_torques():
    q = stand_pose(ROBOT)
    world = StillWorld(q)
    model = PhysicsBus(ROBOT, world)
    sid = ROBOT.servos["left_front_femur"].id
    efforts = np.zeros(18)
    efforts[FEMUR] = 1.0  # N m, held for ten minutes
    for k in range(1, 601):
        world.set(q, efforts=efforts, mono=float(k))
        model.refresh(float(k))
    hot, idle = model.servos[sid], model.servos[ROBOT.servos["left_front_coxa"].id]
    assert hot.temperature_c > 90 and idle.temperature_c == 30
    assert hot.voltage_dv < 120  # the battery sags under the load current


def test_a_compliance_write_the_physics_does_not_model_is_logged():
    world = StillWorld(stand_pose(ROBOT))
    model = PhysicsBus(ROBOT, world)
    events: list[tuple[str, dict]] = []
    model.event = lambda ev, **kw: events.append((ev, kw))
    servo = model.servos[5]
    servo.write(ct.CW_COMPLIANCE_MARGIN.address, bytes([4, 4, 64, 64]))
    servo.write(ct.TORQUE_ENABLE.address, b"\x01")
    model.applied(0.0)
    assert events == [("compliance_differs", {"id": 5, "written": [4, 4, 64, 64, 32],
                                              "physics": [1, 1, 32, 32, 32]})]


def test_a_real_time_cosim_stands_on_the_wall_clock():
    backend = cosim_backend(world="paper-test-3", seed=0, torque_ramp_s=0.1, realtime=True,
                            camera=False)
    with opened(backend, ROBOT):
        assert backend.lockstep is None and backend.timing()["lockstep"] is False
        state = backend.joint_state()
        assert np.allclose(state.positions, stand_pose(ROBOT), atol=5 * ROBOT.servo.rad_per_count)
        assert backend.faults() == []


# in lock step (the default) the run is the same however loaded the machine is
@pytest.mark.parametrize("world, outcome", [("paper-test-3", "sidestepped"),
                                            ("paper-test-1", "climbed")])
def test_the_real_robots_code_path_ends_the_paper_test_as_the_simulator_does(world, outcome):
    # the Dynamixel backend over Protocol 1.0 bytes to servos that are the physics' joints,
    # the simulated L515 through the camera path, the estimator and tree as on the robot
    from joistbt.runtime.session import RunSettings, run_mission

    r = run_mission(RunSettings(world=world, backend="cosim", record_gif=False)).result
    why = {k: r.get(k) for k in ("status", "outcome", "reason", "joists", "estimator")}
    assert r["backend"] == "cosim" and r["status"] == "SUCCESS", why
    assert r["outcome"] == outcome, why
    assert r["fell"] is False and not r["joists"][0]["touched_by_body"], why
    assert r["joists"][0]["crossed"] == (outcome == "climbed"), why
