"""The virtual bus answers the unmodified dynamixel_sdk as AX-18A firmware does."""

from __future__ import annotations

import time

import pytest
from dynamixel_sdk import COMM_RX_TIMEOUT, COMM_SUCCESS, PacketHandler, PortHandler
from joistbt_dynamixel import control_table as ct


@pytest.fixture
def sdk(virtual_bus):
    bus = virtual_bus("--ids", "1-3", "--fault", "overheating:3")
    port = PortHandler(bus.port)
    assert port.openPort() and port.setBaudRate(1_000_000)
    yield port, PacketHandler(1.0), bus
    port.closePort()


def test_ping_read_and_write_status(sdk):
    port, ph, _ = sdk
    assert ph.ping(port, 1) == (18, COMM_SUCCESS, 0)
    assert ph.read1ByteTxRx(port, 2, ct.ID.address) == (2, COMM_SUCCESS, 0)
    t0 = time.perf_counter()
    ph.read1ByteTxRx(port, 1, ct.RETURN_DELAY_TIME.address)
    assert time.perf_counter() - t0 >= 250 * 2e-6  # factory return delay, 500 us
    assert ph.write2ByteTxRx(port, 1, ct.GOAL_POSITION.address, 1024) == (COMM_SUCCESS,
                                                                         ct.ERROR_RANGE)
    assert ph.write2ByteTxRx(port, 1, ct.CCW_ANGLE_LIMIT.address, 800) == (COMM_SUCCESS, 0)
    assert ph.write2ByteTxRx(port, 1, ct.GOAL_POSITION.address, 900) == (COMM_SUCCESS,
                                                                        ct.ERROR_ANGLE_LIMIT)
    # a servo over its temperature limit says so in every status packet
    assert ph.ping(port, 3) == (18, COMM_SUCCESS, ct.ERROR_OVERHEATING)
    assert ph.ping(port, 7)[1] == COMM_RX_TIMEOUT  # no such servo on the bus


def test_reg_write_waits_for_action(sdk):
    port, ph, _ = sdk
    assert ph.regWriteTxRx(port, 2, ct.GOAL_POSITION.address, 2, [0x58, 0x02]) == (
        COMM_SUCCESS, 0)
    assert ph.read1ByteTxRx(port, 2, ct.REGISTERED.address)[0] == 1
    assert ph.read2ByteTxRx(port, 2, ct.GOAL_POSITION.address)[0] != 600
    assert ph.action(port, ct.BROADCAST_ID) == COMM_SUCCESS
    assert ph.read2ByteTxRx(port, 2, ct.GOAL_POSITION.address)[0] == 600
    assert ph.read1ByteTxRx(port, 2, ct.REGISTERED.address)[0] == 0
    # ACTION with nothing registered, and an unknown instruction: instruction error
    _, result, error = ph.txRxPacket(port, [0, 0, 2, 2, ct.INST_ACTION, 0])
    assert (result, error) == (COMM_SUCCESS, ct.ERROR_INSTRUCTION)
    _, result, error = ph.txRxPacket(port, [0, 0, 2, 2, 0x44, 0])
    assert (result, error) == (COMM_SUCCESS, ct.ERROR_INSTRUCTION)


def test_silent_on_sync_read_and_bulk_read(sdk):
    port, ph, bus = sdk
    assert ph.bulkReadTx(port, [2, 1, 36], 3) == COMM_SUCCESS
    assert ph.readRx(port, 1, 2)[1] == COMM_RX_TIMEOUT
    _, result, _ = ph.txRxPacket(port, [0, 0, 1, 4, ct.INST_SYNC_READ, 36, 2, 0])
    assert result == COMM_RX_TIMEOUT
    assert [e["inst"] for e in bus.events("silent")] == [ct.INST_BULK_READ]
    assert ph.ping(port, 1) == (18, COMM_SUCCESS, 0)  # and the bus is fine afterwards


def test_horn_moves_to_the_goal_at_the_moving_speed(sdk):
    port, ph, _ = sdk
    start = ph.read2ByteTxRx(port, 1, ct.PRESENT_POSITION.address)[0]
    goal = start + 100
    assert ph.write1ByteTxRx(port, 1, ct.TORQUE_ENABLE.address, 1) == (COMM_SUCCESS, 0)
    # 100 units = 11.1 rpm = 227 counts/s: 100 counts take 0.44 s
    data = [goal & 0xFF, goal >> 8, 100, 0]
    assert ph.writeTxRx(port, 1, ct.GOAL_POSITION.address, 4, data) == (COMM_SUCCESS, 0)
    time.sleep(0.1)
    mid = ph.readTxRx(port, 1, ct.PRESENT_POSITION.address, 6)[0]
    assert start < (mid[0] | mid[1] << 8) < goal
    assert ct.decode_speed(mid[2] | mid[3] << 8) == 100
    assert ph.read1ByteTxRx(port, 1, ct.MOVING.address)[0] == 1
    time.sleep(0.5)
    assert ph.read2ByteTxRx(port, 1, ct.PRESENT_POSITION.address)[0] == goal
    assert ph.read1ByteTxRx(port, 1, ct.MOVING.address)[0] == 0


def test_a_broken_packet_is_dropped_and_the_bus_recovers(sdk):
    port, ph, bus = sdk
    port.writePort(bytes([0xFF, 0xFF, 0x01, 0x40, 0x02]))  # says 64 bytes follow; 1 does
    time.sleep(0.02)  # longer than the firmware waits for the rest of a packet
    assert ph.ping(port, 1) == (18, COMM_SUCCESS, 0)
    assert bus.events("incomplete")[0]["bytes"] == [0xFF, 0xFF, 0x01, 0x40, 0x02]
    # a bad checksum on an instruction: the servo answers with the checksum error bit
    _, result, error = ph.txRxPacket(port, [0, 0, 1, 2, ct.INST_PING, 0])
    assert (result, error) == (COMM_SUCCESS, 0)
    port.writePort(bytes([0xFF, 0xFF, 0x01, 0x02, 0x01, 0x00]))  # checksum should be 0xFB
    time.sleep(0.05)
    reply = port.readPort(6)
    assert list(reply) == [0xFF, 0xFF, 0x01, 0x02, ct.ERROR_CHECKSUM, (~(1 + 2 + 16)) & 0xFF]
