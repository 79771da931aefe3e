"""PyBullet simulator backend for joistbt (entry point ``pybullet``)."""

from joistbt_pybullet.quiet import quiet_stdout

with quiet_stdout():
    import pybullet  # noqa: F401  (its import prints a build banner)

from joistbt_pybullet.backend import PyBulletBackend

__all__ = ["PyBulletBackend"]
