"""Bounds on what a mission expands to, checked before anything is built.

Subtrees expand in place, so a short file can describe a huge tree (a chain of
subtrees each using the next twice doubles at every level) or one too deep to tick.
Both are measured on the subtree definitions, without expanding anything, and refused
with the subtree where the limit is first crossed. Nothing here recurses, so a chain
of thousands of subtrees is measured as quickly as a short one.
"""

from __future__ import annotations

from joistbt.errors import Problem
from joistbt.mission.spec import Node, SubtreeDef, SubtreeNode, children_of

MAX_TREE_NODES = 10_000  # nodes of the expanded tree
MAX_TREE_DEPTH = 128  # levels of the expanded tree (BehaviorTree.CPP stops at 256)
MAX_SUBTREE_NESTING = 32  # subtree calls inside subtree calls


def _levels(root: Node | None) -> list[tuple[Node, int]]:
    """Every node of one definition with its level (the root is level 1)."""
    out: list[tuple[Node, int]] = []
    todo = [(root, 1)] if root is not None else []
    while todo:
        node, level = todo.pop()
        out.append((node, level))
        todo.extend((child, level + 1) for child in children_of(node))
    return out


def check_recursion(subtrees: dict[str, SubtreeDef]) -> list[Problem]:
    """Subtrees that use themselves, directly or through others, each with the loop named."""
    uses = {name: [n for n, _ in _levels(d.root) if isinstance(n, SubtreeNode)]
            for name, d in subtrees.items()}
    state: dict[str, int] = {}  # 1 on the current path, 2 done
    problems: list[Problem] = []
    for start in subtrees:
        if state.get(start):
            continue
        path = [start]
        state[start] = 1
        stack = [iter(uses[start])]
        while stack:
            ref = next(stack[-1], None)
            if ref is None:
                state[path.pop()] = 2
                stack.pop()
                continue
            if ref.ref not in uses:
                continue
            if state.get(ref.ref) == 1:
                chain = " -> ".join([*path[path.index(ref.ref):], ref.ref])
                problems.append(Problem(ref.mark, f"at {ref.path}: subtree recursion "
                                        f"refused: {chain}"))
            elif not state.get(ref.ref):
                state[ref.ref] = 1
                path.append(ref.ref)
                stack.append(iter(uses[ref.ref]))
    return problems


def _order(subtrees: dict[str, SubtreeDef]) -> list[str]:
    """Subtree names with every callee before its callers (no recursion: checked before)."""
    deps = {name: {n.ref for n, _ in _levels(d.root) if isinstance(n, SubtreeNode)
                   and n.ref in subtrees} for name, d in subtrees.items()}
    order: list[str] = []
    done: set[str] = set()
    for start in subtrees:
        stack = [(start, iter(sorted(deps[start])))]
        while stack:
            name, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                stack.pop()
                if name not in done:
                    done.add(name)
                    order.append(name)
            elif nxt not in done:
                stack.append((nxt, iter(sorted(deps[nxt]))))
    return order


def check_expansion(tree: Node | None, subtrees: dict[str, SubtreeDef]) -> list[Problem]:
    """The expanded size, depth and subtree nesting of every definition and the tree."""
    size: dict[str, int] = {}
    depth: dict[str, int] = {}
    nesting: dict[str, int] = {}
    cap = MAX_TREE_NODES + 1

    def measure(root: Node | None) -> tuple[int, int, int]:
        total, deepest, nest = 0, 0, 0
        for node, level in _levels(root):
            total += 1
            deepest = max(deepest, level)
            if isinstance(node, SubtreeNode) and node.ref in size:
                total += size[node.ref]
                deepest = max(deepest, level + depth[node.ref])
                nest = max(nest, 1 + nesting[node.ref])
        return min(total, cap), deepest, nest

    problems: list[Problem] = []
    over = False
    for name in _order(subtrees):
        size[name], depth[name], nesting[name] = measure(subtrees[name].root)
        if over:
            continue
        why = _too_big(size[name], depth[name], nesting[name])
        if why:
            problems.append(Problem(subtrees[name].mark, f"at subtrees/{name}: {why}"))
            over = True
    if tree is not None and not over:
        why = _too_big(*measure(tree))
        if why:
            problems.append(Problem(tree.mark, f"at tree: {why}"))
    return problems


def _too_big(size: int, depth: int, nesting: int) -> str | None:
    if nesting > MAX_SUBTREE_NESTING:
        return f"expected subtree calls nested at most {MAX_SUBTREE_NESTING} deep, found " \
               f"{nesting}"
    if size > MAX_TREE_NODES:
        return f"expected a tree of at most {MAX_TREE_NODES} nodes with its subtrees " \
               "expanded, found more (each use of a subtree builds its own copy)"
    if depth > MAX_TREE_DEPTH:
        return f"expected a tree at most {MAX_TREE_DEPTH} levels deep with its subtrees " \
               f"expanded, found {depth}"
    return None
