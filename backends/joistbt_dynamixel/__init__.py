"""Dynamixel AX-18A hardware backend for joistbt (entry point ``dynamixel``)."""
