"""joistbt.mission."""
