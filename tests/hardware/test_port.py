"""The port handler the bus reads through: the SDK's reads, waiting in ``select`` instead of
polling. On a pty pair: the bytes come through unchanged, and an empty port costs two reads
per packet timeout, not a busy loop."""

from __future__ import annotations

import os
import pty
import threading

import pytest
from joistbt_dynamixel.port import WaitingPortHandler


@pytest.fixture
def handler():
    master, slave = pty.openpty()
    port = WaitingPortHandler(os.ttyname(slave))
    assert port.openPort()
    reads = []
    read = port.ser.read

    def counted(length: int) -> bytes:
        data = read(length)
        reads.append((length, data))
        return data

    port.ser.read = counted
    yield port, master, reads
    port.closePort()
    os.close(master)
    os.close(slave)


def test_a_read_waits_for_the_first_byte_and_returns_it(handler):
    port, master, reads = handler
    port.setPacketTimeoutMillis(2000.0)
    writer = threading.Timer(0.05, os.write, (master, b"\xff\xff\x01\x02\x00\xfc"))
    writer.start()
    data = port.readPort(6)
    writer.join()
    while len(data) < 6:  # a pty may hand the bytes over in pieces
        data += port.readPort(6 - len(data))
    assert data == b"\xff\xff\x01\x02\x00\xfc"
    assert reads[0] == (6, b"")  # empty at first: it waited instead of returning
    assert len(reads) <= 4


def test_an_empty_port_is_read_twice_per_timeout_not_polled(handler):
    port, _, reads = handler
    port.setPacketTimeoutMillis(30.0)
    assert port.readPort(6) == b""
    assert reads == [(6, b""), (6, b"")]
    assert port.isPacketTimeout()
    # past the timeout it does not wait at all
    assert port.readPort(6) == b""
    assert len(reads) == 3
