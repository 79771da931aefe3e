"""The package import graph of ``joistbt``: no cycle between its subpackages and top-level
modules, and every import points down the declared layers (docs/design.md section 1); and
the backend plug-ins (``backends/``) import no part of joistbt that plans, estimates,
decides or runs."""

from __future__ import annotations

import ast
import functools
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "joistbt"
BACKENDS = PACKAGE.parent / "backends"

# Lowest first. A unit (a subpackage or a top-level module) may import units of lower
# layers; units of one layer may import each other as long as no cycle forms.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("joistbt", "arguments", "errors", "pose", "sensors", "signals", "yamlsource",
     "yamlreader"),
    ("perception",),
    ("backend",),
    ("locomotion", "servo"),
    ("estimation",),
    ("world_layout", "world_check", "world", "world_text"),
    ("recording",),
    ("record",),
    ("behaviours",),
    ("mission",),
    ("runtime",),
    ("session", "experiments"),
    ("benchmarks",),
    ("commands",),
    ("cli", "__main__"),
)
LAYER = {unit: n for n, units in enumerate(LAYERS) for unit in units}

# What a backend (``backends/joistbt_*``) may import of joistbt: the protocol, the data it
# delivers, the servo model and world files. Backends only drive hardware or physics: the
# stand-up, the sit-down and every other move are planned by locomotion and played by the
# runtime, so of locomotion only the robot file's description is theirs...
BACKEND_UNITS = {"joistbt", "arguments", "errors", "pose", "sensors", "signals", "yamlsource",
                 "yamlreader", "perception", "backend", "servo", "world", "world_layout"}
BACKEND_MODULES = {"joistbt.locomotion.geometry"}
# ...and the stand pose the simulator spawns its robot in.
SPAWN_POSE = {"joistbt_pybullet": {"joistbt.locomotion.stance"}}


def _unit(module: str) -> str | None:
    """The unit a dotted ``joistbt...`` module belongs to (None outside joistbt)."""
    parts = module.split(".")
    if parts[0] != "joistbt":
        return None
    return parts[1] if len(parts) > 1 else "joistbt"


def _module_of(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """Every ``joistbt`` module ``path`` imports, lazily inside functions too."""
    module = _module_of(path)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join([*base, node.module] if node.module else base)
            else:
                target = node.module or ""
            out.add(target)
            for alias in node.names:  # ``from joistbt import signals`` imports a module
                candidate = PACKAGE.parent / Path(*f"{target}.{alias.name}".split("."))
                if candidate.with_suffix(".py").exists() or candidate.is_dir():
                    out.add(f"{target}.{alias.name}")
    return {m for m in out if m.split(".")[0] == "joistbt"}


@functools.cache
def unit_graph() -> dict[str, dict[str, set[str]]]:
    """unit -> imported unit -> the modules that import it (for the failure message)."""
    graph: dict[str, dict[str, set[str]]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        source = _unit(_module_of(path))
        assert source is not None
        graph.setdefault(source, {})
        for target in _imports(path):
            unit = _unit(target)
            if unit is not None and unit != source and target != "joistbt":
                graph[source].setdefault(unit, set()).add(_module_of(path))
    return graph


def _cycles(graph: dict[str, dict[str, set[str]]]) -> list[list[str]]:
    """Every strongly connected group of more than one unit (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    groups: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, {}):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                groups.append(sorted(group))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return groups


def test_every_unit_has_a_layer() -> None:
    missing = sorted(set(unit_graph()) - set(LAYER))
    assert missing == [], f"declare the layer of {missing} in LAYERS"


def test_no_cycle_between_units() -> None:
    assert _cycles(unit_graph()) == []


def test_every_import_points_down() -> None:
    upward = [f"{', '.join(sorted(by))} ({source}, layer {LAYER[source]}) imports {target} "
              f"(layer {LAYER[target]})"
              for source, targets in unit_graph().items() for target, by in targets.items()
              if LAYER.get(target, -1) > LAYER.get(source, -1)]
    assert upward == []


def test_the_checks_see_a_cycle_and_the_real_arrows() -> None:
    assert _cycles({"a": {"b": set()}, "b": {"a": set()}}) == [["a", "b"]]
    graph = unit_graph()
    assert "behaviours" in graph["mission"] and "mission" in graph["runtime"]
    assert "signals" in graph["runtime"]  # ``from joistbt import signals`` counts


def backend_imports() -> dict[str, dict[str, set[str]]]:
    """backend plug-in -> joistbt module imported -> the plug-in's files that import it."""
    out: dict[str, dict[str, set[str]]] = {}
    for plugin in sorted(BACKENDS.glob("joistbt_*")):
        found = out.setdefault(plugin.name, {})
        for path in sorted(plugin.rglob("*.py")):
            for target in _imports(path):
                found.setdefault(target, set()).add(path.relative_to(BACKENDS).as_posix())
    return out


def test_backends_import_nothing_that_plans_estimates_or_runs() -> None:
    wrong = [f"{', '.join(sorted(by))} imports {target}"
             for plugin, imports in backend_imports().items()
             for target, by in imports.items()
             if _unit(target) not in BACKEND_UNITS
             and target not in BACKEND_MODULES | SPAWN_POSE.get(plugin, set())]
    assert wrong == []


def test_the_backend_check_sees_the_plug_ins_and_their_real_arrows() -> None:
    imports = backend_imports()
    assert {"joistbt_dynamixel", "joistbt_pybullet"} <= set(imports)
    assert "joistbt.backend" in imports["joistbt_dynamixel"]
    assert "joistbt.locomotion.geometry" in imports["joistbt_dynamixel"]
