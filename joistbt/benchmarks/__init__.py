"""Benchmarks for ``joistbt bench NAME``: each module has ``NAME``, ``HELP``,
``add_arguments(parser)`` and ``run(args) -> int``, and prints numbers, never asserts."""
