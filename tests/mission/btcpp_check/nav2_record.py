"""Records what docs/missions.md says of Nav2 from Nav2's own sources (a git repository).

    python tests/mission/btcpp_check/nav2_record.py --git-dir PATH/navigation2/.git [--rev REV]

writes ``../data/nav2_facts.json``: the commit and version read, the nodes of
``nav2_behavior_tree/nav2_tree_nodes.xml`` by kind, and for each statement the source
lines it rests on. ``test_comparison.py`` checks the page's Nav2 column against it.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "data" / "nav2_facts.json"
EVIDENCE = {  # statement: (pattern, paths)
    "BT.CPP v4 (behaviortree_cpp) is the engine": (
        r"find_package\(behaviortree_cpp REQUIRED\)", ["nav2_behavior_tree/CMakeLists.txt"]),
    "trees are XML files created by BT.CPP's factory": (
        r"factory_\.createTreeFromFile", ["nav2_behavior_tree/src"]),
    "nodes come from plugin libraries": (
        r"registerFromPlugin", ["nav2_behavior_tree/src"]),
    "plugin_lib_names, a ROS parameter, adds libraries": (
        r"\"plugin_lib_names\"", ["nav2_bt_navigator/src"]),
    "Groot2 monitoring": (r"addGrootMonitoring", ["nav2_behavior_tree/include"]),
    "the node model is a BT.CPP v4 TreeNodesModel": (
        r"<root BTCPP_format=\"4\">", ["nav2_behavior_tree/nav2_tree_nodes.xml"]),
}


def git(git_dir: str, *args: str) -> str:
    return subprocess.run(["git", "--git-dir", git_dir, *args], capture_output=True,
                          text=True, check=True).stdout


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--git-dir", required=True)
    parser.add_argument("--rev", default="HEAD")
    args = parser.parse_args()
    commit = git(args.git_dir, "rev-parse", args.rev).strip()
    package = git(args.git_dir, "show", f"{commit}:nav2_behavior_tree/package.xml")
    version = re.search(r"<version>([^<]+)</version>", package).group(1)
    model = git(args.git_dir, "show", f"{commit}:nav2_behavior_tree/nav2_tree_nodes.xml")
    nodes: dict[str, list[str]] = {}
    for kind, node in re.findall(r"^\s*<(Action|Condition|Control|Decorator) ID=\"([^\"]+)\"",
                                 model, re.M):
        nodes.setdefault(kind, []).append(node)
    evidence = {}
    for statement, (pattern, paths) in EVIDENCE.items():
        found = git(args.git_dir, "grep", "-n", "-E", pattern, commit, "--", *paths)
        evidence[statement] = [line.split(":", 1)[1].strip() for line in found.splitlines()]
    OUT.write_text(json.dumps({"source": f"ros-navigation/navigation2 {commit}",
                               "nav2_behavior_tree": version, "nodes": nodes,
                               "evidence": evidence}, indent=1) + "\n")
    print(f"{OUT}: navigation2 {commit[:10]} (nav2_behavior_tree {version}), "
          f"{sum(map(len, nodes.values()))} nodes, {len(evidence)} statements")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
