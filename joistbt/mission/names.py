"""Which names a mission may use: the rules of joistbt and of BehaviorTree.CPP v4 together.

A name ``joistbt validate`` accepts must also load in BT.CPP, so the rules of BT.CPP's
XML parser (``validateModelName``, ``IsAllowedPortName``, the registered node names)
are applied at validate time, each with the rule in the message.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
PORT_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")

# The node types BehaviorTree.CPP 4.x registers itself (BehaviorTreeFactory's constructor):
# a <BehaviorTree ID> or <SubTree ID> must not use one of them.
BTCPP_BUILTIN_NODES = frozenset((
    "Fallback", "AsyncFallback", "Sequence", "AsyncSequence", "SequenceWithMemory",
    "SequenceStar", "Parallel", "ParallelAll", "ReactiveSequence", "ReactiveFallback",
    "IfThenElse", "WhileDoElse", "TryCatch", "Inverter", "RetryUntilSuccessful",
    "KeepRunningUntilFailure", "Repeat", "Timeout", "Delay",
    "RunOnce", "ForceSuccess", "ForceFailure", "AlwaysSuccess", "AlwaysFailure", "Script",
    "ScriptCondition", "SetBlackboard", "Sleep", "UnsetBlackboard", "SubTree",
    "Precondition", "Switch2", "Switch3", "Switch4", "Switch5", "Switch6", "LoopInt",
    "LoopBool", "LoopDouble", "LoopString", "WasEntryUpdated", "SkipUnlessUpdated",
    "WaitValueUpdate",
))
# Attribute names BT.CPP keeps for itself: never a port (so never a parameter).
BTCPP_RESERVED_ATTRIBUTES = frozenset((
    "name", "ID", "_autoremap", "_failureIf", "_successIf", "_skipIf", "_while",
    "_onSuccess", "_onFailure", "_onHalted", "_post",
))
# Keys a subtree call uses itself, so no subtree parameter may take them.
CALL_KEYS = ("id", "name")


def tree_name_problem(name: str, what: str, taken: frozenset[str] | set[str]) -> str | None:
    """Why ``name`` cannot name a mission or subtree (a BT.CPP <BehaviorTree ID>), or None."""
    if not IDENTIFIER.match(name):
        return f"expected {what} of letters, digits and '_' (not starting with a digit), " \
               f"found '{name}'"
    if name in ("Root", "root"):
        return f"expected {what} other than '{name}': BehaviorTree.CPP reserves 'Root' and " \
               "'root'"
    if name in BTCPP_BUILTIN_NODES:
        return f"expected {what} that is not a node type, found '{name}', which " \
               "BehaviorTree.CPP registers itself (a tree ID must not use the name of a " \
               "registered node)"
    if name in taken:
        return f"expected {what} that is not a node type, found '{name}', the name of a " \
               "registered behaviour (BehaviorTree.CPP refuses a tree ID that names a " \
               "registered node)"
    return None


def safe_tree_name(stem: str, taken: frozenset[str] | set[str]) -> str:
    """A tree name made from a file name, for a mission without ``name:``."""
    name = "".join(c if c.isascii() and (c.isalnum() or c == "_") else "_" for c in stem)
    if not IDENTIFIER.match(name):
        name = f"m_{name}"
    if tree_name_problem(name, "", taken) is not None:
        name = f"{name}_mission"
    return name


def port_name_problem(name: str, what: str) -> str | None:
    """Why ``name`` cannot name a parameter or variable (a BT.CPP port), or None."""
    if not PORT_NAME.match(name):
        return f"expected {what} of letters, digits and '_' starting with a letter (a " \
               f"BehaviorTree.CPP port name), found '{name}'"
    if name in BTCPP_RESERVED_ATTRIBUTES or name in CALL_KEYS:
        return f"expected {what} other than '{name}', which names the node itself in " \
               "BehaviorTree.CPP and in a subtree call"
    return None


def string_value_problem(value: str) -> str | None:
    """Why a string value cannot be written as a BT.CPP port value, or None."""
    if len(value) >= 3 and value.startswith("{") and value.endswith("}"):
        return f"expected a plain string, found '{value}', which BehaviorTree.CPP reads as " \
               "a blackboard key (write $name for a parameter)"
    return None


def listing(names: Iterable[str], limit: int = 12) -> str:
    """Names for a message: all of them when few, else the first ``limit`` and the count."""
    items = [str(n) for n in names]
    if not items:
        return "none"
    if len(items) <= limit:
        return ", ".join(items)
    return ", ".join(items[:limit]) + f", ... ({len(items)} in all)"
