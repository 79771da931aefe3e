"""PyBullet simulator backend for joistbt (entry point ``pybullet``)."""
