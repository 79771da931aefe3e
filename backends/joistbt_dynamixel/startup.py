"""Start-up on an open port: ping all, model check, return delay 0, compliance, torque ramp.

Nothing moves: the torque comes on with every goal at the servo's present position, its
Torque Limit ramped up from 0, so no leg jumps. Standing up is a move like any other,
planned by locomotion and played by the runtime (``joistbt.runtime.shutdown.opened``).
"""

from __future__ import annotations

from collections.abc import Callable

from joistbt.backend import BackendFault, Fault
from joistbt_dynamixel import control_table as ct
from joistbt_dynamixel.bus import Reply
from joistbt_dynamixel.port import latency_timer_warning
from joistbt_dynamixel.servo_io import ServoIO

RAMP_SPEED = 0.2  # rad/s: the Moving Speed of the goals the torque comes on with
RAMP_STEPS = 10  # Torque Limit steps from 0 to 1023


def start_up(io: ServoIO, port: str, note: Callable[[str], None],
             torque_ramp_s: float) -> bool:
    """Check the port's latency timer, find all 18 servos and bring them to holding where
    they are, torque on; raises BackendFault naming every missing, wrong or faulty servo.

    Returns whether the servos answer BULK_READ (AX firmware does not)."""
    port_warning = latency_timer_warning(port)
    if port_warning:
        note(port_warning)
    check_servos(io)
    bus, ids = io.bus, io.servos.ids
    bulk_read = bus.probe_bulk_read(ids, *ct.STATE_BLOCK)
    if not bulk_read:
        bus.drain()
    for sid in ids:
        delay = io.faults.checked(bus.read(sid, ct.RETURN_DELAY_TIME.address, 1))
        if delay.data and delay.data[0] != 0:  # EEPROM: write only when it differs
            startup_write(io, sid, ct.RETURN_DELAY_TIME.address, b"\x00",
                          "Return Delay Time 0 (address 5)")
    write_compliance(io)
    for sid in ids:
        io.read_state(sid)
        io.read_health(sid)
    raise_faults(io)
    ramp_torque(io, torque_ramp_s)
    return bulk_read


def check_servos(io: ServoIO) -> None:
    """Ping every servo of the robot file: each must answer and be an AX-18A."""
    missing: list[Fault] = []
    for ch in io.servos.channels:
        reply = io.bus.ping(ch.id)
        if not reply.ok:
            missing.append(Fault(io.now(), "missing", ch.id, ch.joint,
                                 f"no answer to ping: {reply.failure}"))
        elif reply.word() != ct.AX18A_MODEL_NUMBER:
            missing.append(Fault(io.now(), "wrong_model", ch.id, ch.joint,
                                 f"model number {reply.word()}, expected "
                                 f"{ct.AX18A_MODEL_NUMBER} ({io.servos.spec.model})"))
    if missing:
        raise BackendFault(missing)
    if io.faults:
        raise BackendFault(io.faults.copy())


def write_compliance(io: ServoIO) -> None:
    """Compliance margin and slope (CW and CCW alike) and punch from the robot file on
    every servo, so the servo's P-controller is the one the simulator models
    (``ServoModel.compliance_torque``). RAM registers: the firmware resets them to the
    factory values at power-up, so they are written at every start-up."""
    s = io.servos.spec
    margin, slope, punch = s.compliance_margin, s.compliance_slope, s.punch
    block = bytes([margin, margin, slope, slope])  # addresses 26-29, one write
    for sid in io.servos.ids:
        startup_write(io, sid, ct.CW_COMPLIANCE_MARGIN.address, block,
                      f"compliance margin {margin}, slope {slope} (addresses 26-29)")
        startup_write(io, sid, ct.PUNCH.address, punch.to_bytes(2, "little"),
                      f"punch {punch} (address 48)")


def startup_write(io: ServoIO, sid: int, address: int, data: bytes, what: str) -> Reply:
    """One checked WRITE: no valid status packet, or an error bit in it (a value out
    of the servo's range, say), is a fault of that servo saying what was written."""
    with io.faults.writing(what):
        return io.faults.checked(io.bus.write(sid, address, data))


def ramp_torque(io: ServoIO, seconds: float = 0.5, steps: int = RAMP_STEPS) -> None:
    """Goal = present, Torque Limit 0, torque on, then Torque Limit up to 1023 over
    ``seconds``."""
    bus, ids = io.bus, io.servos.ids
    slow = io.servos.spec.speed_to_units(RAMP_SPEED)
    goals = {}
    for sid in ids:
        counts = io.readings[sid].counts
        io.goals.goal_counts[sid] = counts
        goals[sid] = counts.to_bytes(2, "little") + slow.to_bytes(2, "little")
    bus.sync_write(ct.TORQUE_LIMIT.address, 2, {i: b"\x00\x00" for i in ids})
    bus.sync_write(*ct.GOAL_BLOCK, goals)
    for sid in ids:
        io.goals.remember(sid, io.now(), io.goals.goal_counts[sid], slow)
    bus.sync_write(ct.TORQUE_ENABLE.address, 1, {i: b"\x01" for i in ids})
    io.torque_on = True
    for k in range(1, steps + 1):
        limit = round(1023 * k / steps)
        bus.sync_write(ct.TORQUE_LIMIT.address, 2,
                       {i: limit.to_bytes(2, "little") for i in ids})
        io.clock.sleep(seconds / steps)
    for sid in ids:
        io.read_state(sid)
    raise_faults(io)


def raise_faults(io: ServoIO) -> None:
    """A fault so far stops start-up: halt, and raise it."""
    if io.faults:
        io.halt()
        raise BackendFault(io.faults.copy())
