"""Dynamixel AX-18A hardware backend for joistbt (entry point ``dynamixel``).

``DynamixelBackend`` drives 18 AX-18A servos over Protocol 1.0 through the real
dynamixel_sdk; ``virtual_bus`` is a firmware-like AX-18A bus on a pty for tests.
The backend is imported on first use, so the virtual bus starts without numpy.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from joistbt_dynamixel.backend import DynamixelBackend

__all__ = ["DynamixelBackend"]


def __getattr__(name: str) -> Any:
    if name == "DynamixelBackend":
        from joistbt_dynamixel.backend import DynamixelBackend
        return DynamixelBackend
    raise AttributeError(f"module 'joistbt_dynamixel' has no attribute {name!r}")
