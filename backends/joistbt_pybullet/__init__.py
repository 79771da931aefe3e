"""PyBullet simulator backend for joistbt (entry point ``pybullet``)."""

from joistbt_pybullet.backend import PyBulletBackend

__all__ = ["PyBulletBackend"]
