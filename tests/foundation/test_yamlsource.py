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


def test_nesting_is_bounded_while_parsing_without_recursion():
    from joistbt.yamlsource import MAX_DEPTH, parse_all

    for text in ("a: " + "[" * 5000 + "]" * 5000, "- " * 3000 + "x",
                 "".join("  " * i + "k:\n" for i in range(1000)) + "  " * 1000 + "v\n"):
        start = time.perf_counter()
        result = parse_all(text, "d.yaml")
        assert time.perf_counter() - start < 2.0
        (problem,) = result.problems
        assert result.root is None
        assert str(problem).startswith("d.yaml:")
        assert problem.message == f"expected at most {MAX_DEPTH} levels of nesting, found deeper"
    assert parse("a: " + "[" * 150 + "]" * 150, "ok.yaml").plain()["a"] is not None


def test_the_rest_of_the_file_is_read_after_a_syntax_error():
    from joistbt.yamlsource import parse_all

    result = parse_all("a: [1, 2\nb: 3\nc:\n - x\n - y\n   bad: 1\nd: 4\n", "m.yaml")
    assert [str(p) for p in result.problems] == [
        "m.yaml:2:2: YAML syntax error: expected ',' or ']', but got ':' (in the flow sequence "
        "opened at line 1, column 4)",
        "m.yaml:6:7: YAML syntax error: mapping values are not allowed here"]
    assert result.recovered and result.root.plain() == {"b": 3, "c": ["x", "y"], "d": 4}


def test_merge_keys_and_refused_values_are_left_out():
    from joistbt.yamlsource import is_damaged, parse_all

    tree = parse("base: &b {x: 1, y: 2}\nuse: {<<: *b, y: 3}\n", "m.yaml")
    assert tree.plain()["use"] == {"x": 1, "y": 3}
    result = parse_all("a: 1\nb: !!python/name:os.system x\nc: 3\n", "m.yaml")
    assert result.root.plain() == {"a": 1, "c": 3}
    assert is_damaged(result.root)


def test_only_regular_files_are_read_and_never_more_than_the_limit(tmp_path):
    import os

    from joistbt.yamlsource import read_source

    fifo = tmp_path / "p.yaml"
    os.mkfifo(fifo)
    for path, kind in ((fifo, "a named pipe (FIFO)"), ("/dev/zero", "a character device"),
                       (tmp_path, "a directory")):
        with pytest.raises(SourceError) as info:
            read_source(path)
        assert str(info.value) == f"{path}:1:1: expected a regular file, found {kind}"
    big = tmp_path / "big.yaml"
    big.write_bytes(b"#" * 2000)
    with pytest.raises(SourceError, match="expected a file under 1000 bytes, found 2000 bytes"):
        read_source(big, max_bytes=1000)
