"""Hostile mission files and arguments: refused before the work, located, quickly, never a crash.

Each case asserts the exit code of ``joistbt validate`` (or the located message of the
loader), that the message names the file or the argument, that no traceback escapes,
and that it is settled within a bound far below a second's work.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from joistbt.cli import main
from joistbt.errors import SourceError
from joistbt.mission import check_file, load_mission
from joistbt.mission.limits import MAX_SUBTREE_NESTING, MAX_TREE_NODES
from joistbt.yamlsource import MAX_DEPTH

TREES = Path(__file__).resolve().parents[2] / "joistbt" / "missions"


def deep_block(depth: int) -> str:
    lines, indent = ["tree:"], "  "
    for _ in range(depth):
        lines += [f"{indent}inverter:", f"{indent}  child:"]
        indent += "    "
    return "\n".join([*lines, f"{indent}IsSet"]) + "\n"


def deep_flow(depth: int) -> str:
    return "tree: " + "{inverter: {child: " * depth + "IsSet" + "}}" * depth + "\n"


def run_validate(capsys, *argv: str) -> tuple[int, list[str], str]:
    start = time.perf_counter()
    code = main(["validate", *argv])
    elapsed = time.perf_counter() - start
    captured = capsys.readouterr()
    assert "Traceback" not in captured.out + captured.err
    assert elapsed < 5.0, elapsed
    return code, captured.out.splitlines(), captured.err


@pytest.mark.parametrize("text", [deep_block(164), deep_flow(164), deep_flow(3000),
                                  "tree: " + "[" * 3000 + "]" * 3000 + "\n",
                                  "- " * 500 + "x\n"],
                         ids=["block-164", "flow-164", "flow-3000", "lists-3000", "dashes-500"])
def test_deep_nesting_is_refused_while_parsing(files, text):
    start = time.perf_counter()
    msgs = files.problems("deep.yaml", text)
    assert time.perf_counter() - start < 2.0
    assert len(msgs) == 1 and msgs[0].startswith("deep.yaml:")
    assert f"expected at most {MAX_DEPTH} levels of nesting, found deeper" in msgs[0]


def test_nesting_within_the_parser_limit_meets_the_tree_depth_limit(files):
    (msg,) = files.problems("deep.yaml", deep_flow(70))
    assert msg.startswith("deep.yaml:1:")
    assert "expected a tree at most 64 levels deep, found deeper nesting" in msg


def test_a_long_subtree_chain_is_refused_at_validate(files):
    chain = ["subtrees:", *(f"  s{i}: {{subtree: s{i + 1}}}" for i in range(900)),
             "  s900: IsSet", "tree: {subtree: s0}"]
    start = time.perf_counter()
    msgs = files.problems("chain.yaml", "\n".join(chain) + "\n")
    assert time.perf_counter() - start < 3.0
    assert len(msgs) == 1
    assert f"expected subtree calls nested at most {MAX_SUBTREE_NESTING} deep, found " \
           f"{MAX_SUBTREE_NESTING + 1}" in msgs[0]


def test_a_subtree_doubling_at_each_level_is_refused_before_expansion(files):
    lines = ["subtrees:"]
    lines += [f"  d{i}: {{sequence: {{memory: true, children: [{{subtree: d{i + 1}}}, "
              f"{{subtree: d{i + 1}}}]}}}}" for i in range(24)]
    lines += ["  d24: IsSet", "tree: {subtree: d0}"]
    text = "\n".join(lines) + "\n"
    assert len(text) < 2000  # 2**24 leaves if it were built
    start = time.perf_counter()
    msgs = files.problems("bomb.yaml", text)
    assert time.perf_counter() - start < 2.0
    assert msgs == [f"bomb.yaml:14:3: at subtrees/d12: expected a tree of at most "
                    f"{MAX_TREE_NODES} nodes with its subtrees expanded, found more (each use "
                    "of a subtree builds its own copy)"]


def test_a_fifo_a_device_and_a_directory_are_refused_without_reading(tmp_path, capsys):
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    code, out, _ = run_validate(capsys, str(fifo), "/dev/zero", str(tmp_path / "nothing.yaml"))
    assert code == 2
    assert out == [f"{fifo}:1:1: expected a regular file, found a named pipe (FIFO)",
                   "/dev/zero:1:1: expected a regular file, found a character device",
                   f"{tmp_path}/nothing.yaml:1:1: cannot read the file: No such file or "
                   "directory"]
    sub = tmp_path / "lib"
    sub.mkdir()
    (sub / "x.yaml").symlink_to("/dev/zero")
    (tmp_path / "m.yaml").write_text("include: [lib/x.yaml]\ntree: UpdatePerception\n")
    with pytest.raises(SourceError) as info:
        check_file(tmp_path / "m.yaml")
    assert str(info.value) == f"{tmp_path}/m.yaml:1:11: include refused: /dev/zero is not a " \
                              "mission file (.yaml, .yml or .xml)"


def test_includes_stay_inside_the_missions_folder_and_the_library(tmp_path, capsys,
                                                                     monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "m" / "lib").mkdir(parents=True)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "parts.yaml").write_text("subtrees:\n  far: UpdatePerception\n")
    (tmp_path / "m" / "lib" / "near.yaml").write_text("subtrees:\n  near: UpdatePerception\n")
    (tmp_path / "m" / "lib" / "pw.yaml").symlink_to("/etc/passwd")
    up = "../" * 40  # past the root, wherever the test's folder is
    (tmp_path / "m" / "mission.yaml").write_text(
        f"include:\n  - /etc/shadow\n  - {up}etc/passwd\n  - ../other/parts.yaml\n"
        f"  - lib/pw.yaml\n  - lib/near.yaml\n  - {TREES / 'lib' / 'climb.yaml'}\n"
        "tree: {sequence: {memory: true, children: [{subtree: near}, {subtree: climb_over}]}}\n")
    code, out, _ = run_validate(capsys, "m/mission.yaml")
    assert code == 2
    assert out == [
        "m/mission.yaml:2:5: include refused: /etc/shadow is not a mission file (.yaml, .yml "
        "or .xml)",
        "m/mission.yaml:3:5: include refused: /etc/passwd is not a mission file (.yaml, .yml "
        "or .xml)",
        "m/mission.yaml:4:5: include refused: other/parts.yaml is outside the mission's "
        "folder (m) and the mission library; `--allow-include DIR` allows another folder",
        "m/mission.yaml:5:5: include refused: /etc/passwd is not a mission file (.yaml, .yml "
        "or .xml)",
    ]
    assert not any("root" in line for line in out)  # nothing of /etc/passwd is quoted
    (tmp_path / "m" / "ok.yaml").write_text(
        "include: [../other/parts.yaml, lib/near.yaml]\n"
        "tree: {sequence: {memory: true, children: [{subtree: near}, {subtree: far}]}}\n")
    assert run_validate(capsys, "m/ok.yaml")[0] == 2
    code, out, _ = run_validate(capsys, "m/ok.yaml", "--allow-include", "other")
    assert (code, out) == (0, ["m/ok.yaml: ok (mission 'ok')"])
    code, _, err = run_validate(capsys, "m/ok.yaml", "--allow-include", "nowhere")
    assert code == 2
    assert err == "joistbt validate: error: --allow-include nowhere: expected a folder, found " \
                  "nothing\n"


def test_every_parameter_is_checked_short_or_long(files):
    msgs = files.problems("p.yaml", """
        parameters:
          crop_forward: .nan
          min_line_height: .inf
          x: .nan
          y: {type: number, default: 1.0, minimum: .nan}
          z: 1.0e+400
          big: 99999999999
        tree: IsSet
    """)
    assert msgs == [
        "p.yaml:2:17: parameter 'crop_forward': default: expected a finite number, found nan",
        "p.yaml:3:20: parameter 'min_line_height': default: expected a finite number, found "
        "inf",
        "p.yaml:4:6: parameter 'x': default: expected a finite number, found nan",
        "p.yaml:5:44: parameter 'y': expected a finite number for 'minimum', found the number "
        "nan",
        "p.yaml:6:6: parameter 'z': default: expected a finite number, found inf",
        "p.yaml:7:8: parameter 'big': default: expected an integer within +-2147483647 "
        "(BehaviorTree.CPP's int), found 99999999999",
    ]


@pytest.mark.parametrize("value, why", [
    ("far", "expected number, found the string 'far'"),
    ("-2.0", "expected a value >= 0.1, found -2.0"),
    ("1.0e+6", "expected a value <= 9.0, found 1000000.0"),
])
def test_parameters_the_run_reads_are_checked_in_the_file_and_by_set(files, value, why):
    rule = "is read by `joistbt run` (the joist detector's crop window ahead, m)"
    assert files.problems("c.yaml", f"parameters:\n  crop_forward: {value}\ntree: IsSet\n") == [
        f"c.yaml:2:3: parameter 'crop_forward' {rule}: {why}"]
    files.write("d.yaml", "parameters:\n  crop_forward: 1.0\ntree: IsSet\n")
    (msg,) = files.problems("d.yaml", crop_forward=value)
    assert msg.startswith(f"d.yaml:2:3: parameter 'crop_forward' set by --set crop_forward="
                          f"{value}: ")
    assert msg.endswith(why)


def test_set_refuses_non_finite_numbers(files):
    files.write("m.yaml", "parameters:\n  d: 0.5\ntree: {Near: {limit_m: $d}}\n")
    assert files.problems("m.yaml", d=".nan") == [
        "m.yaml:2:3: parameter 'd' set by --set d=.nan: expected a finite number, found nan"]
    assert files.problems("m.yaml", d="-.inf") == [
        "m.yaml:2:3: parameter 'd' set by --set d=-.inf: expected a finite number, found -inf"]


def test_a_short_redeclaration_keeps_the_librarys_range(files):
    files.write("lib.yaml", """
        parameters:
          tol: {type: number, default: 2.0, minimum: 0.0, maximum: 45.0, doc: how square}
        subtrees:
          probe: {Near: {limit_m: 0.1}}
    """)
    files.write("m.yaml", "include: [lib.yaml]\nparameters:\n  tol: 3\ntree: {subtree: probe}\n")
    mission = files.load("m.yaml")
    decl = mission.declarations["tol"]
    assert (decl.type, decl.default, decl.minimum, decl.maximum, decl.doc) == \
        ("number", 3.0, 0.0, 45.0, "how square")
    assert files.problems("m.yaml", tol="60") == [
        "m.yaml:3:3: parameter 'tol' set by --set tol=60: expected a value <= 45.0, found 60"]
    files.write("w.yaml", "include: [lib.yaml]\nparameters:\n  tol: {type: number, default: 3.0, "
                "maximum: 90}\ntree: {subtree: probe}\n")
    (msg,) = files.problems("w.yaml")
    assert msg.startswith("w.yaml:3:3: parameter 'tol' re-declares the included number "
                          "parameter at ")
    assert msg.endswith(": expected a maximum within the included range (45.0), found 90.0")


def test_the_real_missions_still_load_quickly():
    start = time.perf_counter()
    for path in (TREES / "cross_joist.yaml", TREES / "traverse_attic.yaml"):
        load_mission(path).build()
    assert time.perf_counter() - start < 3.0


def test_the_run_reads_its_parameters_with_the_same_ranges():
    from joistbt.mission.runparams import RUN_PARAMETERS
    from joistbt.runtime.session import DETECTOR_PARAMETERS

    assert set(DETECTOR_PARAMETERS) == set(RUN_PARAMETERS)
    for name, (_, low, high) in DETECTOR_PARAMETERS.items():
        assert (RUN_PARAMETERS[name].minimum, RUN_PARAMETERS[name].maximum) == (low, high)
