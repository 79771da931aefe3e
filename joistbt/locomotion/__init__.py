"""joistbt.locomotion."""
