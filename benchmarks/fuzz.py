"""Random edits of good inputs through the command line: the exit codes must stay in the contract.

    python benchmarks/fuzz.py [--seconds 60] [--seed 0] [--kinds pddl json plan]

``pddl``: a copied benchmark domain and problem (tests/data/benchmarks), one to three edits
(a span deleted, PDDL noise inserted, the file cut, two words swapped, a parenthesis
dropped or added), through ``probplan ground`` or ``solve --time-limit 3``: exit 0, 11, 12,
23, 31 or 34, and for 31/34 a message starting with ``file:line:column``.
``json``: a probabilistic problem of domains/ with keys dropped, values replaced (NaN,
negative, strings, lists), atoms misspelt, through ``solve`` (belief search and
``--discretize 0.5``) and ``ground``: the same codes, and errors located in the file.
``plan``: a plan the planner found, with lines dropped, swapped, garbled, through
``validate``: exit 0, 1 or 31.

Runs in this process through ``probplan.cli.main`` (thousands of runs a minute); every
input that breaks the contract is written to ``--out`` and printed.  The suite's
``test_parse_errors.py`` runs a small share of the ``pddl`` edits on every test run.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import random
import re
import sys
import time
from pathlib import Path

from probplan.cli import main as probplan

ROOT = Path(__file__).resolve().parent.parent
BENCHMARKS = ROOT / "tests" / "data" / "benchmarks"
DOMAINS = ROOT / "domains"
NOISE = ["(", ")", ":action", ":parameters", ":precondition", ":effect", "?x", "- ", "either",
         "and", "not", "forall", "when", "exists", "=", ":types", ":constants", "increase",
         "(total-cost)", "1.5", "-3", ":requirements", ":fluents", ":durative-action", "\x00",
         "é", ";", '"', "object", ":goal", ":init", ":objects", "imply", "or", ":derived",
         ":metric", "maximize"]  # fmt: skip
VALUES = [None, "x", -1, 2, 1e400, "NaN", [], {}, True, 0.5, "(on a)", 1e-320, -0.0]
SEARCH_CODES = {0, 11, 12, 23, 31, 34}


def run(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        code = probplan(argv)
    return code, err.getvalue()


def edit_text(rng: random.Random, text: str) -> str:
    start = rng.randrange(len(text) + 1)
    end = min(len(text), start + rng.randrange(1, 40))
    kind = rng.randrange(6)
    if kind == 0:
        return text[:start] + text[end:]
    if kind == 1:
        return text[:start] + " " + rng.choice(NOISE) + " " + text[start:]
    if kind == 2:
        return text[:start]
    if kind == 3:
        words = text.split()
        if len(words) > 2:
            a, b = rng.randrange(len(words)), rng.randrange(len(words))
            words[a] = words[b]
        return " ".join(words)
    if kind == 4:
        return text[:start] + " " + rng.choice(NOISE) + " " + rng.choice(NOISE) + text[end:]
    return text.replace("(", "", 1) if rng.random() < 0.5 else text + ")"


def pddl_case(rng: random.Random, work: Path) -> tuple[list[str], set[int], list[Path]]:
    folder = rng.choice(sorted(p for p in BENCHMARKS.iterdir() if p.is_dir()))
    problem = rng.choice(sorted(p for p in folder.glob("*.pddl") if "domain" not in p.name))
    domain = folder / "domain.pddl"
    if not domain.exists():  # psr-small: one domain file per problem
        domain = folder / f"{problem.stem.split('-')[0]}-domain.pddl"
    texts = [domain.read_text("latin-1"), problem.read_text("latin-1")]
    for _ in range(rng.randrange(1, 4)):
        which = rng.randrange(2)
        texts[which] = edit_text(rng, texts[which])
    paths = [work / "domain.pddl", work / "problem.pddl"]
    for path, text in zip(paths, texts, strict=True):
        path.write_text(text, encoding="utf-8")
    command = rng.choice([["ground", "--quiet"], ["solve", "--quiet", "--time-limit", "3"]])
    return [command[0], *map(str, paths), *command[1:]], SEARCH_CODES, paths


def edit_problem(rng: random.Random, problem: dict) -> dict:
    kind = rng.randrange(6)
    sections = [s for s in ("init", "goal", "objects") if isinstance(problem.get(s), dict) and problem[s]]
    if kind == 0 and problem:
        problem.pop(rng.choice(list(problem)))
    elif kind == 1:
        problem[rng.choice([*problem, "extra"])] = rng.choice(VALUES)
    elif kind == 2 and sections:
        section = problem[rng.choice(sections)]
        key = rng.choice(list(section))
        if rng.random() < 0.5:
            section[key] = rng.choice(VALUES)
        else:
            section[key.replace(")", " z)")] = section.pop(key)
    elif kind == 3 and sections:
        atom = rng.choice(["(foo)", "(on a)", "(on zz a)", "on a b", "(clear)", "()", "(ontable A)"])
        problem[rng.choice(sections)][atom] = rng.random()
    elif kind == 4:
        problem["domain"] = rng.choice(["other", 3, None, "BLOCKSWORLD"])
    return problem


def json_case(rng: random.Random, work: Path) -> tuple[list[str], set[int], list[Path]]:
    problem_file = rng.choice(sorted(DOMAINS.glob("*/*.json")))
    domain = problem_file.parent / "domain.pddl"
    problem = json.loads(problem_file.read_text())
    for _ in range(rng.randrange(1, 4)):
        problem = edit_problem(rng, problem)
    text = json.dumps(problem)
    if rng.random() < 0.1:
        text = text[: rng.randrange(1, 60)]
    path = work / "problem.json"
    path.write_text(text)
    command = rng.choice(
        [["solve", "--time-limit", "3"], ["solve", "--discretize", "0.5", "--time-limit", "3"], ["ground"]]
    )
    return [command[0], str(domain), str(path), "--quiet", *command[1:]], SEARCH_CODES, [path]


_plans: dict[tuple[Path, Path], list[str]] = {}


def plan_case(rng: random.Random, work: Path) -> tuple[list[str], set[int], list[Path]]:
    if not _plans:
        for name in ("blocks", "gripper", "miconic", "assembly", "philosophers", "schedule"):
            folder = BENCHMARKS / name
            problem = min(p for p in folder.glob("*.pddl") if p.name != "domain.pddl")
            plan_file = work / "found.plan"
            run(
                ["solve", str(folder / "domain.pddl"), str(problem), "--quiet", "--plan-file", str(plan_file)]
            )
            _plans[folder / "domain.pddl", problem] = plan_file.read_text().splitlines()
    (domain, problem), lines = rng.choice(list(_plans.items()))
    lines = list(lines)
    kind = rng.randrange(4)
    if kind == 0 and lines:
        lines.pop(rng.randrange(len(lines)))
    elif kind == 1 and len(lines) > 1:
        a, b = rng.randrange(len(lines)), rng.randrange(len(lines))
        lines[a], lines[b] = lines[b], lines[a]
    elif kind == 2:
        lines.insert(rng.randrange(len(lines) + 1), rng.choice(["(", ")", "(noop)", "a b", "\x00", "0.000:"]))
    elif lines:
        line = rng.randrange(len(lines))
        lines[line] = edit_text(rng, lines[line])
    path = work / "plan.txt"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return ["validate", str(domain), str(problem), str(path)], {0, 1, 31}, [path]


CASES = {"pddl": pddl_case, "json": json_case, "plan": plan_case}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--kinds", nargs="+", choices=list(CASES), default=list(CASES))
    parser.add_argument("--out", type=Path, default=Path("fuzz-failures"))
    args = parser.parse_args()
    rng = random.Random(args.seed)
    work = args.out / "work"
    work.mkdir(parents=True, exist_ok=True)
    runs = {kind: 0 for kind in args.kinds}
    failures = 0
    deadline = time.monotonic() + args.seconds
    while time.monotonic() < deadline:
        kind = rng.choice(args.kinds)
        argv, allowed, inputs = CASES[kind](rng, work)
        code, err = run(argv)
        runs[kind] += 1
        # an input error names the edited file with line and column (a plan error names the step)
        located = (
            code not in (31, 34)
            or kind == "plan"
            or any(re.match(rf"{re.escape(str(path))}:\d+:\d+: ", err) for path in inputs)
        )
        if code not in allowed or "Traceback" in err or not located:
            failures += 1
            keep = args.out / f"failure-{failures}"
            keep.mkdir(exist_ok=True)
            for path in inputs:
                (keep / path.name).write_bytes(path.read_bytes())
            print(
                f"exit {code}: probplan {' '.join(argv)}\n  {err.strip()[-400:]}\n  inputs in {keep}",
                flush=True,
            )
    print(", ".join(f"{kind} {n} runs" for kind, n in runs.items()) + f"; {failures} outside the contract")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
