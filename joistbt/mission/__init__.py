"""joistbt.mission: mission files (validated YAML) -> py_trees trees, schema and dumps."""

from joistbt.mission.loader import Mission, check_file, load_mission, parse_override

__all__ = ["Mission", "check_file", "load_mission", "parse_override"]
