"""DynamixelBackend through the Backend protocol on the virtual bus, as `joistbt run` uses it."""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pytest
from dynamixel_sdk import COMM_SUCCESS, PacketHandler, PortHandler
from joistbt_dynamixel import DynamixelBackend
from joistbt_dynamixel import control_table as ct

from joistbt.backend import Backend, BackendFault, JointTargets, ServoBackend, create_backend
from joistbt.errors import JoistbtError
from joistbt.locomotion import load_robot, stand_pose
from joistbt.perception.camera import CameraIntrinsics, DepthFrame
from joistbt.sensors import ImuSample

ROBOT = load_robot()


def test_entry_point_builds_a_protocol_backend(virtual_bus):
    bus = virtual_bus()
    backend = create_backend("dynamixel", port=bus.port, robot="phantomx_ax18", camera=None)
    assert isinstance(backend, DynamixelBackend) and isinstance(backend, Backend)
    # real servos: the runtime stands it up and sits it down through these calls
    assert isinstance(backend, ServoBackend)
    assert not isinstance(create_backend("pybullet"), ServoBackend)  # a simulator holds
    with pytest.raises(JoistbtError, match="unknown camera 'kinect'"):
        DynamixelBackend(port=bus.port, camera="kinect")


def test_joint_state_is_the_servo_counts_through_the_calibration(virtual_bus):
    bus = virtual_bus("--seed", "4")
    said: list[str] = []
    with DynamixelBackend(port=bus.port, torque_ramp_s=0.1,
                          warn=said.append,
                          warn_voltage=12.5, warn_temperature_c=30) as backend:
        state = backend.joint_state()
        assert backend.bulk_read is False
        assert backend.depth_frame() is None and backend.ground_truth() is None
        for _ in range(19):  # health is read one servo a tick: all 18 again
            backend.advance(0.04)
    # a low battery and a hot servo are said once per servo (the thresholds set high here)
    assert said == backend.warnings
    volts = [w for w in said if "reads 12.0 V, below 12.5 V: charge the battery" in w]
    heat = [w for w in said if "is at 32 C (warning at 30 C" in w]
    assert len(volts) == len(heat) == 18
    assert "servo 7 (right_back_coxa) reads 12.0 V" in " ".join(volts)
    counts = {e["id"]: e["params"][0] | e["params"][1] << 8
              for e in bus.events("tx") if len(e["params"]) == 6}
    for i, name in enumerate(ROBOT.joint_names):
        ch = ROBOT.servos[name]
        assert state.positions[i] == pytest.approx(ch.from_counts(counts[ch.id], ROBOT.servo))
    assert np.all(state.velocities == 0.0)


def test_commands_out_of_range_are_refused_whole(virtual_bus):
    bus = virtual_bus()
    with DynamixelBackend(port=bus.port, torque_ramp_s=0.1) as backend:
        q = stand_pose(ROBOT)
        q[1] = math.radians(120.0)  # left_front_femur past its 100 deg limit
        with pytest.raises(JoistbtError, match=r"left_front_femur = 120\.0 deg is outside"):
            backend.command(JointTargets(q))
        with pytest.raises(JoistbtError, match="expected 18 finite angles"):
            backend.command(JointTargets(np.full(18, np.nan)))


def test_opened_stands_up_then_a_walk_ends_standing(virtual_bus):
    from joistbt.locomotion import PoseParams, walk
    from joistbt.runtime.poses import play_and_settle
    from joistbt.runtime.shutdown import opened

    near_stand = stand_pose(ROBOT) + 0.05  # legs a little off the stand pose
    start = ",".join(f"{ROBOT.servos[n].id}:{ROBOT.servos[n].to_counts(near_stand[i], ROBOT.servo)}"
                     for i, n in enumerate(ROBOT.joint_names))
    bus = virtual_bus("--start", start)
    fast = PoseParams(body_speed=0.12, joint_speed=2.4, foot_speed=0.3, step_time=0.15,
                      min_phase_time=0.08)
    backend = DynamixelBackend(port=bus.port, torque_ramp_s=0.1)
    with opened(backend, ROBOT, fast):  # start-up, then the runtime's stand-up
        q = backend.joint_state().positions
        assert np.allclose(q, stand_pose(ROBOT), atol=ROBOT.servo.rad_per_count)
        assert not hasattr(backend, "odometry")  # the pose is the state estimator's
        assert backend.imu_samples() == []  # no camera, no IMU
        play_and_settle(backend, ROBOT, walk(ROBOT, 0.10, start=q))  # one tripod cycle, 1 s
        assert backend.faults() == []
    got = bus.settled()
    want = {ROBOT.servos[n].id: ROBOT.servos[n].to_counts(stand_pose(ROBOT)[i], ROBOT.servo)
            for i, n in enumerate(ROBOT.joint_names)}
    assert all(abs(got[i] - want[i]) <= 1 for i in want)  # the walk ends standing


class FakeCamera:
    """A CameraSource: one frame and IMU samples stamped on the clock it is started with."""

    def __init__(self) -> None:
        self.clock = None
        self.stopped = 0
        self.pending: list[ImuSample] = []

    def start(self, clock):
        self.clock = clock

    def stop(self):
        self.stopped += 1

    def latest(self):
        return DepthFrame(self.clock(), np.ones((2, 2), np.float32),
                          CameraIntrinsics(2, 2, 1.0, 1.0, 0.5, 0.5))

    def imu_samples(self):
        out, self.pending = self.pending, []
        return out


def test_a_camera_source_gives_frames_and_drained_imu_samples_on_the_backend_clock(
        virtual_bus):
    bus = virtual_bus()
    camera = FakeCamera()
    backend = DynamixelBackend(port=bus.port, camera=camera,
                               torque_ramp_s=0.1)
    with backend:
        assert camera.clock == backend.now  # started with the backend's clock
        frame = backend.depth_frame()
        assert frame is not None and 0 < frame.stamp <= backend.now()
        assert not hasattr(frame, "camera_pose")
        up = np.array([0.0, -9.81, 0.0])
        camera.pending = [ImuSample(backend.now(), up, np.zeros(3)) for _ in range(3)]
        got = backend.imu_samples()
        assert len(got) == 3 and np.allclose(got[0].accel, up)
        assert backend.imu_samples() == []  # drained
    assert camera.stopped == 1
    with pytest.raises(JoistbtError, match="unknown camera"):
        DynamixelBackend(port=bus.port, camera=object())
    with pytest.raises(JoistbtError, match=r"unknown option\(s\) odometry"):
        DynamixelBackend(port=bus.port, odometry="gait")  # the pose is the estimator's


def test_ctrl_c_near_the_sitting_pose_sits_exactly_into_it(virtual_bus):
    from joistbt.locomotion import PoseParams, sit_pose
    from joistbt.runtime.shutdown import opened

    # where a Ctrl-C 0.8 s into `pose stand --speed-scale 4` stopped the robot: feet flat,
    # the left back foot within the planner's 1 mm footprint tolerance of its sitting spot
    stopped = {1: 512, 2: 512, 3: 687, 4: 332, 5: 464, 6: 565, 7: 513, 8: 512, 9: 693,
               10: 334, 11: 465, 12: 561, 13: 513, 14: 511, 15: 690, 16: 331, 17: 458, 18: 567}
    bus = virtual_bus("--start", ",".join(f"{i}:{c}" for i, c in stopped.items()))
    fast = PoseParams(body_speed=0.12, joint_speed=2.4, foot_speed=0.3, step_time=0.15,
                      min_phase_time=0.08)
    backend = DynamixelBackend(port=bus.port, torque_ramp_s=0.1, warn=lambda _: None)
    with pytest.raises(KeyboardInterrupt), opened(backend, ROBOT, fast, stand=False):
        raise KeyboardInterrupt  # Ctrl-C: stop, sit down slowly, torque off
    want = {ROBOT.servos[n].id: ROBOT.servos[n].to_counts(sit_pose(ROBOT)[i], ROBOT.servo)
            for i, n in enumerate(ROBOT.joint_names)}
    assert bus.settled() == want  # the virtual horns reach their goals exactly
    last = [e for e in bus.events("rx") if e["inst"] == ct.INST_SYNC_WRITE][-1]["params"]
    assert last[:2] == [24, 1] and last[3::2] == [0] * 18  # torque off once sitting


def with_compliance(**values: int):
    """The robot file's robot with other compliance registers."""
    return dataclasses.replace(ROBOT, servo=dataclasses.replace(ROBOT.servo, **values))


def test_start_up_writes_the_robot_files_compliance_to_every_servo(virtual_bus):
    bus = virtual_bus()
    # the factory values are margin 1, slope 32, punch 32
    robot = with_compliance(compliance_margin=2, compliance_slope=16, punch=40)
    with DynamixelBackend(port=bus.port, robot=robot, torque_ramp_s=0.1):
        pass
    port = PortHandler(bus.port)  # read back with the bare SDK
    assert port.openPort() and port.setBaudRate(1_000_000)
    ph = PacketHandler(1.0)
    try:
        for sid in range(1, 19):
            # CW/CCW compliance margin, CW/CCW compliance slope; punch
            assert ph.readTxRx(port, sid, ct.CW_COMPLIANCE_MARGIN.address, 4) == (
                [2, 2, 16, 16], COMM_SUCCESS, 0), f"servo {sid}"
            assert ph.read2ByteTxRx(port, sid, ct.PUNCH.address) == (40, COMM_SUCCESS, 0)
    finally:
        port.closePort()
    # written before the torque goes on, so the servos never push with the factory values
    rx = bus.events("rx")
    torque_on = next(e["t"] for e in rx if e["inst"] == ct.INST_SYNC_WRITE
                     and e["params"][:2] == [ct.TORQUE_ENABLE.address, 1]
                     and e["params"][3] == 1)
    writes = [e for e in rx if e["inst"] == ct.INST_WRITE
              and e["params"][0] in (ct.CW_COMPLIANCE_MARGIN.address, ct.PUNCH.address)]
    # each servo's two writes (a retry on a loaded machine repeats one, byte for byte)
    assert len({(e["id"], e["params"][0]) for e in writes}) == 36
    assert all(e["t"] < torque_on for e in writes)


def test_a_compliance_value_the_servo_refuses_stops_start_up_by_name(virtual_bus):
    bus = virtual_bus()
    backend = DynamixelBackend(port=bus.port, robot=with_compliance(punch=1100),
                               torque_ramp_s=0.1)
    with pytest.raises(BackendFault) as raised:
        backend.open()
    faults = raised.value.faults
    assert sorted(f.servo_id for f in faults) == list(range(1, 19))
    assert str(faults[0]) == ("servo 2 (left_front_coxa): range "
                              "(writing punch 1100 (address 48))")
    assert not any(e["inst"] == ct.INST_SYNC_WRITE for e in bus.events("rx"))  # no torque


def test_watchdog_holds_when_advance_stops(virtual_bus):
    bus = virtual_bus()
    with DynamixelBackend(port=bus.port, torque_ramp_s=0.1) as backend:
        start = backend.joint_state().positions
        backend.command(JointTargets(start))  # a target where the legs already are
        backend.advance(0.04)
        time.sleep(0.6)  # no ticks, but nothing is moving: nothing to stop, no fault
        assert backend.faults() == []
        goal = start + np.where(np.arange(18) % 3 == 1, 0.5, 0.0)  # femurs up 0.5 rad
        backend.command(JointTargets(goal, np.full(18, 0.3)))  # ~1.7 s of motion
        backend.advance(0.04)
        t_last = time.monotonic()
        while not backend.faults() and time.monotonic() - t_last < 2.0:
            time.sleep(0.01)  # the "tree" hangs: no advance
        faults = backend.faults()
        assert [f.kind for f in faults] == ["watchdog"]
        assert backend.halted_at is not None
        backend.advance(0.04)  # a late tick after the trip moves nothing
        backend.command(JointTargets(goal))
        backend.advance(0.04)
    syncs = [e for e in bus.events("rx")
             if e["inst"] == ct.INST_SYNC_WRITE and e["params"][:2] == [30, 4]]
    bus.settled()
    # goal = present before torque on, the idle target, the far goal, the watchdog's hold;
    # nothing after the trip
    assert len(syncs) == 4
    still = [e for e in bus.events("still") if e["t"] > syncs[2]["t"]]
    assert 0.3 < still[0]["at"] - syncs[2]["t"] <= 0.5


def test_a_closed_backend_says_so():
    backend = DynamixelBackend(port="/dev/ttyUSB97")
    with pytest.raises(JoistbtError, match="not open"):
        backend.advance(0.04)
    with pytest.raises(JoistbtError, match="port /dev/ttyUSB97 does not exist"):
        backend.open()
    backend.close()  # safe to call twice, and on a backend that never opened
    backend.close()
