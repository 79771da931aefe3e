"""Checks joistbt's BehaviorTree.CPP exports with BehaviorTree.CPP itself (a built check_export).

    python tests/mission/btcpp_check/check_all.py --checker PATH/check_export [--mutants N]

1. Every shipped mission and library, and every whole-file YAML example in
   docs/missions.md, is exported and loaded by check_export: verified, created and ticked
   with dummy leaves registered from its <TreeNodesModel> (a library: verified). One
   line each, as check_export prints it.
2. Each rule case of ``btcpp_cases.py`` is loaded by BT.CPP, and its verdict compared
   with the one recorded in ``data/btcpp_rule_cases.json``; so is each fact that
   ``check_export --facts`` shows (what docs/missions.md says of BT.CPP: includes,
   ``_autoremap``, VerifyXML's first problem, the XSD, model and tree writers), recorded
   in ``data/btcpp_facts.json``. ``--record-cases`` writes both. The suite checks
   ``btcpp_rules.py`` and the page against these records.
3. ``--mutants N``: N random mutations of the exports of step 1 (attributes changed,
   added or removed, IDs renamed, elements dropped, doubled, moved or retagged), each
   judged by ``btcpp_rules.rule_problems`` and by BT.CPP: every one BT.CPP refuses must
   be refused by the rules (the rules may refuse more; they are stricter on purpose).

Exit status 0 when every export loads, every case keeps its recorded verdict and no
mutant that BT.CPP refuses passes the rules.
"""

from __future__ import annotations

import argparse
import copy
import json
import random
import re
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

HERE = Path(__file__).resolve().parent
MISSION_TESTS = HERE.parent
ROOT = HERE.parents[2]
sys.path[:0] = [str(ROOT), str(MISSION_TESTS)]

from btcpp_cases import CASES, case_xml  # noqa: E402
from btcpp_rules import rule_problems  # noqa: E402

from joistbt.mission import check_file  # noqa: E402
from joistbt.mission.btcpp import mission_xml  # noqa: E402
from joistbt.mission.shipped import missions_folder  # noqa: E402

CASES_FILE = MISSION_TESTS / "data" / "btcpp_rule_cases.json"
FACTS_FILE = MISSION_TESTS / "data" / "btcpp_facts.json"
VALUES = ["None", "", "2.5", "-1", "0", "1", "abc", "{x}", "{@x}", "{@approach_distance}",
          "true", "1e3", " 3", "3 ", "nan", "inf", "-0.5", "{r}", "99999999999", "0x10", "+1",
          "1.", ".5", "TRUE", "yes"]
NAMES = ["Root", "root", "a b", "a.b", "Sequence", "x", "Fallback", "a*b", "", "T1",
         "UpdatePerception"]
ATTRIBUTES = ["foo", "name", "_skipIf", "ID", "msec", "num_attempts", "_x", "distance_m", "x"]
TAGS = ["Sequence", "Inverter", "Parallel", "IfThenElse", "Timeout", "Sleep", "Script",
        "SubTree", "WhileDoElse", "ForceSuccess", "Delay", "RunOnce", "Fallback"]


def run_checker(checker: str, path: Path) -> str:
    """check_export's verdict line (OK ... or FAIL ...), the file's path left out."""
    out = subprocess.run([checker, str(path)], capture_output=True, text=True, timeout=60,
                         check=False)
    line = next((x for x in out.stdout.splitlines() if x.startswith(("OK ", "FAIL "))),
                f"FAIL (exit {out.returncode}) {out.stderr.strip()[:200]}")
    return line.replace(f"{path}: ", "", 1)


def doc_examples() -> list[str]:
    doc = (ROOT / "docs" / "missions.md").read_text()
    return [e for e in re.findall(r"```yaml\n(.*?)```", doc, re.S)
            if re.search(r"^(tree|subtrees):", e, re.M)]


def exports(folder: Path) -> list[tuple[str, str]]:
    """(label, XML) for every shipped mission and library, then every doc example."""
    out = []
    for path in sorted(missions_folder().rglob("*.yaml")):
        out.append((path.relative_to(missions_folder()).as_posix(),
                     mission_xml(check_file(path))))
    for i, text in enumerate(doc_examples()):
        path = folder / f"example_{i + 1}.yaml"  # lib/climb.yaml: the shipped library
        path.write_text(text)
        out.append((f"docs/missions.md example {i + 1}", mission_xml(check_file(path))))
    return out


def mutate(text: str, rng: random.Random) -> str | None:
    """One random change to an XML document, or None when the change did not apply."""
    root = ET.fromstring(text)
    elements = list(root.iter())[1:]
    parent = {c: p for p in root.iter() for c in p}
    el = rng.choice(elements)
    op = rng.choice(["attr", "attr", "attr", "newattr", "delattr", "id", "drop", "dup", "tag",
                     "move"])
    if op == "attr" and el.attrib:
        el.set(rng.choice(list(el.attrib)), rng.choice(VALUES))
    elif op == "newattr":
        el.set(rng.choice(ATTRIBUTES), rng.choice(VALUES))
    elif op == "delattr" and el.attrib:
        del el.attrib[rng.choice(list(el.attrib))]
    elif op == "id":
        if "ID" in el.attrib:
            el.set("ID", rng.choice(NAMES))
        else:
            el.tag = re.sub(r"[ *.]", "_", rng.choice(NAMES)) or "x"
    elif op == "drop":
        parent[el].remove(el)
    elif op == "dup":
        parent[el].append(copy.deepcopy(el))
    elif op == "tag":
        el.tag = rng.choice(TAGS)
    elif op == "move":
        inside = set(el.iter())
        target = rng.choice([e for e in root.iter() if e not in inside])
        parent[el].remove(el)
        target.append(el)
    else:
        return None
    return ET.tostring(root, encoding="unicode")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--checker", required=True, help="the built check_export")
    parser.add_argument("--mutants", type=int, default=0, help="mutated exports to compare")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--record-cases", action="store_true",
                        help=f"write BT.CPP's verdicts on the rule cases to {CASES_FILE.name}")
    args = parser.parse_args()
    version = subprocess.run([args.checker, "--version"], capture_output=True, text=True,
                             check=False).stdout.strip()
    print(version)
    failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        path = folder / "export.xml"
        bases = exports(folder)
        for label, xml in bases:
            path.write_text(xml)
            verdict = run_checker(args.checker, path)
            failed += not verdict.startswith("OK")
            print(f"{label}: {verdict}")
        missions = sum(1 for label, _ in bases if not label.startswith("docs/"))
        print(f"{len(bases) - failed} of {len(bases)} exports load in {version} "
              f"({missions} shipped files, {len(bases) - missions} doc examples)")

        verdicts = {}
        for name in CASES:
            path.write_text(case_xml(name))
            verdicts[name] = run_checker(args.checker, path)
        out = subprocess.run([args.checker, "--facts", tmp], capture_output=True, text=True,
                             timeout=60, check=False).stdout
        facts = dict(line.split(": ", 1) for line in out.splitlines() if ": " in line)
        if args.record_cases:
            CASES_FILE.write_text(json.dumps({"recorded_with": version, "cases": verdicts},
                                             indent=1) + "\n")
            FACTS_FILE.write_text(json.dumps({"recorded_with": version, "facts": facts},
                                             indent=1) + "\n")
            print(f"{len(verdicts)} rule cases recorded in {CASES_FILE}, {len(facts)} facts "
                  f"in {FACTS_FILE}")
        else:
            recorded = json.loads(CASES_FILE.read_text())["cases"]
            changed = [n for n in CASES if recorded.get(n, "").split(" ")[0]
                       != verdicts[n].split(" ")[0]]
            failed += len(changed)
            for name in changed:
                print(f"rule case {name!r}: recorded {recorded.get(name)!r}, now "
                      f"{verdicts[name]!r}")
            print(f"{len(CASES) - len(changed)} of {len(CASES)} rule cases keep their recorded "
                  "verdict")
            recorded_facts = json.loads(FACTS_FILE.read_text())["facts"]
            moved = [n for n in set(facts) | set(recorded_facts)
                     if facts.get(n) != recorded_facts.get(n)]
            failed += len(moved)
            for name in sorted(moved):
                print(f"fact {name!r}: recorded {recorded_facts.get(name)!r}, now "
                      f"{facts.get(name)!r}")
            print(f"{len(facts) - len(moved)} of {len(recorded_facts)} facts as recorded")

        if args.mutants:
            rng = random.Random(args.seed)
            agree = lax = strict = 0
            for _ in range(args.mutants):
                text = None
                while text is None:
                    text = mutate(rng.choice(bases)[1], rng)
                for _ in range(rng.randint(0, 2)):
                    text = mutate(text, rng) or text
                path.write_text(text)
                btcpp_loads = run_checker(args.checker, path).startswith("OK")
                rules_pass = not rule_problems(text)
                if btcpp_loads == rules_pass:
                    agree += 1
                elif rules_pass:
                    lax += 1
                    print(f"--- BT.CPP refuses, the rules pass: "
                          f"{run_checker(args.checker, path)}\n{text}")
                else:
                    strict += 1
            failed += lax
            print(f"{args.mutants} mutants (seed {args.seed}): {agree} judged alike, {lax} "
                  f"refused by BT.CPP and passed by the rules, {strict} refused by the rules "
                  "only")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
