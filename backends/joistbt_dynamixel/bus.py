"""The servo bus through dynamixel_sdk: ping, reads, writes and sync writes with retries.

Every status packet's error byte goes to ``on_status`` (the backend turns it
into faults); a transaction that times out or arrives corrupt is sent again up
to ``retries`` times before it is reported as failed. An I/O error of the port
itself (the adapter unplugged, the port closed: pyserial's SerialException, a
termios or OS error) is ``BusLost``, naming the port, what was under way and which
servos were last heard; from then on every call raises it at once, untouched port.
"""

from __future__ import annotations

import functools
import re
import termios
import threading
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from typing import Any, TypeVar

from dynamixel_sdk import (
    COMM_RX_CORRUPT,
    COMM_RX_TIMEOUT,
    COMM_SUCCESS,
    GroupBulkRead,
    GroupSyncWrite,
    PacketHandler,
)

from joistbt.errors import JoistbtError
from joistbt_dynamixel import control_table as ct
from joistbt_dynamixel.clock import BackendClock, WallClock, wire_time
from joistbt_dynamixel.port import OpenPort, open_port

StatusHook = Callable[[int, int], None]
PORT_ERRORS = (OSError, termios.error)  # pyserial's SerialException is an OSError
_T = TypeVar("_T")
FLUSH_S = 0.003  # s to let a late reply arrive (and be dropped) before a retry
MIN_SDK = (4, 0, 5)  # earlier releases did not clear the input buffer after a timeout
SDK_TIMEOUT_S = 0.034  # how long the SDK waits for a status packet (2 x 16 ms + 2 ms)


def check_sdk_version() -> None:
    """Refuse a dynamixel_sdk older than 4.0.5 (stale bytes after a timeout poison replies)."""
    try:
        text = version("dynamixel-sdk")
    except PackageNotFoundError:
        return  # a source checkout of the SDK: nothing to compare
    parts = tuple(int(p) for p in re.findall(r"\d+", text)[:3])
    if parts < MIN_SDK:
        raise JoistbtError(f"dynamixel_sdk {text} is too old: 4.0.5 or newer clears the input "
                           "buffer after a timeout (pip install -U dynamixel-sdk)")


def id_ranges(ids: Iterable[int]) -> str:
    """``1-6, 8-18`` for a set of servo IDs."""
    out: list[str] = []
    for sid in sorted(set(ids)):
        if out and out[-1].split("-")[-1] == str(sid - 1):
            out[-1] = f"{out[-1].split('-')[0]}-{sid}"
        else:
            out.append(str(sid))
    return ", ".join(out)


class BusLost(JoistbtError):
    """The port failed under a transaction: nothing more can be sent to the servos."""

    exit_code = 1

    def __init__(self, port: str, doing: str, error: BaseException,
                 last_heard: Mapping[int, float], now: float) -> None:
        self.port = port
        self.last_heard = dict(last_heard)
        cause = (f"{type(error).__name__}: {error}" if not str(error).startswith("[Errno")
                 else str(error))
        heard = heard_summary(last_heard, now)
        self.detail = f"port {port} failed while {doing} ({cause}); {heard}"
        super().__init__(f"bus fault: {self.detail}")


def heard_summary(last_heard: Mapping[int, float], now: float) -> str:
    """Which servos answered last and how long before ``now``: 'servos last heard: 1-18,
    0.01-0.04 s before', with servos silent for over 0.5 s named apart."""
    if not last_heard:
        return "no servo had answered yet"
    recent = {sid: now - t for sid, t in last_heard.items() if now - t <= 0.5}
    text = ""
    if recent:
        ages = sorted(recent.values())
        span = (f"{ages[0]:.2f} s" if ages[-1] - ages[0] < 0.005
                else f"{ages[0]:.2f}-{ages[-1]:.2f} s")
        text = f"servos last heard: {id_ranges(recent)}, {span} before"
    stale = {sid: now - t for sid, t in last_heard.items() if sid not in recent}
    if stale:
        text += ("; " if text else "servos last heard: ") + ", ".join(
            f"{sid} {age:.2f} s before" for sid, age in sorted(stale.items()))
    return text


def _guarded(doing: str) -> Callable[[Callable[..., _T]], Callable[..., _T]]:
    """Turn a port error under the wrapped call into BusLost (``doing`` says what, with
    ``{0}`` for the servo ID argument), and refuse every call once the bus is lost."""
    def wrap(method: Callable[..., _T]) -> Callable[..., _T]:
        @functools.wraps(method)
        def guarded(self: DynamixelBus, *args: Any, **kwargs: Any) -> _T:
            if self.lost is not None:
                raise self.lost
            try:
                return method(self, *args, **kwargs)
            except PORT_ERRORS as exc:
                what = doing.format(*args) if "{0}" in doing else doing
                self.lost = BusLost(self.port_name, what, exc, self.last_heard,
                                    self.clock.now())
                raise self.lost from None
        return guarded
    return wrap


@dataclass(frozen=True)
class Reply:
    """The outcome of one transaction after retries: data, error byte, and what went wrong."""

    servo_id: int
    data: bytes | None
    error: int = 0
    failure: str = ""  # "", "timeout" or "corrupt"
    attempts: int = 1

    @property
    def ok(self) -> bool:
        return self.data is not None

    def word(self, offset: int = 0) -> int:
        assert self.data is not None
        return self.data[offset] | (self.data[offset + 1] << 8)


@dataclass
class BusStats:
    transactions: int = 0
    retries: int = 0
    timeouts: int = 0
    corrupt: int = 0
    sync_writes: int = 0
    per_servo_retries: dict[int, int] = field(default_factory=dict)


class DynamixelBus:
    """One Protocol 1.0 bus; all I/O is serialised by a lock (the watchdog shares it)."""

    def __init__(self, port: str, baud: int = ct.DEFAULT_BAUD, retries: int = 2,
                 on_status: StatusHook | None = None, clock: BackendClock | None = None
                 ) -> None:
        self.port_name = port
        self.clock = clock or WallClock()
        self.baud = baud
        self.retries = retries
        self.on_status = on_status
        self.packet = PacketHandler(ct.PROTOCOL_VERSION)
        self.stats = BusStats()
        self.lock = threading.RLock()
        self._port: OpenPort | None = None
        self._sync: dict[tuple[int, int], GroupSyncWrite] = {}
        self.last_heard: dict[int, float] = {}  # servo ID: clock time of its last status
        self.lost: BusLost | None = None
        self.bytes_sent = 0  # every byte written to the port, for a co-simulation's barrier
        self.bytes_received = 0
        # a wall-clock wait for each status packet instead of the SDK's 34 ms: only for a
        # lock-stepped co-simulation, whose wire time is modelled (``spend``), not waited
        self.wire_timeout_s: float | None = None

    # --- life cycle ---
    def open(self) -> None:
        check_sdk_version()
        self._port = open_port(self.port_name, self.baud)
        self.lost = None
        self._count_bytes(self._port.handler)
        if self.wire_timeout_s is not None:
            handler, millis = self._port.handler, self.wire_timeout_s * 1000.0
            handler.setPacketTimeout = lambda _length: handler.setPacketTimeoutMillis(millis)

    def _count_bytes(self, handler: Any) -> None:
        write, read = handler.writePort, handler.readPort

        def counted_write(packet: Any) -> int:
            n = write(packet)
            self.bytes_sent += n if isinstance(n, int) else len(packet)
            return n

        def counted_read(length: int) -> Any:
            data = read(length)
            self.bytes_received += len(data)
            return data

        handler.writePort, handler.readPort = counted_write, counted_read

    def close(self) -> None:
        if self._port is not None:
            with self.lock:
                self._port.close()
            self._port = None

    @property
    def is_open(self) -> bool:
        return self._port is not None

    @property
    def handler(self):  # the SDK's PortHandler
        if self._port is None:
            raise RuntimeError("bus is not open")
        return self._port.handler

    # --- transactions ---
    def _transact(self, servo_id: int, call: Callable[[], tuple[bytes | None, int, int]],
                  length: int | None = None) -> Reply:
        """Run ``call`` (returning data, comm result, error byte) with retries.

        The SDK matches a status packet to its instruction by ID alone, so a reply that
        comes late after a timeout would be taken for the next one's: before a retry the
        input is given ``FLUSH_S`` to arrive and is dropped, and a reply whose data is
        not ``length`` bytes long counts as corrupt.
        """
        failure = ""
        attempts = 0
        with self.lock:
            for attempt in range(self.retries + 1):
                attempts = attempt + 1
                if attempt:
                    self._flush()
                self.stats.transactions += 1
                sent, received = self.bytes_sent, self.bytes_received
                try:
                    data, result, error = call()
                except IndexError:  # the SDK indexes a reply too short for its request
                    data, result, error = None, COMM_RX_CORRUPT, 0
                self._spend(sent, received, waited=result == COMM_RX_TIMEOUT)
                if (result == COMM_SUCCESS and length is not None and not error
                        and len(data or b"") != length):
                    result = COMM_RX_CORRUPT
                if result == COMM_SUCCESS:
                    self.last_heard[servo_id] = self.clock.now()
                    if self.on_status is not None:
                        self.on_status(servo_id, error)
                    if error & ct.ERROR_CHECKSUM:  # the servo saw our packet corrupted
                        failure = "corrupt"
                        self._count_retry(servo_id, attempt)
                        continue
                    return Reply(servo_id, bytes(data or b""), error, "", attempts)
                if result == COMM_RX_TIMEOUT:
                    failure = "timeout"
                    self.stats.timeouts += 1
                elif result == COMM_RX_CORRUPT:
                    failure = "corrupt"
                    self.stats.corrupt += 1
                else:
                    failure = self.packet.getTxRxResult(result) or f"result {result}"
                self._count_retry(servo_id, attempt)
        return Reply(servo_id, None, 0, failure, attempts)

    def _spend(self, sent: int, received: int, waited: bool = False) -> None:
        """Tell the clock how long the exchange since (``sent``, ``received``) bytes held
        the wire; a timed-out one also waited out the SDK's timeout."""
        rx = self.bytes_received - received
        self.clock.spend(wire_time(self.bytes_sent - sent, rx, 1 if rx else 0, self.baud)
                         + (SDK_TIMEOUT_S if waited else 0.0))

    def _flush(self) -> None:
        time.sleep(FLUSH_S)  # on the wire's time: a late reply arrives in wall time
        self.clock.spend(FLUSH_S)
        self.handler.is_using = False
        self.handler.clearPort()

    def _count_retry(self, servo_id: int, attempt: int) -> None:
        if attempt < self.retries:
            self.stats.retries += 1
            self.stats.per_servo_retries[servo_id] = (
                self.stats.per_servo_retries.get(servo_id, 0) + 1)

    @_guarded("pinging servo {0}")
    def ping(self, servo_id: int) -> Reply:
        """PING, then the model number (the SDK reads address 0 after the ping)."""
        def call() -> tuple[bytes | None, int, int]:
            model, result, error = self.packet.ping(self.handler, servo_id)
            return model.to_bytes(2, "little"), result, error
        return self._transact(servo_id, call)

    @_guarded("reading servo {0}")
    def read(self, servo_id: int, address: int, length: int) -> Reply:
        def call() -> tuple[bytes | None, int, int]:
            data, result, error = self.packet.readTxRx(self.handler, servo_id, address, length)
            return bytes(data), result, error
        return self._transact(servo_id, call, length)

    @_guarded("writing servo {0}")
    def write(self, servo_id: int, address: int, data: bytes) -> Reply:
        def call() -> tuple[bytes | None, int, int]:
            result, error = self.packet.writeTxRx(self.handler, servo_id, address, len(data),
                                                  list(data))
            return b"", result, error
        return self._transact(servo_id, call)

    def write_byte(self, servo_id: int, address: int, value: int) -> Reply:
        return self.write(servo_id, address, bytes([value & 0xFF]))

    def write_word(self, servo_id: int, address: int, value: int) -> Reply:
        return self.write(servo_id, address, int(value).to_bytes(2, "little"))

    @_guarded("sending a SYNC_WRITE to all servos")
    def sync_write(self, address: int, size: int, data: Mapping[int, bytes]) -> bool:
        """One SYNC_WRITE broadcast (no status packets come back); True when sent whole."""
        with self.lock:
            group = self._sync.get((address, size))
            if group is None:
                group = self._sync[(address, size)] = GroupSyncWrite(
                    self.handler, self.packet, address, size)
            group.clearParam()
            for sid, payload in data.items():
                group.addParam(sid, list(payload))
            self.stats.sync_writes += 1
            sent = self.bytes_sent
            ok = group.txPacket() == COMM_SUCCESS
            self._spend(sent, self.bytes_received)
            return ok

    @_guarded("probing BULK_READ")
    def probe_bulk_read(self, ids: list[int], address: int, length: int) -> bool:
        """Whether the servos answer a BULK_READ (MX firmware does; AX firmware stays silent).

        GroupBulkRead.txPacket of dynamixel_sdk 4.1 passes Protocol 2.0 arguments to the
        1.0 packet handler, so the packet is built with GroupBulkRead and sent with the
        handler's own ``bulkReadTx``.
        """
        group = GroupBulkRead(self.handler, self.packet)
        for sid in ids:
            group.addParam(sid, address, length)
        group.makeParam()
        with self.lock:
            result = self.packet.bulkReadTx(self.handler, group.param, len(ids) * 3)
            if result != COMM_SUCCESS:
                return False
            _, result, _ = self.packet.readRx(self.handler, ids[0], length)
            if result != COMM_SUCCESS:
                return False
            for sid in ids[1:]:  # drain the other answers so the next transaction is clean
                self.packet.readRx(self.handler, sid, length)
        return True

    @_guarded("clearing the input buffer")
    def drain(self, seconds: float = 0.005) -> None:
        """Wait briefly and drop anything left in the input buffer (after a probe)."""
        time.sleep(seconds)
        with self.lock:
            self.handler.clearPort()
