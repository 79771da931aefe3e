"""``joistbt convert IN OUT``: a mission between YAML and BehaviorTree.CPP v4 XML.

The format of each side comes from its suffix (``.yaml``/``.yml`` or ``.xml``). The
file is loaded and checked completely first, so only a valid mission is written; YAML
is written in the normal form (includes inlined), XML as ``joistbt dump --format
btcpp-xml`` writes it. Converting back gives the same tree.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from joistbt.commands._missionargs import (
    add_set_argument,
    allowed_includes,
    overrides,
    refuse_inputs,
    write_output,
)
from joistbt.errors import JoistbtError
from joistbt.mission import check_file
from joistbt.mission.shipped import mission_file

_FORMATS = {".yaml": "yaml", ".yml": "yaml", ".xml": "btcpp-xml"}


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("convert", help="convert a mission between YAML and "
                            "BehaviorTree.CPP XML (by the files' suffixes)")
    parser.add_argument("source", metavar="IN", help="a mission or library, .yaml or .xml, "
                        "or a shipped mission's name")
    parser.add_argument("target", metavar="OUT", help="the file to write, .yaml or .xml "
                        "(- for stdout, as --to says)")
    parser.add_argument("--to", choices=("yaml", "xml"), help="the output format when OUT "
                        "is - (stdout)")
    add_set_argument(parser)
    parser.set_defaults(func=run)


def output_format(target: str, to: str | None) -> str:
    if target == "-":
        if to is None:
            raise JoistbtError("OUT is -: give --to yaml or --to xml")
        return "yaml" if to == "yaml" else "btcpp-xml"
    fmt = _FORMATS.get(Path(target).suffix.lower())
    if fmt is None:
        raise JoistbtError(f"{target}: expected a .yaml, .yml or .xml file to write")
    return fmt


def run(args: argparse.Namespace) -> int:
    from joistbt.mission.btcpp import mission_xml
    from joistbt.mission.normal import mission_yaml

    fmt = output_format(args.target, args.to)
    source = mission_file(args.source)
    if source.suffix.lower() not in _FORMATS:
        raise JoistbtError(f"{args.source}: expected a .yaml, .yml or .xml mission")
    mission = check_file(source, overrides(args), allow_include=allowed_includes(args))
    refuse_inputs(args.target, [mission.path, *mission.files], "OUT")
    if fmt == "yaml":
        text = mission_yaml(mission, f"# {mission.name}: converted by `joistbt convert` from "
                            f"{source.name} (includes inlined)")
    else:
        text = mission_xml(mission)
    write_output(text, None if args.target == "-" else args.target, "OUT")
    return 0
