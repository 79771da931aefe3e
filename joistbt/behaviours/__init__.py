"""joistbt.behaviours."""
