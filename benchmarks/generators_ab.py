"""The successor generator of this tree against the one of an earlier commit, side by side.

    python benchmarks/generators_ab.py --baseline 00f1ebb [--states 5000] [--repeat 7]
                                       [--problems blocks/probBLOCKS-8-0 gripper/prob10 ...]

For each problem: the baseline's ``compile_applicable`` is loaded from ``git show
REV:probplan/search/successors.py`` (it runs against this tree's Task), both are built from
the same preconditions (timed), a random walk from the initial state (seed 1, restarting at
dead ends) gives the states, both must find the same applicable actions on every one, and
finding them for all states is timed alternately, best of ``--repeat``.  Prints build times
and the speed-up (baseline time / ours).  Interleaving in one process keeps the shared
machine's noise off the ratio.
"""

from __future__ import annotations

import argparse
import importlib.util
import inspect
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SHARED = ROOT.parent / "shared"
DEFAULT_PROBLEMS = [
    "benchmarks/blocks/probBLOCKS-8-0",
    "benchmarks/blocks/probBLOCKS-9-0",
    "benchmarks/gripper/prob08",
    "benchmarks/gripper/prob10",
    "benchmarks/logistics00/probLOGISTICS-6-0",
    "benchmarks/depot/p03",
    "benchmarks/satellite/p07-pfile7",
    "benchmarks/freecell/p01",
    "benchmarks/rovers/p09",
    "benchmarks/miconic/s12-0",
    "benchmarks/elevators-opt08-strips/p05",
    "benchmarks/sokoban-opt08-strips/p05",
    "benchmarks-large/blocks/probBLOCKS-14-0",
    "benchmarks-large/depot/p15",
]


def load_baseline(revision: str, folder: Path):
    source = subprocess.run(
        ["git", "show", f"{revision}:probplan/search/successors.py"],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    path = folder / "successors_baseline.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("successors_baseline", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def random_walk(model, count: int) -> list[int]:
    rng = random.Random(1)
    states, state = [], model.initial
    while len(states) < count:
        actions = sorted(model.applicable(state))
        if not actions:
            state = model.initial
            continue
        state = model.apply(state, rng.choice(actions))
        states.append(state)
    return states


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--baseline", required=True, help="a git revision")
    parser.add_argument("--problems", nargs="+", default=DEFAULT_PROBLEMS, help="SET/DOMAIN/PROBLEM")
    parser.add_argument("--states", type=int, default=5000)
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()

    sys.path.insert(0, str(ROOT))
    from probplan import api
    from probplan.search.successors import SuccessorGenerator, action_literals, compile_applicable

    with tempfile.TemporaryDirectory() as folder:
        baseline = load_baseline(args.baseline, Path(folder))
    takes_groups = len(inspect.signature(baseline.compile_applicable).parameters) > 1
    print(f"{'problem':<44}{'build base':>11}{'build ours':>11}{'us/state base':>15}{'speed-up':>10}")
    for name in args.problems:
        set_name, domain_name, problem_name = name.split("/")
        folder = SHARED / set_name / domain_name
        task = api.load_task(folder / "domain.pddl", folder / f"{problem_name}.pddl")
        literals = action_literals(task)
        start = time.perf_counter()
        base = (
            baseline.compile_applicable(literals, task.mutex_groups)
            if takes_groups
            else (baseline.compile_applicable(literals))
        )
        built_base = time.perf_counter() - start
        start = time.perf_counter()
        ours = compile_applicable(literals, task.mutex_groups)
        built_ours = time.perf_counter() - start
        states = random_walk(SuccessorGenerator(task), args.states)
        for state in states:
            if sorted(base(state)) != sorted(ours(state)):
                print(f"{name}: the two generators disagree on a state", file=sys.stderr)
                return 1
        best = {"base": float("inf"), "ours": float("inf")}
        for _ in range(args.repeat):
            for label, applicable in (("base", base), ("ours", ours)):
                start = time.perf_counter()
                for state in states:
                    applicable(state)
                best[label] = min(best[label], time.perf_counter() - start)
        print(
            f"{name:<44}{built_base:>10.3f}s{built_ours:>10.3f}s"
            f"{best['base'] / len(states) * 1e6:>15.2f}{best['base'] / best['ours']:>9.2f}x",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
