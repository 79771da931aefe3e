"""joistbt.perception."""
