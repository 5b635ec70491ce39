"""Calibrated, unsure beliefs through the command line: does the plan reach the true target?

Random block-stacking problems (start and target: towers of random heights), every atom of
both listed, true atoms at p ∈ [0.6, 0.97], false ones at p ∈ [0, 0.35]: thresholding at
0.5 gives exactly the true state and goal, so a belief planner has everything it needs
and only has to stay sure-footed.  Each problem is written as a JSON file and solved by a
``probplan solve`` process (whole-process wall and CPU time); the plan is executed on the
true state with attempt semantics (an inapplicable action changes nothing) and must end in
exactly the true target.  Issue 12's figure: 100 % of ≥ 100 8-block problems, each under
1 s, and of ≥ 10 64-block problems, each under 30 s.

    python benchmarks/belief_calibrated.py --blocks 8 --count 100
    python benchmarks/belief_calibrated.py --blocks 64 --count 10 --timeout 60
    python benchmarks/belief_calibrated.py --blocks 64 --count 10 --timeout 60 --engine fd
    python benchmarks/belief_calibrated.py --blocks 64 --count 10 --max-height 4
    python benchmarks/belief_calibrated.py --blocks 64 --count 10 --no-goal-agenda
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DOMAIN = ROOT / "domains" / "blocksworld" / "domain.pddl"


def towers(rng: np.random.Generator, blocks: list[str], max_height: int | None = None) -> list[list[str]]:
    """Random towers: each takes a height uniform in 1 .. the blocks left (or max_height)."""
    order = list(rng.permutation(blocks))
    result = []
    while order:
        height = int(rng.integers(1, min(len(order), max_height or len(order)) + 1))
        result.append(order[:height])
        order = order[height:]
    return result


def true_atoms(stacks: list[list[str]]) -> set[str]:
    atoms = {"(handempty)"}
    for tower in stacks:
        atoms |= {f"(ontable {tower[0]})", f"(clear {tower[-1]})"}
        atoms |= {f"(on {upper} {lower})" for lower, upper in zip(tower, tower[1:], strict=False)}
    return atoms


def problem(
    rng: np.random.Generator, count: int, name: str, max_height: int | None = None
) -> tuple[dict, set[str], set[str]]:
    blocks = [f"b{i}" for i in range(count)]
    every = ["(handempty)"] + [f"({p} {b})" for b in blocks for p in ("ontable", "clear", "holding")]
    every += [f"(on {x} {y})" for x in blocks for y in blocks if x != y]
    start = true_atoms(towers(rng, blocks, max_height))
    target = true_atoms(towers(rng, blocks, max_height))

    def noisy(truth: set[str]) -> dict[str, float]:
        return {
            a: round(float(rng.uniform(0.6, 0.97) if a in truth else rng.uniform(0, 0.35)), 4) for a in every
        }

    data = {"problem": name, "domain": "blocksworld", "objects": dict.fromkeys(blocks, "block"),
            "init": noisy(start), "goal": noisy(target)}  # fmt: skip
    return data, start, target


def execute(plan: list[str], start: set[str]) -> set[str]:
    """The state after attempting each step on the true state, by the blocks world's rules
    written out here (independent of the planner's compiled task)."""
    state = set(start)
    for step in plan:
        name, *args = step.strip("()").split()
        pre, add, delete = _effects(name, args)
        if pre <= state:
            state = (state - delete) | add
    return state


def _effects(name: str, args: list[str]) -> tuple[set[str], set[str], set[str]]:
    if name == "pick-up":
        (x,) = args
        return {f"(clear {x})", f"(ontable {x})", "(handempty)"}, {f"(holding {x})"}, {
            f"(clear {x})", f"(ontable {x})", "(handempty)"}  # fmt: skip
    if name == "put-down":
        (x,) = args
        return {f"(holding {x})"}, {f"(clear {x})", "(handempty)", f"(ontable {x})"}, {f"(holding {x})"}
    if name == "stack":
        x, y = args
        return {f"(holding {x})", f"(clear {y})"}, {"(handempty)", f"(clear {x})", f"(on {x} {y})"}, {
            f"(holding {x})", f"(clear {y})"}  # fmt: skip
    if name == "unstack":
        x, y = args
        return {f"(on {x} {y})", f"(clear {x})", "(handempty)"}, {f"(holding {x})", f"(clear {y})"}, {
            f"(clear {x})", "(handempty)", f"(on {x} {y})"}  # fmt: skip
    raise ValueError(f"not a blocksworld action: {name}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--blocks", type=int, default=8)
    parser.add_argument("--count", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-height", type=int, help="towers at most this high (default: any height)")
    parser.add_argument("--timeout", type=float, default=600, help="seconds per probplan process")
    parser.add_argument("--method", default=None, help="--method for probplan solve (default: its default)")
    parser.add_argument("--engine", default=None, help="--engine for probplan solve (fd: FD's search)")
    parser.add_argument(
        "--goal-agenda",
        action=argparse.BooleanOptionalAction,
        help="pass --goal-agenda or --no-goal-agenda to probplan solve (default: neither)",
    )
    parser.add_argument("--probplan", default=str(Path(sys.executable).with_name("probplan")))
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    walls, cpus, reached, lengths = [], [], 0, []
    with tempfile.TemporaryDirectory() as scratch:
        for k in range(args.count):
            data, start, target = problem(rng, args.blocks, f"calibrated-{k}", args.max_height)
            path = Path(scratch) / f"p{k}.json"
            path.write_text(json.dumps(data))
            command = [args.probplan, "solve", str(DOMAIN), str(path), "--json"]
            if args.method:
                command += ["--method", args.method]
            if args.engine:
                command += ["--engine", args.engine]
            if args.goal_agenda is not None:
                command += ["--goal-agenda" if args.goal_agenda else "--no-goal-agenda"]
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            clock = time.perf_counter()
            command += ["--time-limit", str(args.timeout)]
            done = subprocess.run(command, capture_output=True, text=True, env=os.environ.copy())
            wall = time.perf_counter() - clock
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
            answer = json.loads(done.stdout)
            plan = answer.get("plan") or []
            ok = answer["status"] in ("solved", "closest") and execute(plan, start) == target
            reached += ok
            walls.append(wall)
            cpus.append(cpu)
            lengths.append(len(plan))
            print(f"{k:3d} exit {done.returncode} {answer['status']:9s} steps {len(plan):3d} "
                  f"reached {ok!s:5s} wall {wall:6.2f} s cpu {cpu:6.2f} s", flush=True)  # fmt: skip
    print(
        f"; {args.blocks} blocks, method {args.method or 'default'}, engine {args.engine or 'default'}: "
        "reached the true target in "
        f"{reached}/{args.count}; wall s median {statistics.median(walls):.2f}, max {max(walls):.2f}; "
        f"cpu s median {statistics.median(cpus):.2f}, max {max(cpus):.2f}; plan length median "
        f"{statistics.median(lengths)}"
    )


if __name__ == "__main__":
    main()
