"""Dynamixel AX-18A hardware backend for joistbt (entry point ``dynamixel``).

``DynamixelBackend`` drives 18 AX-18A servos over Protocol 1.0 through the real
dynamixel_sdk; ``virtual_bus`` is a firmware-like AX-18A bus on a pty for tests.
"""

from joistbt_dynamixel.backend import DynamixelBackend

__all__ = ["DynamixelBackend"]
