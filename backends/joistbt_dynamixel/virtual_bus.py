"""A virtual AX-18A bus on a pseudo-terminal, answering Protocol 1.0 like the firmware.

The unmodified dynamixel_sdk opens the pty's slave end as if it were a U2D2;
this side parses every instruction packet byte by byte (checksum included),
answers PING, READ, WRITE, REG_WRITE and ACTION with status packets, applies
SYNC_WRITE silently, stays silent on BULK_READ and SYNC_READ as AX firmware
does, and hears nothing when the port's baud rate is not the bus's.
Events go to a JSONL log (one object a line, flushed) so tests can time them.
The servos are ``VirtualServo`` (kinematic horns) unless others are given with a
``BusModel`` hook, as ``joistbt_dynamixel.cosim`` gives a physics simulation's joints.

Run it alone: ``python -m joistbt_dynamixel.virtual_bus`` or ``joistbt virtual-bus``.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import select
import signal
import sys
import termios
import threading
import time
import tty
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import IO, Any, Protocol

from joistbt_dynamixel import control_table as ct
from joistbt_dynamixel.virtual_servo import LATE_S, InjectedFault, VirtualServo

_BAUD_CONSTANTS = {getattr(termios, f"B{b}"): b for b in (
    9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 576000, 921600, 1000000,
    1152000, 2000000, 2500000, 3000000, 3500000, 4000000) if hasattr(termios, f"B{b}")}


PACKET_TIMEOUT_S = 0.005  # a packet whose bytes stop coming for this long is dropped


def checksum(body: bytes | Sequence[int]) -> int:
    """Protocol 1.0 checksum: the inverted low byte of the sum of ID .. last parameter."""
    return (~sum(body)) & 0xFF


def status_packet(servo_id: int, error: int, params: bytes = b"") -> bytes:
    body = bytes([servo_id, len(params) + 2, error]) + params
    return b"\xff\xff" + body + bytes([checksum(body)])


class BusModel(Protocol):
    """What drives the servos' state besides their own firmware (a physics simulation)."""

    def refresh(self, now: float) -> None:
        """Bring every servo's present state up to ``now`` (bus clock, s) before it answers."""

    def applied(self, now: float) -> None:
        """After each instruction packet: act on what it wrote (goals, torque)."""


class VirtualBus:
    """Servos with the given IDs behind a pty; ``start()`` returns the port path.

    ``servos`` (with ``model``) replaces the kinematic servos: their IDs are the bus's.
    """

    def __init__(self, servo_ids: Iterable[int] = range(1, 19), baud: int = ct.DEFAULT_BAUD,
                 faults: Sequence[InjectedFault] = (), log: IO[str] | None = None,
                 seed: int = 0, start_counts: dict[int, int] | None = None,
                 servos: Mapping[int, VirtualServo] | None = None,
                 model: BusModel | None = None,
                 clock: Callable[[], float] | None = None) -> None:
        rng = random.Random(seed)
        self.baud = baud
        self.model = model
        self.servos: dict[int, VirtualServo] = {}
        if servos is not None:
            self.servos = dict(servos)
            for sid, servo in self.servos.items():
                servo.faults.extend(f for f in faults if f.servo_id == sid)
        for sid in servo_ids if servos is None else ():
            counts = (start_counts or {}).get(sid, 512 + rng.randint(-40, 40))
            self.servos[sid] = VirtualServo(sid, position=float(counts),
                                            faults=[f for f in faults if f.servo_id == sid])
        self._log = log
        self._buf = bytearray()
        self._last_rx = 0.0
        self._t0 = time.monotonic()
        self._clock = clock  # the servos' time (a co-simulation's physics), else wall time
        self.bytes_handled = 0  # bytes read from the pty and acted on
        self.handled = threading.Condition()
        self.motion_start: float | None = None
        self._was_moving = False
        self._torque_on: list[int] = []  # servos with Torque Enable 1, as last logged
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.master = -1
        self.slave = -1
        self.port = ""
        self.stats = {"packets": 0, "status": 0, "dropped": 0}
        self.parent_pid: int | None = None  # stop when this process is gone
        self.close_after: float | None = None  # s after the first sync write: the port goes

    # --- life cycle ---
    def open(self) -> str:
        """Create the pty; the slave end stays open here so a client's close is no hang-up."""
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        attrs = termios.tcgetattr(self.slave)
        speed = next(k for k, v in _BAUD_CONSTANTS.items() if v == self.baud)
        attrs[4] = attrs[5] = speed
        termios.tcsetattr(self.slave, termios.TCSANOW, attrs)
        self.port = os.ttyname(self.slave)
        self._event("open", port=self.port, ids=sorted(self.servos), baud=self.baud)
        return self.port

    def start(self) -> str:
        """Open and serve in a background thread (handy for demos; tests use a process)."""
        port = self.open()
        self._thread = threading.Thread(target=self.serve, name="virtual-bus", daemon=True)
        self._thread.start()
        return port

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self._event("close", **self.stats)
        for fd in (self.master, self.slave):
            if fd >= 0:
                os.close(fd)
        self.master = self.slave = -1

    def now(self) -> float:
        return self._clock() if self._clock is not None else time.monotonic() - self._t0

    def wait_handled(self, count: int, timeout: float) -> bool:
        """Wait until ``count`` bytes in all have been read and acted on; False on timeout."""
        with self.handled:
            return self.handled.wait_for(lambda: self.bytes_handled >= count, timeout)

    def _handled(self, n: int) -> None:
        with self.handled:
            self.bytes_handled += n
            self.handled.notify_all()

    def _unplugged(self) -> bool:
        """True once ``close_after`` has passed: the bus then goes away, as an adapter
        pulled out of its USB port (``stop()`` closes both ends of the pty)."""
        if (self.close_after is None or self.motion_start is None
                or self.now() - self.motion_start < self.close_after):
            return False
        self._event("unplugged", after=self.close_after)
        return True

    def serve(self) -> None:
        """Answer packets until ``stop()`` (or until unplugged by ``close_after``)."""
        while not self._stop.is_set():
            if self._unplugged():
                break
            ready, _, _ = select.select([self.master], [], [], 0.05)
            if not ready:
                if self._buf:  # an incomplete packet times out, as the firmware's does
                    self._event("incomplete", bytes=list(self._buf))
                    self._buf.clear()
                self._watch_motion()
                if self.parent_pid is not None and os.getppid() != self.parent_pid:
                    break  # the test or benchmark that started us is gone
                continue
            try:
                chunk = os.read(self.master, 4096)
            except OSError:
                time.sleep(0.01)
                continue
            if not self._baud_matches():
                self.stats["dropped"] += len(chunk)
                self._event("garbage", bytes=len(chunk), reason="baud rate mismatch",
                            client_baud=self._client_baud())
                self._handled(len(chunk))
                continue
            now = time.monotonic()
            if self._buf and now - self._last_rx > PACKET_TIMEOUT_S:
                self._event("incomplete", bytes=list(self._buf))  # the firmware gave up on it
                self._buf.clear()
            self._last_rx = now
            self._buf.extend(chunk)
            self._parse()
            self._handled(len(chunk))

    # --- framing ---
    def _client_baud(self) -> int:
        return _BAUD_CONSTANTS.get(termios.tcgetattr(self.master)[5], 0)

    def _baud_matches(self) -> bool:
        return self._client_baud() == self.baud

    def _parse(self) -> None:
        buf = self._buf
        while True:
            start = buf.find(b"\xff\xff")
            if start < 0:
                del buf[:max(0, len(buf) - 1)]
                return
            del buf[:start]
            while len(buf) > 2 and buf[2] == 0xFF:  # extra 0xFF before the ID
                del buf[0]
            if len(buf) < 4:
                return
            length = buf[3]
            total = length + 4
            if length < 2:
                del buf[:2]
                continue
            if len(buf) < total:
                return
            packet = bytes(buf[:total])
            del buf[:total]
            self._handle(packet)

    # --- instructions ---
    def _handle(self, packet: bytes) -> None:
        now = self.now()
        self.stats["packets"] += 1
        sid, inst, params = packet[2], packet[4], packet[5:-1]
        good = checksum(packet[2:-1]) == packet[-1]
        self._event("rx", id=sid, inst=inst, params=list(params), ok=good)
        self._update(now)
        try:
            if sid == ct.BROADCAST_ID:
                if good:
                    self._broadcast(inst, params, now)
                return
            servo = self.servos.get(sid)
            if servo is None or servo.active("silent", now, self.motion_start):
                return
            if not good:
                self._reply(servo, servo.error_bits() | ct.ERROR_CHECKSUM, b"", now)
                return
            error, data = self._unicast(servo, inst, params)
            if error is not None:
                self._reply(servo, error, data, now)
        finally:
            if self.model is not None:
                self.model.applied(now)
            self._watch_motion()
            self._watch_torque()

    def _update(self, now: float) -> None:
        if self.model is not None:
            self.model.refresh(now)
        for servo in self.servos.values():
            servo.update(now, self.motion_start)

    def _broadcast(self, inst: int, params: bytes, now: float) -> None:
        if inst == ct.INST_SYNC_WRITE and len(params) >= 2:
            address, size = params[0], params[1]
            if self.motion_start is None:
                self.motion_start = now
                self._event("motion_clock")
            block = params[2:]
            for i in range(0, len(block) - size, size + 1):
                servo = self.servos.get(block[i])
                if servo is not None and not servo.active("silent", now, self.motion_start):
                    servo.write(address, block[i + 1:i + 1 + size])
        elif inst == ct.INST_ACTION:
            for servo in self.servos.values():
                servo.action()
        elif inst == ct.INST_WRITE and params:
            for servo in self.servos.values():
                servo.write(params[0], params[1:])
        elif inst in (ct.INST_BULK_READ, ct.INST_SYNC_READ):
            self._event("silent", inst=inst, reason="AX firmware has no bulk/sync read")

    def _unicast(self, servo: VirtualServo, inst: int, params: bytes) -> tuple[int | None, bytes]:
        if inst == ct.INST_PING:
            return servo.error_bits(), b""
        if inst == ct.INST_READ and len(params) == 2:
            return servo.read(params[0], params[1])
        if inst == ct.INST_WRITE and params:
            return servo.write(params[0], params[1:]), b""
        if inst == ct.INST_REG_WRITE and params:
            return servo.reg_write(params[0], params[1:]), b""
        if inst == ct.INST_ACTION:
            return servo.action(), b""
        if inst in (ct.INST_BULK_READ, ct.INST_SYNC_READ):
            return None, b""
        return servo.error_bits() | ct.ERROR_INSTRUCTION, b""

    def _reply(self, servo: VirtualServo, error: int, data: bytes, now: float) -> None:
        level = servo.get(ct.STATUS_RETURN_LEVEL)
        if level == 0:
            return
        packet = status_packet(servo.servo_id, error, data)
        corrupt = servo.active("corrupt", now, self.motion_start)
        if corrupt is not None:
            corrupt.used += 1
            packet = packet[:-1] + bytes([packet[-1] ^ 0x5A])
        delay = servo.get(ct.RETURN_DELAY_TIME) * 2e-6
        late = servo.active("late", now, self.motion_start)
        if late is not None:  # the host has given up on it by the time it comes
            late.used += 1
            if self._clock is not None:
                return  # on a modelled clock the host's wait is not wall time: it never comes
            delay = LATE_S
        if delay:
            time.sleep(delay)
        os.write(self.master, packet)
        self.stats["status"] += 1
        self._event("tx", id=servo.servo_id, error=error, params=list(data),
                    corrupt=corrupt is not None, late=late is not None)

    def _watch_motion(self) -> None:
        now = self.now()
        self._update(now)
        moving = any(s.moving for s in self.servos.values())
        if moving != self._was_moving:
            self._was_moving = moving
            # "still" carries the exact moment the last horn came to rest (``at``)
            at = (max(s.settled_at for s in self.servos.values()) if not moving else now)
            self._event("motion" if moving else "still", at=round(at, 6),
                        positions={s.servo_id: round(s.position, 1)
                                   for s in self.servos.values()})

    def _watch_torque(self) -> None:
        """A ``torque`` event whenever the set of servos with Torque Enable 1 changes: what
        the servos hold, as their registers say (``on``: their IDs)."""
        on = sorted(s.servo_id for s in self.servos.values() if s.get(ct.TORQUE_ENABLE))
        if on != self._torque_on:
            self._torque_on = on
            self._event("torque", on=on)

    def _event(self, ev: str, **fields: Any) -> None:
        if self._log is None:
            return
        self._log.write(json.dumps({"t": round(self.now(), 6), "ev": ev, **fields}) + "\n")
        self._log.flush()


def parse_ids(text: str) -> list[int]:
    """``1-18`` or ``1,2,5-7`` as a list of IDs."""
    ids: list[int] = []
    for part in text.split(","):
        lo, sep, hi = part.partition("-")
        if (not (lo.strip().isdigit() and (not sep or hi.strip().isdigit()))
                or max(int(lo), int(hi) if sep else 0) > 253):
            raise ValueError(f"IDs '{text}': expected IDs 0 to 253 and ranges of them, e.g. "
                             "1-18 or 1,2,5-7")
        ids.extend(range(int(lo), int(hi) + 1) if sep else [int(lo)])
    return ids


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--ids", default="1-18", help="servo IDs on the bus (default 1-18)")
    parser.add_argument("--missing", default="", help="IDs to leave off the bus, e.g. 7,12")
    parser.add_argument("--baud", type=int, default=ct.DEFAULT_BAUD)
    parser.add_argument("--fault", action="append", default=[], metavar="KIND:ID[@S][xN]",
                        help="inject a fault: silent, overload, overheating, low_voltage, "
                             "corrupt, late; @S = seconds after the first sync write")
    parser.add_argument("--log", type=Path, help="JSONL event log")
    parser.add_argument("--seed", type=int, default=0, help="seed of the start positions")
    parser.add_argument("--start", default="", metavar="ID:COUNTS,...",
                        help="start positions in counts (default: 512 +- 40, seeded)")
    parser.add_argument("--model", action="append", default=[], metavar="ID:NUMBER",
                        help="give a servo another model number, e.g. 3:12 (an AX-12A)")
    parser.add_argument("--close-after", type=float, metavar="S",
                        help="close the port S seconds after the first sync write, as an "
                             "adapter unplugged mid-move (then exit)")
    parser.add_argument("--link", type=Path, help="also make this symlink to the pty")
    parser.add_argument("--nice", type=int, default=0, metavar="N",
                        help="scheduling niceness, e.g. -10 (root) so the servos answer in "
                             "time on a busy machine, as a servo's own MCU always does")
    parser.add_argument("--exit-with-parent", action="store_true",
                        help="stop when the process that started this one exits")


def run(args: argparse.Namespace) -> int:
    """Serve until SIGINT/SIGTERM; print the pty path first so a caller can read it."""
    faults = [InjectedFault.parse(f) for f in args.fault]
    if args.baud not in _BAUD_CONSTANTS.values():
        raise ValueError(f"--baud {args.baud}: expected one of "
                         f"{', '.join(str(b) for b in sorted(_BAUD_CONSTANTS.values()))}")
    missing = set(parse_ids(args.missing)) if args.missing else set()
    ids = [i for i in parse_ids(args.ids) if i not in missing]
    if not ids:
        raise ValueError(f"--ids {args.ids}: no servo left on the bus")
    log = args.log.open("w") if args.log else None
    start: dict[int, int] = {}
    for item in filter(None, args.start.split(",")):
        sid, sep, counts = item.partition(":")
        if not (sep and sid.isdigit() and counts.isdigit()) or int(counts) > 1023:
            raise ValueError(f"--start '{item}': expected ID:COUNTS with counts 0..1023")
        start[int(sid)] = int(counts)
    bus = VirtualBus(ids, baud=args.baud, faults=faults, log=log, seed=args.seed,
                     start_counts=start)
    for spec in args.model:
        sid, sep, number = spec.partition(":")
        if not (sep and sid.isdigit() and number.isdigit()) or int(sid) not in bus.servos:
            raise ValueError(f"--model '{spec}': expected ID:NUMBER for a servo on the bus")
        bus.servos[int(sid)].set_model(int(number))
    if args.exit_with_parent:
        bus.parent_pid = os.getppid()
    if args.close_after is not None:
        if not (args.close_after >= 0 and args.close_after < float("inf")):
            raise ValueError(f"--close-after: expected seconds >= 0, found {args.close_after}")
        bus.close_after = args.close_after
    if args.nice:
        try:
            os.setpriority(os.PRIO_PROCESS, 0, args.nice)
        except OSError:
            print(f"virtual-bus: cannot set niceness {args.nice}; going on", file=sys.stderr)
    port = bus.open()
    if args.link:
        args.link.unlink(missing_ok=True)
        args.link.symlink_to(port)
    print(port, flush=True)
    signal.signal(signal.SIGTERM, lambda *_: bus._stop.set())
    try:
        bus.serve()
    except KeyboardInterrupt:
        pass
    finally:
        bus.stop()
        if log:
            log.close()
        if args.link:
            args.link.unlink(missing_ok=True)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m joistbt_dynamixel.virtual_bus",
                                     description=__doc__.splitlines()[0])
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run(args)
    except ValueError as exc:
        print(f"virtual-bus: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
