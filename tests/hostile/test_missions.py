"""Hostile mission files through the CLI: every value of a mission, one at a time, made NaN,
infinite, huge, a word, a list, a tag; every parameter given a bad default or a bad
`--set`; then hand-written files (deep nesting, subtree bombs, includes that reach out,
special files, encodings, sizes past the limits). Each is refused by `validate` (and all
but the costliest hand-written ones by `run` too) with exit 2, one line naming the file,
no traceback, nothing written, within 10 s."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import pytest
from hostile_harness import MISSION, assert_refused, run_cli

from joistbt.mission.limits import MAX_SUBTREE_NESTING, MAX_TREE_NODES
from joistbt.yamlsource import MAX_DEPTH, MAX_FILE_BYTES, MAX_NODES

# (what the message names, YAML line): one value a line, so each case knows its line.
BASE = [
    ("", "name: hostile"),
    ("", "parameters:"),
    ("approach", '  approach: {type: number, default: 0.55, minimum: 0.0, maximum: 5.0, '
                 'doc: "m"}'),
    ("turns", '  turns: {type: integer, default: 3, minimum: 1, maximum: 20, doc: "turns"}'),
    ("side", '  side: {type: string, default: left, choices: [left, right], doc: "side"}'),
    ("short_number", "  short_number: 0.25"),
    ("short_integer", "  short_integer: 4"),
    ("", "variables:"),
    ("", "  phase: {type: string, default: start}"),
    ("", "tree:"),
    ("", "  sequence:"),
    ("", "    memory: true"),
    ("", "    children:"),
    ("", "      - UpdatePerception"),
    ("", "      - WalkStraight:"),
    ("WalkStraight.distance_m", "          distance_m: 1.0"),
    ("WalkStraight.stride_m", "          stride_m: 0.1"),
    ("WalkStraight.perception_timeout_s", "          perception_timeout_s: 4.0"),
    ("", "      - JoistWithin:"),
    ("", "          distance_m: $approach"),
    ("JoistWithin.corridor_m", "          corridor_m: 0.0"),
    ("", "      - AlignYaw:"),
    ("AlignYaw.tolerance_deg", "          tolerance_deg: 3.0"),
    ("", "          max_turns: $turns"),
    ("", "      - TurnToHeading:"),
    ("TurnToHeading.heading_deg", "          heading_deg: 0.0"),
    ("TurnToHeading.max_turns", "          max_turns: 3"),
    ("", "      - Sidestep:"),
    ("", "          distance_m: $short_number"),
    ("", "          direction: $side"),
    ("", "      - retry:"),
    ("retry.attempts", "          attempts: 3"),
    ("retry.backoff", "          backoff_msec: 500"),
    ("", "          child: ClimbFront"),
    ("", "      - repeat:"),
    ("", "          count: $short_integer"),
    ("", "          child: ClimbMiddle"),
    ("", "      - timeout:"),
    ("timeout.msec", "          msec: 2000"),
    ("", "          child: ClimbBack"),
    ("", "      - wait:"),
    ("wait.msec", "          msec: 100"),
    ("", "      - parallel:"),
    ("success_count", "          success_count: 1"),
    ("failure_count", "          failure_count: 1"),
    ("", "          children: [JoistDetected, PerceptionFresh]"),
    ("", "      - SetOutcome: {outcome: climbed}"),
]
VALUES = {".nan": "NaN", ".inf": "infinity", "-.inf": "minus infinity", "1.0e+300": "1e300",
          "-1.0e+300": "-1e300", "1" + "0" * 400: "a 401-digit integer",
          "9" * 5000: "a 5000-digit integer", "far": "a word", "true": "a boolean",
          "null": "null", "[1, 2]": "a list", "{a: 1}": "a mapping", "''": "empty",
          "!!python/object/apply:os.system [id]": "a tag", "*nowhere": "an unknown alias"}
UNBOUNDED = {"WalkStraight.perception_timeout_s"}  # [0, inf]: 1e300 s is finite and in range
LEAF_VALUES = [(i, label, v) for i, (label, _) in enumerate(BASE)
               if "." in label or label.endswith("_count")
               for v in VALUES if not (label in UNBOUNDED and v == "1.0e+300")]


def mission_text(lines: list[str]) -> str:
    return "\n".join(lines) + "\n"


def validate(tmp_path: Path, text: str, *args: str, name: str = "m.yaml"):
    (tmp_path / name).write_text(text)
    return run_cli(["validate", name, *args], tmp_path)


def test_the_base_mission_is_valid(tmp_path):
    o = validate(tmp_path, mission_text([t for _, t in BASE]))
    assert (o.code, o.out) == (0, "m.yaml: ok (mission 'hostile')\n"), o.out


@pytest.mark.parametrize(("index", "label", "value"), LEAF_VALUES,
                         ids=[f"{label}={VALUES[v]}" for _, label, v in LEAF_VALUES])
def test_every_value_of_a_node_is_checked(tmp_path, index, label, value):
    lines = [t for _, t in BASE]
    key, _, _ = lines[index].partition(":")
    lines[index] = f"{key}: {value}"
    o = validate(tmp_path, mission_text(lines))
    o.created = [c for c in o.created if c != "m.yaml"]
    line = assert_refused(o, 2, stream="out")
    assert line.startswith(f"m.yaml:{index + 1}:"), line
    assert label in line or "plain value" in line or "syntax error" in line, line
    assert "0" * 60 not in line and "9" * 60 not in line  # a huge number is not echoed


DEFAULTS = [".nan", ".inf", "1" + "0" * 400, "9" * 5000, "[1, 2]", "''"]
DECLARED = [(i, label, v) for i, (label, _) in enumerate(BASE) if label and "." not in label
            and not label.endswith("_count") for v in DEFAULTS]


@pytest.mark.parametrize(("index", "label", "value"), DECLARED,
                         ids=[f"{label}={v[:8]}" for _, label, v in DECLARED])
def test_every_parameter_default_is_checked(tmp_path, index, label, value):
    """A long-form default or a short-form value: refused at the declaration or at the use
    it cannot serve, naming the file."""
    lines = [t for _, t in BASE]
    head, sep, rest = lines[index].partition("default: ")
    if sep:
        lines[index] = head + sep + value + rest[rest.index(","):]
    else:
        key, _, _ = lines[index].partition(":")
        lines[index] = f"{key}: {value}"
    o = validate(tmp_path, mission_text(lines))
    o.created = [c for c in o.created if c != "m.yaml"]
    line = assert_refused(o, 2, "m.yaml:", stream="out")
    assert label in line or "plain value" in line, line


SET_VALUES = ["nan", "inf", "-inf", "1e300", "1e400", "1" + "0" * 400, "far", "true", "",
              "[1]", "{a: 1}", "!!python/name:os.system"]
SETS = [(name, v) for name in ("approach", "turns", "side", "short_number", "short_integer")
        for v in SET_VALUES if not (name == "side" and v == "far")]


@pytest.mark.parametrize(("name", "value"), SETS, ids=[f"{n}={v[:8]}" for n, v in SETS])
def test_set_is_checked_like_the_file(tmp_path, name, value):
    o = validate(tmp_path, mission_text([t for _, t in BASE]), "--set", f"{name}={value}")
    o.created = [c for c in o.created if c != "m.yaml"]
    line = assert_refused(o, 2, "m.yaml:", f"--set {name}=", stream="out")
    assert "0" * 60 not in line


def deep_block(depth: int) -> str:
    lines, indent = ["tree:"], "  "
    for _ in range(depth):
        lines += [f"{indent}inverter:", f"{indent}  child:"]
        indent += "    "
    return "\n".join([*lines, f"{indent}UpdatePerception"]) + "\n"


def flow(depth: int) -> str:
    return "tree: " + "{inverter: {child: " * depth + "UpdatePerception" + "}}" * depth + "\n"


def chain(n: int) -> str:
    return "\n".join(["subtrees:", *(f"  s{i}: {{subtree: s{i + 1}}}" for i in range(n)),
                      f"  s{n}: UpdatePerception", "tree: {subtree: s0}"]) + "\n"


def doubling(levels: int) -> str:
    lines = ["subtrees:"]
    lines += [f"  d{i}: {{sequence: {{memory: true, children: [{{subtree: d{i + 1}}}, "
              f"{{subtree: d{i + 1}}}]}}}}" for i in range(levels)]
    return "\n".join([*lines, f"  d{levels}: UpdatePerception", "tree: {subtree: d0}"]) + "\n"


def laughs(levels: int) -> str:
    rows = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    rows += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, levels)]
    return "\n".join(rows) + "\ntree: UpdatePerception\n"


TREE = "tree: UpdatePerception\n"
PASSWD_UP = "../" * 40 + "etc/passwd"

# name -> (files to write: {path: text or bytes}, what the one line must say)
FILES: dict[str, tuple[dict[str, str | bytes], list[str]]] = {
    "block nesting 164 deep": ({"m.yaml": deep_block(164)},
                               [f"at most {MAX_DEPTH} levels of nesting"]),
    "flow nesting 164 deep": ({"m.yaml": flow(164)}, [f"at most {MAX_DEPTH} levels"]),
    "flow nesting 3000 deep": ({"m.yaml": flow(3000)}, [f"at most {MAX_DEPTH} levels"]),
    "lists 3000 deep": ({"m.yaml": "tree: " + "[" * 3000 + "]" * 3000 + "\n"},
                        [f"at most {MAX_DEPTH} levels"]),
    "dashes 500 deep": ({"m.yaml": "- " * 500 + "x\n"}, [f"at most {MAX_DEPTH} levels"]),
    "tree 70 deep": ({"m.yaml": flow(70)}, ["a tree at most 64 levels deep"]),
    "subtree chain of 33": ({"m.yaml": chain(33)}, [f"nested at most {MAX_SUBTREE_NESTING}"]),
    "subtree chain of 400": ({"m.yaml": chain(400)}, ["subtree calls nested at most"]),
    "subtree chain of 900": ({"m.yaml": chain(900)}, ["subtree calls nested at most"]),
    "subtrees doubling 24 times": ({"m.yaml": doubling(24)},
                                   [f"at most {MAX_TREE_NODES} nodes", "subtrees/d12"]),
    "subtrees doubling 31 times": ({"m.yaml": doubling(31)}, [f"at most {MAX_TREE_NODES}"]),
    "10001 children": ({"m.yaml": "tree:\n  sequence:\n    memory: true\n    children:\n"
                        + "      - UpdatePerception\n" * 10_001}, ["at most 10000 nodes"]),
    "billion laughs": ({"m.yaml": laughs(9)}, [f"at most {MAX_NODES} values", "alias bomb"]),
    "alias nested past the limit": (
        {"m.yaml": "a: &a " + "[" * 150 + "x" + "]" * 150 + "\nb: " + "[" * 100 + "*a"
         + "]" * 100 + "\n" + TREE}, ["levels of nesting, found deeper through the alias"]),
    "20001 values": ({"m.yaml": "variables:\n" + "".join(f"  v{i}: {i}\n" for i in
                                                          range(20_001)) + TREE},
                     [f"at most {MAX_NODES} values"]),
    "over 1 MiB": ({"m.yaml": "# " + "x" * MAX_FILE_BYTES + "\n" + TREE},
                   [f"expected a file under {MAX_FILE_BYTES} bytes"]),
    "a python tag": ({"m.yaml": "tree: !!python/object/apply:os.system [id]\n"},
                     ["tags are not allowed"]),
    "a local tag": ({"m.yaml": "tree: !mine UpdatePerception\n"}, ["tags are not allowed"]),
    "NUL byte": ({"m.yaml": b"tree: Update\x00Perception\n"}, ["binary data (a NUL byte)"]),
    "UTF-16": ({"m.yaml": TREE.encode("utf-16")}, ["binary data"]),
    "Latin-1": ({"m.yaml": "name: caf\xe9\n".encode("latin-1") + TREE.encode()},
                ["expected UTF-8 text"]),
    "a control character": ({"m.yaml": "name: a\x07b\n" + TREE}, ["control character"]),
    "two documents": ({"m.yaml": TREE + "---\n" + TREE}, ["one YAML document"]),
    "a duplicate key": ({"m.yaml": TREE + TREE}, ["duplicate key 'tree'"]),
    "a syntax error": ({"m.yaml": "tree: {UpdatePerception\n"}, ["YAML syntax error"]),
    "an empty file": ({"m.yaml": ""}, ["found an empty file"]),
    "a list": ({"m.yaml": "- UpdatePerception\n"}, ["found a list"]),
    "a key that is a list": ({"m.yaml": "? [a, b]\n: 1\n" + TREE}, ["a plain key"]),
    "a null key": ({"m.yaml": "~: 1\n" + TREE}, ["expected a name as key"]),
    "an unknown alias": ({"m.yaml": "tree: *nowhere\n"}, ["undefined alias"]),
    "subtree recursion": ({"m.yaml": "subtrees:\n  a: {subtree: b}\n  b: {subtree: a}\n"
                           "tree: {subtree: a}\n"}, ["subtree recursion refused"]),
    "XML with a DOCTYPE": (
        {"m.xml": '<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/pass'
                  'wd">]>\n<root BTCPP_format="4"><BehaviorTree ID="M">&x;</BehaviorTree>'
                  "</root>\n"}, ["without a DOCTYPE"]),
    "XML 300 deep": ({"m.xml": '<root BTCPP_format="4"><BehaviorTree ID="M">' + "<Inverter>"
                      * 300 + "<UpdatePerception/>" + "</Inverter>" * 300
                      + "</BehaviorTree></root>\n"}, ["levels of XML nesting"]),
    "XML of 20001 elements": ({"m.xml": '<root BTCPP_format="4"><BehaviorTree ID="M">'
                               "<Sequence>" + "<UpdatePerception/>" * 20_001
                               + "</Sequence></BehaviorTree></root>\n"},
                              [f"at most {MAX_NODES} XML elements"]),
    "XML cut short": ({"m.xml": '<root BTCPP_format="4"><BehaviorTree ID="M">\n'},
                      ["XML syntax error"]),
    "include /etc/shadow": ({"m.yaml": "include: [/etc/shadow]\n" + TREE},
                            ["include refused: /etc/shadow is not a mission file"]),
    "include ../../etc/passwd": ({"m.yaml": f"include: [{PASSWD_UP}]\n" + TREE},
                                 ["include refused: /etc/passwd"]),
    "include outside the folder": ({"m.yaml": "include: [/etc/joistbt.yaml]\n" + TREE},
                                   ["is outside the mission's folder"]),
    "include cycle": ({"m.yaml": "include: [lib/a.yaml]\n" + TREE,
                       "lib/a.yaml": "include: [b.yaml]\nsubtrees:\n  a: UpdatePerception\n",
                       "lib/b.yaml": "include: [a.yaml]\nsubtrees:\n  b: UpdatePerception\n"},
                      ["include cycle refused: lib/a.yaml -> lib/b.yaml -> lib/a.yaml"]),
    "include itself": ({"m.yaml": "include: [m.yaml]\n" + TREE}, ["include cycle refused"]),
    "include a mission": ({"m.yaml": "include: [other.yaml]\n" + TREE, "other.yaml": TREE},
                          ["expected a library of subtrees to include"]),
    "include a missing file": ({"m.yaml": "include: [lib/nope.yaml]\n" + TREE},
                               ["found no file lib/nope.yaml"]),
    "include over 1 MiB": ({"m.yaml": "include: [lib/big.yaml]\n" + TREE,
                            "lib/big.yaml": "# " + "x" * MAX_FILE_BYTES + "\n"},
                           ["lib/big.yaml:1:1: expected a file under"]),
    "include a number": ({"m.yaml": "include: [3]\n" + TREE}, ["found the number 3"]),
    "include a path of 6000 characters": ({"m.yaml": "include: [" + "a/" * 3000 + "x.yaml]\n"
                                           + TREE}, ["a string over 1024 characters"]),
}
# links and special files made beside the mission: name -> (make it, what the line says)
SPECIAL: dict[str, tuple[Callable[[Path], None], str, list[str]]] = {
    "include a link to /etc/passwd": (
        lambda d: (d / "lib").mkdir() or (d / "lib" / "pw.yaml").symlink_to("/etc/passwd"),
        "include: [lib/pw.yaml]\n" + TREE, ["include refused: /etc/passwd is not a mission"]),
    "include a link to /dev/zero": (
        lambda d: (d / "lib").mkdir() or (d / "lib" / "z.yaml").symlink_to("/dev/zero"),
        "include: [lib/z.yaml]\n" + TREE, ["include refused: /dev/zero is not a mission"]),
    "include a FIFO": (lambda d: (d / "lib").mkdir() or os.mkfifo(d / "lib" / "p.yaml"),
                       "include: [lib/p.yaml]\n" + TREE,
                       ["lib/p.yaml:1:1: expected a regular file, found a named pipe"]),
    "include a folder": (lambda d: (d / "lib.yaml").mkdir(), "include: [lib.yaml]\n" + TREE,
                         ["lib.yaml:1:1: expected a regular file, found a directory"]),
}
# the mission argument itself: name -> (make it, the argument, what the line says)
ARGUMENT: dict[str, tuple[Callable[[Path], None], str, list[str]]] = {
    "a FIFO": (lambda d: os.mkfifo(d / "p.yaml"), "p.yaml", ["p.yaml:1:1: expected a regular "
                                                             "file, found a named pipe"]),
    "/dev/zero": (lambda d: None, "/dev/zero", ["/dev/zero:1:1: expected a regular file, found "
                                                "a character device"]),
    "/etc/shadow": (lambda d: None, "/etc/shadow", ["/etc/shadow:1:1: expected a mission file "
                                                    "(.yaml, .yml or .xml)"]),
    "a link to /etc/passwd": (lambda d: (d / "pw").symlink_to("/etc/passwd"), "pw",
                              ["pw:1:1: expected a mission file"]),
    "a link loop": (lambda d: (d / "loop.yaml").symlink_to("loop.yaml"), "loop.yaml",
                    ["loop.yaml:1:1: cannot read the file"]),
    "a dangling link": (lambda d: (d / "gone.yaml").symlink_to("nowhere.yaml"), "gone.yaml",
                        ["gone.yaml:1:1: cannot read the file: No such file or directory"]),
}


def _make(tmp_path: Path, files: dict[str, str | bytes]) -> None:
    for name, text in files.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(text, bytes):
            path.write_bytes(text)
        else:
            path.write_text(text)


def _refused(tmp_path: Path, command: str, target: str, says: list[str],
             files: tuple[str, ...] = ()) -> None:
    """``validate TARGET`` or ``run TARGET``: refused in one line located in TARGET or in
    one of ``files`` (an include's problem is reported in the include)."""
    made = set(os.listdir(tmp_path))  # what the case made before the command
    argv = ["validate", target] if command == "validate" else \
        ["run", target, "--result", "r.json", "--record", "rec"]
    o = run_cli(argv, tmp_path)
    o.created = [c for c in o.created if c.split("/")[0] not in made]
    line = assert_refused(o, 2, *says, stream="out" if command == "validate" else "err")
    located = any(line.startswith(f"{f}:") for f in (target, *files))
    assert located or line.startswith("joistbt run: error: "), line
    assert "root:" not in line and "daemon:" not in line  # nothing of a system file quoted


# the costly ones (PyYAML reading 20,000 values) through validate only: run loads the same
HEAVY = {"20001 values", "10001 children", "XML of 20001 elements", "subtree chain of 900"}
HAND = [(case, command) for case in FILES for command in ("validate", "run")
        if command == "validate" or case not in HEAVY]


@pytest.mark.parametrize(("case", "command"), HAND, ids=[f"{c}-{m}" for c, m in HAND])
def test_hand_written_files(tmp_path, case, command):
    files, says = FILES[case]
    _make(tmp_path, files)
    _refused(tmp_path, command, next(iter(files)), says, tuple(files))


@pytest.mark.parametrize("command", ["validate", "run"])
@pytest.mark.parametrize("case", list(SPECIAL))
def test_includes_of_links_and_special_files(tmp_path, case, command):
    make, text, says = SPECIAL[case]
    make(tmp_path)
    (tmp_path / "m.yaml").write_text(text)
    _refused(tmp_path, command, "m.yaml", says, ("lib/p.yaml", "lib.yaml"))


@pytest.mark.parametrize("command", ["validate", "run"])
@pytest.mark.parametrize("case", list(ARGUMENT))
def test_a_mission_argument_that_is_no_mission_file(tmp_path, case, command):
    make, target, says = ARGUMENT[case]
    make(tmp_path)
    if command == "run" and case in ("a FIFO", "/dev/zero"):  # refused before it is read
        says = [f"joistbt run: error: mission '{target}' is not a regular file"]
    if command == "run" and case in ("a link loop", "a dangling link"):
        says = [f"joistbt run: error: no mission file '{target}'"]
    _refused(tmp_path, command, target, says)


@pytest.mark.parametrize(("folder", "says"), [
    ("/", "expected a folder of missions (at most 1000 mission files in 1000 folders)"),
    ("/proc", "expected a folder of missions"),
    ("empty", "expected mission files (.yaml, .yml or .xml) in the folder, found none"),
])
def test_validate_refuses_a_folder_that_is_no_mission_folder(tmp_path, folder, says):
    if folder == "empty":
        (tmp_path / "empty").mkdir()
    o = run_cli(["validate", folder], tmp_path)
    o.created = []
    assert_refused(o, 2, f"{folder}: ", says, stream="out")


def test_a_mission_beside_the_hostile_ones_is_still_checked(tmp_path):
    """One bad argument does not stop the others: each file gets its own line."""
    (tmp_path / "walk.yaml").write_text(MISSION)
    o = run_cli(["validate", "/etc/shadow", "walk.yaml", "/dev/zero"], tmp_path)
    assert o.code == 2 and not o.err
    assert o.out.splitlines() == [
        "/etc/shadow:1:1: expected a mission file (.yaml, .yml or .xml); a file without one "
        "of these suffixes is not read",
        "walk.yaml: ok (mission 'hostile_walk')",
        "/dev/zero:1:1: expected a regular file, found a character device"]
