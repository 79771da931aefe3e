"""The AX-18A control table (Protocol 1.0) and the status packet's error bits.

Addresses and sizes from the ROBOTIS AX-18A e-manual. The SDK's own Protocol 1.0
example uses X-series addresses; these are the AX ones.
"""

from __future__ import annotations

from dataclasses import dataclass

PROTOCOL_VERSION = 1.0
DEFAULT_BAUD = 1_000_000
AX18A_MODEL_NUMBER = 18
BROADCAST_ID = 0xFE

# Instructions (Protocol 1.0).
INST_PING = 0x01
INST_READ = 0x02
INST_WRITE = 0x03
INST_REG_WRITE = 0x04
INST_ACTION = 0x05
INST_RESET = 0x06
INST_SYNC_READ = 0x82  # Protocol 2.0 only: AX firmware stays silent
INST_SYNC_WRITE = 0x83
INST_BULK_READ = 0x92  # MX firmware only: AX firmware stays silent


@dataclass(frozen=True)
class Register:
    """One control-table entry: address, size in bytes, and whether it lives in EEPROM."""

    name: str
    address: int
    size: int
    eeprom: bool = False
    writable: bool = True


MODEL_NUMBER = Register("model_number", 0, 2, eeprom=True, writable=False)
FIRMWARE_VERSION = Register("firmware_version", 2, 1, eeprom=True, writable=False)
ID = Register("id", 3, 1, eeprom=True)
BAUD_RATE = Register("baud_rate", 4, 1, eeprom=True)
RETURN_DELAY_TIME = Register("return_delay_time", 5, 1, eeprom=True)  # units of 2 us
CW_ANGLE_LIMIT = Register("cw_angle_limit", 6, 2, eeprom=True)
CCW_ANGLE_LIMIT = Register("ccw_angle_limit", 8, 2, eeprom=True)
TEMPERATURE_LIMIT = Register("temperature_limit", 11, 1, eeprom=True)
MIN_VOLTAGE_LIMIT = Register("min_voltage_limit", 12, 1, eeprom=True)  # units of 0.1 V
MAX_VOLTAGE_LIMIT = Register("max_voltage_limit", 13, 1, eeprom=True)
MAX_TORQUE = Register("max_torque", 14, 2, eeprom=True)
STATUS_RETURN_LEVEL = Register("status_return_level", 16, 1, eeprom=True)
ALARM_LED = Register("alarm_led", 17, 1, eeprom=True)
ALARM_SHUTDOWN = Register("alarm_shutdown", 18, 1, eeprom=True)
TORQUE_ENABLE = Register("torque_enable", 24, 1)
LED = Register("led", 25, 1)
CW_COMPLIANCE_MARGIN = Register("cw_compliance_margin", 26, 1)
CCW_COMPLIANCE_MARGIN = Register("ccw_compliance_margin", 27, 1)
CW_COMPLIANCE_SLOPE = Register("cw_compliance_slope", 28, 1)
CCW_COMPLIANCE_SLOPE = Register("ccw_compliance_slope", 29, 1)
GOAL_POSITION = Register("goal_position", 30, 2)
MOVING_SPEED = Register("moving_speed", 32, 2)  # 0 = no limit (maximum speed), never "stop"
TORQUE_LIMIT = Register("torque_limit", 34, 2)  # alarm shutdown sets it to 0
PRESENT_POSITION = Register("present_position", 36, 2, writable=False)
PRESENT_SPEED = Register("present_speed", 38, 2, writable=False)
PRESENT_LOAD = Register("present_load", 40, 2, writable=False)
PRESENT_VOLTAGE = Register("present_voltage", 42, 1, writable=False)  # units of 0.1 V
PRESENT_TEMPERATURE = Register("present_temperature", 43, 1, writable=False)  # deg C
REGISTERED = Register("registered", 44, 1, writable=False)
MOVING = Register("moving", 46, 1, writable=False)
LOCK = Register("lock", 47, 1)
PUNCH = Register("punch", 48, 2)

REGISTERS: tuple[Register, ...] = (
    MODEL_NUMBER, FIRMWARE_VERSION, ID, BAUD_RATE, RETURN_DELAY_TIME, CW_ANGLE_LIMIT,
    CCW_ANGLE_LIMIT, TEMPERATURE_LIMIT, MIN_VOLTAGE_LIMIT, MAX_VOLTAGE_LIMIT, MAX_TORQUE,
    STATUS_RETURN_LEVEL, ALARM_LED, ALARM_SHUTDOWN, TORQUE_ENABLE, LED, CW_COMPLIANCE_MARGIN,
    CCW_COMPLIANCE_MARGIN, CW_COMPLIANCE_SLOPE, CCW_COMPLIANCE_SLOPE, GOAL_POSITION,
    MOVING_SPEED, TORQUE_LIMIT, PRESENT_POSITION, PRESENT_SPEED, PRESENT_LOAD, PRESENT_VOLTAGE,
    PRESENT_TEMPERATURE, REGISTERED, MOVING, LOCK, PUNCH,
)
TABLE_SIZE = 50  # addresses 0..49

# Block reads and writes the backend uses.
GOAL_BLOCK = (GOAL_POSITION.address, 4)  # goal position + moving speed, one sync write per tick
STATE_BLOCK = (PRESENT_POSITION.address, 6)  # present position, speed, load in one read
HEALTH_BLOCK = (PRESENT_VOLTAGE.address, 2)  # voltage and temperature, read slowly

# Status packet error byte (Protocol 1.0), lowest bit first.
ERROR_BITS: tuple[tuple[int, str], ...] = (
    (0x01, "input_voltage"),
    (0x02, "angle_limit"),
    (0x04, "overheating"),
    (0x08, "range"),
    (0x10, "checksum"),
    (0x20, "overload"),
    (0x40, "instruction"),
)
ERROR_INPUT_VOLTAGE = 0x01
ERROR_ANGLE_LIMIT = 0x02
ERROR_OVERHEATING = 0x04
ERROR_RANGE = 0x08
ERROR_CHECKSUM = 0x10
ERROR_OVERLOAD = 0x20
ERROR_INSTRUCTION = 0x40
# Errors that the servo's alarm shutdown answers by dropping Torque Limit to 0 (default 36).
DEFAULT_ALARM_SHUTDOWN = ERROR_OVERHEATING | ERROR_OVERLOAD


def decode_error(error: int) -> list[str]:
    """The names of the error bits set in a status packet's error byte."""
    return [name for bit, name in ERROR_BITS if error & bit]


def decode_speed(raw: int) -> int:
    """Present Speed / Present Load as a signed value: bit 10 is the direction (CW negative)."""
    magnitude = raw & 0x3FF
    return -magnitude if raw & 0x400 else magnitude


def encode_speed(value: int) -> int:
    """The inverse of ``decode_speed``: signed magnitude 0..1023 with bit 10 for CW."""
    magnitude = min(abs(int(value)), 1023)
    return magnitude | (0x400 if value < 0 else 0)
