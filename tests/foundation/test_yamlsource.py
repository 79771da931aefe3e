"""Located YAML: positions, and refusals of what PyYAML would accept silently."""

import time

import pytest

from joistbt.errors import SourceError
from joistbt.yamlsource import YMap, YSeq, parse


def problems(text) -> list[str]:
    with pytest.raises(SourceError) as info:
        parse(text, "m.yaml")
    return [str(p) for p in info.value.problems]


def test_values_carry_their_line_and_column():
    tree = parse("a: 1\nb:\n  - x\n  - {c: 2.5}\n", "m.yaml")
    assert isinstance(tree, YMap)
    assert (tree.keys["b"].line, tree.keys["b"].col) == (2, 1)
    seq = tree.get("b")
    assert isinstance(seq, YSeq)
    assert (seq.items[1].mark.line, seq.items[1].mark.col) == (4, 5)
    assert tree.plain() == {"a": 1, "b": ["x", {"c": 2.5}]}


def test_duplicate_key_is_refused_with_both_lines():
    assert problems("a: 1\nb: 2\na: 3\n") == [
        "m.yaml:3:1: duplicate key 'a' (first given at line 1); remove one of them"]


def test_python_tags_are_refused():
    (msg,) = problems("a: !!python/object/apply:os.system ['echo hi']\n")
    assert msg.startswith("m.yaml:1:4: expected a plain value, found the tag")


def test_syntax_error_is_located():
    (msg,) = problems("a: [1, 2\nb: 3\n")
    assert msg.startswith("m.yaml:2:2: YAML syntax error")


def test_empty_binary_and_multi_document_files_are_refused():
    assert problems("") == ["m.yaml:1:1: expected a mapping, found an empty file"]
    assert problems(b"\x00\x01\x02") == ["m.yaml:1:1: expected YAML text, found binary data "
                                         "(a NUL byte)"]
    (msg,) = problems("a: 1\n---\nb: 2\n")
    assert "expected one YAML document, found several" in msg


def test_alias_bomb_is_refused_quickly():
    bomb = "a: &a [x, x, x, x, x, x, x, x, x]\n"
    for i in range(1, 9):
        prev = chr(ord("a") + i - 1)
        cur = chr(ord("a") + i)
        bomb += f"{cur}: &{cur} [*{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}]\n"
    start = time.perf_counter()
    (msg,) = problems(bomb)
    assert time.perf_counter() - start < 2.0
    assert "expected at most 20000 values, found more (an alias bomb" in msg
