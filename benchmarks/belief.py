"""Belief planner figures: expansions per second, time to plan, vectorised vs per-action loop.

    python benchmarks/belief.py [--sizes 8 16 32 64] [--repeat 3] [--seed 1]
    python benchmarks/belief.py --exact            # exact 2^n marginalisation, small tasks
    python benchmarks/belief.py --order            # wrong-order stacks per search algorithm
    python benchmarks/belief.py --exactness 2000   # formulas vs 2^n enumeration, fresh inputs
    python benchmarks/belief.py --write-domains    # regenerate the domains' noisy .json files

Noisy beliefs imitate a Symbol Grounding Network: every ground atom gets a probability, true
atoms 1 − U(0, miss), false atoms U(0, false_alarm), and a few "confused" atoms U(0.2, 0.8)
(``noisy_atoms``).  Block stacking starts with every block on the table and asks for random
towers of height ≤ 4, as the NTP task set does.

For each size the table gives: the whole-process wall time of ``probplan solve`` (median of
``--repeat`` runs), the search's expansions and expansions per second in process, the same
search with a plain per-action Python loop for applicability and attempts (``LoopModel``) at
the same number of expansions, and the ratio.  ``--exact`` runs the attempt by enumerating
all 2^n states of the product distribution (what the paper's iterative formulas avoid) on
the tasks small enough for it, against the formulas, as a curve over n.
"""

from __future__ import annotations

import argparse
import json
import math
import random
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from probplan.belief.model import BeliefModel, compile_model
from probplan.belief.search import BeliefSearchOptions, search
from probplan.jsonproblem import ground_json_problem, parse_json_problem
from probplan.outcome import Limits
from probplan.pddl.parser import load_domain

ROOT = Path(__file__).resolve().parent.parent
DOMAINS = ROOT / "domains"
PROBPLAN = Path(sys.prefix) / "bin" / "probplan"


# --- noisy problems ---------------------------------------------------------------------


def noisy_atoms(
    atoms: list[str],
    true: set[str],
    rng: random.Random,
    miss: float = 0.05,
    false_alarm: float = 0.03,
    confusions: int = 1,
) -> dict[str, float]:
    """SGN-like probabilities for a state: confident, with a few confused atoms."""
    probabilities = {
        a: round(1.0 - rng.uniform(0.0, miss), 3) if a in true else round(rng.uniform(0.0, false_alarm), 3)
        for a in atoms
    }
    for atom in rng.sample(atoms, confusions):
        probabilities[atom] = round(rng.uniform(0.2, 0.8), 3)
    return probabilities


def block_atoms(blocks: list[str]) -> list[str]:
    atoms = ["(handempty)"]
    for b in blocks:
        atoms += [f"(ontable {b})", f"(clear {b})", f"(holding {b})"]
    atoms += [f"(on {x} {y})" for x in blocks for y in blocks if x != y]
    return atoms


CONTAINERS = [f"container_{c}" for c in range(4)]


def sorting_atoms(items: list[str]) -> list[str]:
    atoms = ["(handempty)"]
    for i in items:
        atoms += [f"(ontable {i})", f"(holding {i})"] + [f"(in {i} {c})" for c in CONTAINERS]
    return atoms


def tower_state(towers: list[list[str]]) -> set[str]:
    """The atoms true when the blocks stand in ``towers`` (bottom first), hand empty."""
    true = {"(handempty)"}
    for tower in towers:
        true.add(f"(ontable {tower[0]})")
        true.update(f"(on {above} {below})" for below, above in zip(tower, tower[1:]))
        true.add(f"(clear {tower[-1]})")
    return true


def random_towers(blocks: list[str], rng: random.Random, max_height: int = 4) -> list[list[str]]:
    order = blocks[:]
    rng.shuffle(order)
    towers, i = [], 0
    while i < len(order):
        height = rng.randint(1, max_height)
        towers.append(order[i : i + height])
        i += height
    return towers


def noisy_stacking_problem(n: int, seed: int, **noise) -> dict:
    rng = random.Random(seed)
    blocks = [f"b{i}" for i in range(n)]
    atoms = block_atoms(blocks)
    goal = random_towers(blocks, rng)
    confusions = max(1, n // 8)
    return {
        "problem": f"stack-{n}-noisy",
        "domain": "blocksworld",
        "objects": {b: "block" for b in blocks},
        "init": noisy_atoms(atoms, tower_state([[b] for b in blocks]), rng, confusions=confusions, **noise),
        "goal": noisy_atoms(atoms, tower_state(goal), rng, confusions=confusions, **noise),
    }


# --- the per-action loop, for the vectorisation ratio --------------------------------------


class LoopModel:
    """The attempt arithmetic of BeliefModel, one action at a time in plain Python."""

    def __init__(self, model: BeliefModel) -> None:
        self.model = model
        self.num_atoms = model.num_atoms
        self.costs = model.costs
        task = model.task
        self.pre_pos = [sorted(set(a.pre_pos)) for a in task.actions]
        self.pre_neg = [sorted(set(a.pre_neg)) for a in task.actions]
        indptr, indices = model.effects.indptr, model.effects.indices
        self.effects = [
            list(
                zip(
                    indices[indptr[i] : indptr[i + 1]].tolist(),
                    model.effect_target[indptr[i] : indptr[i + 1]].tolist(),
                    model.effect_given[indptr[i] : indptr[i + 1]].tolist(),
                )
            )
            for i in range(len(task.actions))
        ]
        self.satisfiable = model.satisfiable.tolist()

    def applicability(self, p: np.ndarray) -> np.ndarray:
        values = p.tolist()
        app = []
        for pos, neg, ok in zip(self.pre_pos, self.pre_neg, self.satisfiable):
            a = 1.0
            for i in pos:
                a *= values[i]
            for i in neg:
                a *= 1.0 - values[i]
            app.append(a if ok else 0.0)
        return np.array(app)

    def attempt_changes(self, p: np.ndarray, actions: np.ndarray, app: np.ndarray):
        values = p.tolist()
        rows, atoms, after = [], [], []
        for r, (action, a) in enumerate(zip(actions.tolist(), app.tolist())):
            for atom, target, given in self.effects[action]:
                before = values[atom]
                c = before if given < 0 else given
                rows.append(r)
                atoms.append(atom)
                after.append(min(1.0, max(0.0, before + a * (target - c))))
        return np.array(rows, dtype=np.int64), np.array(atoms, dtype=np.int64), np.array(after)


# --- exact marginalisation over 2^n states ------------------------------------------------


def exact_attempt(model: BeliefModel, p: np.ndarray, action: int) -> tuple[float, np.ndarray]:
    """Applicability and marginals after attempting ``action``, by enumerating all states."""
    n = len(p)
    states = np.arange(2**n, dtype=np.int64)
    weights = np.ones(2**n)
    for i in range(n):
        weights *= np.where((states >> i) & 1, p[i], 1.0 - p[i])
    a = model.task.actions[action]
    pos = sum(1 << i for i in a.pre_pos)
    neg = sum(1 << i for i in a.pre_neg)
    applicable = ((states & pos) == pos) & ((states & neg) == 0)
    after = np.where(
        applicable, (states & ~sum(1 << i for i in a.delete)) | sum(1 << i for i in a.add), states
    )
    marginals = np.array([weights[((after >> i) & 1) == 1].sum() for i in range(n)])
    return float(weights[applicable].sum()), marginals


def exact_curve(repeat: int) -> None:
    domain = load_domain(DOMAINS / "blocksworld" / "domain.pddl")
    print("exact marginalisation over 2^n states vs the iterative formulas (one attempt)")
    print(
        f"{'task':<12}{'atoms n':>8}{'states':>10}{'exact s':>12}{'formula s':>12}{'ratio':>12}  max |diff|"
    )
    rng = random.Random(0)
    sorting = load_domain(DOMAINS / "sorting" / "domain.pddl")
    cases = []
    for k in (1, 2, 3):
        blocks = [f"b{i}" for i in range(k)]
        init = noisy_atoms(block_atoms(blocks), tower_state([[b] for b in blocks]), rng)
        cases.append((f"{k} block(s)", domain, {"objects": {b: "block" for b in blocks}, "init": init}))
        items = [f"item_{i}" for i in range(k)]
        init = noisy_atoms(sorting_atoms(items), {"(handempty)"} | {f"(ontable {i})" for i in items}, rng)
        objects = {i: "item" for i in items} | {c: "container" for c in CONTAINERS}
        cases.append((f"{k} item(s)", sorting, {"objects": objects, "init": init}))
    cases.sort(key=lambda case: len(case[2]["init"]))
    for name, domain, problem in cases:
        problem["goal"] = {"(handempty)": 1.0}
        belief = ground_json_problem(domain, parse_json_problem(json.dumps(problem), "x.json", domain))
        model = compile_model(belief.task)
        p = belief.initial
        action = int(np.argmax(model.applicability(p)))
        exact_times, formula_times = [], []
        for _ in range(repeat):
            start = time.perf_counter()
            app, exact = exact_attempt(model, p, action)
            exact_times.append(time.perf_counter() - start)
            start = time.perf_counter()
            formula = model.attempt(p, action)
            formula_times.append(time.perf_counter() - start)
        n = len(p)
        te, tf = statistics.median(exact_times), statistics.median(formula_times)
        print(
            f"{name:<12}{n:>8}{2**n:>10}{te:>12.4g}{tf:>12.4g}{te / tf:>12.3g}  "
            f"{np.abs(exact - formula).max():.2e}"
        )
    per_state = te / 2**n
    for k in (8, 16, 32, 64):
        n = k * k + 3 * k + 1
        exponent = math.log10(per_state) + n * math.log10(2)
        print(f"{k} blocks: n = {n}: exact would take 2^{n} x {per_state:.2e} s = 10^{exponent:.0f} s")


def exactness(examples: int, max_atoms: int) -> None:
    """The attempt formulas against 2^n enumeration on fresh random tasks and beliefs.

    The same oracle and strategies as tests/test_belief_model.py, but new random inputs
    every run (no example database, no fixed seed) and as many as asked for.
    """
    sys.path.insert(0, str(ROOT / "tests"))
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st
    from test_belief_oracle import applicability, attempt_marginals, beliefs, tasks

    worst, attempts = 0.0, 0

    @settings(max_examples=examples, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(tasks(max_atoms=max_atoms, max_actions=4), st.data())
    def check(task, data):
        nonlocal worst, attempts
        p = data.draw(beliefs(task.num_basic))
        model = compile_model(task)
        app = model.applicability(p)
        successors = model.attempt_many(p, np.arange(len(task.actions)), app)
        for i, action in enumerate(task.actions):
            exact = attempt_marginals(task, p, action)
            worst = max(
                worst, abs(app[i] - applicability(task, p, action)), np.abs(successors[i] - exact).max()
            )
            attempts += 1

    check()
    print(
        f"{attempts} attempts on random tasks of up to {max_atoms} atoms: "
        f"max |formula - enumeration| = {worst:.3g}"
    )


# --- the table ---------------------------------------------------------------------------


def cli_seconds(domain: Path, problem: Path, repeat: int) -> tuple[float, float, int]:
    """Median wall and CPU (user + system) seconds of ``probplan solve``, and its exit code.

    The CPU time is the figure to trust on a shared machine: other processes stretch the
    wall time, much less the CPU time.
    """
    walls, cpus, code = [], [], 0
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        done = subprocess.run(
            [str(PROBPLAN), "solve", str(domain), str(problem), "--quiet"], capture_output=True
        )
        walls.append(time.perf_counter() - start)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
        code = done.returncode
    return statistics.median(walls), statistics.median(cpus), code


def table(sizes: list[int], repeat: int, seed: int) -> None:
    domain_path = DOMAINS / "blocksworld" / "domain.pddl"
    domain = load_domain(domain_path)
    options = BeliefSearchOptions()
    print(f"noisy blocksworld, seed {seed}; belief search {options.algorithm}, distance {options.distance}")
    print(
        "cli s / cpu s: whole `probplan solve` process, wall and CPU; exp/s: search expansions\n"
        "per second, vectorised and with LoopModel; app us: one applicability of every action"
    )
    header = (
        f"{'blocks':>6}{'atoms':>7}{'actions':>8}{'cli s':>8}{'cpu s':>7}{'exit':>5}{'search s':>9}"
        f"{'expanded':>9}{'exp/s':>9}{'loop exp/s':>11}{'ratio':>7}{'app us':>8}{'loop us':>9}{'ratio':>7}"
        f"{'plan':>6}{'goal test':>10}"
    )
    print(header)
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            text = json.dumps(noisy_stacking_problem(n, seed))
            path = Path(tmp) / f"stack-{n}.json"
            path.write_text(text)
            wall, cpu, code = cli_seconds(domain_path, path, repeat)
            belief = ground_json_problem(domain, parse_json_problem(text, str(path), domain))
            model = compile_model(belief.task)
            runs = []
            for _ in range(repeat):
                start = time.perf_counter()
                result = search(model, belief.goal, belief.initial, options, Limits(), crisp=False)
                runs.append(time.perf_counter() - start)
            seconds = statistics.median(runs)
            loop_expansions = min(result.expanded, 300)
            start = time.perf_counter()
            loop = search(
                LoopModel(model),
                belief.goal,
                belief.initial,
                options,
                Limits(max_expansions=loop_expansions),
                crisp=False,
            )
            loop_seconds = time.perf_counter() - start
            rate = result.expanded / seconds
            loop_rate = max(loop.expanded, 1) / loop_seconds
            app_us = _microseconds(model.applicability, belief.initial, 200)
            loop_us = _microseconds(LoopModel(model).applicability, belief.initial, 20)
            print(
                f"{n:>6}{belief.task.num_atoms:>7}{len(belief.task.actions):>8}{wall:>8.2f}{cpu:>7.2f}{code:>5}"
                f"{seconds:>9.3f}{result.expanded:>9}{rate:>9.0f}{loop_rate:>11.0f}{rate / loop_rate:>7.1f}"
                f"{app_us:>8.0f}{loop_us:>9.0f}{loop_us / app_us:>7.1f}"
                f"{len(result.plan or ()):>6}{str(result.statistics['goal_reached']):>10}"
            )


def _microseconds(function, argument, calls: int) -> float:
    """Median over five batches of ``calls`` calls, in microseconds per call."""
    batches = []
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(calls):
            function(argument)
        batches.append((time.perf_counter() - start) / calls)
    return statistics.median(batches) * 1e6


# --- plan quality: stacking order -------------------------------------------------------


def wrong_order_stacks(plan_names: list[str], goal: list[list[str]]) -> int:
    """Stacks onto a block that is not yet where the goal wants it (they must be undone)."""
    below = {above: under for tower in goal for under, above in zip(tower, tower[1:])}
    placed = {tower[0] for tower in goal}  # every block starts on the table
    wrong = 0
    for name in plan_names:
        words = name[1:-1].split()
        if words[0] != "stack":
            continue
        if below.get(words[1]) == words[2] and words[2] in placed:
            placed.add(words[1])
        else:
            wrong += 1
    return wrong


def stacking_order(seeds: int) -> None:
    domain = load_domain(DOMAINS / "blocksworld" / "domain.pddl")
    print(f"wrong-order stacks on {seeds} noisy 8-block problems (seeds 0..{seeds - 1})")
    for algorithm in ("astar", "wastar", "gbfs"):
        wrong = stacks = 0
        for seed in range(seeds):
            problem = noisy_stacking_problem(8, seed)
            goal = random_towers([f"b{i}" for i in range(8)], random.Random(seed))
            belief = ground_json_problem(domain, parse_json_problem(json.dumps(problem), "x", domain))
            result = search(
                compile_model(belief.task),
                belief.goal,
                belief.initial,
                BeliefSearchOptions(algorithm=algorithm),
                Limits(),
                crisp=False,
            )
            names = [belief.task.actions[a].name for a in result.plan or ()]
            wrong += wrong_order_stacks(names, goal)
            stacks += sum(n.startswith("(stack") for n in names)
        print(f"  {algorithm:<7} {wrong} of {stacks} stacks in the wrong order")


# --- the domains' example files ----------------------------------------------------------


def _problem(name: str, domain: str, objects: dict, init: dict, goal: dict) -> dict:
    return {"problem": name, "domain": domain, "objects": objects, "init": init, "goal": goal}


def example_problems() -> dict[Path, dict]:
    """The domains' example .json problems: crisp twins of the .pddl ones, noisy ones, and
    the paper's Figure 3 cases (fixed seeds, so the files are reproducible)."""
    rng = random.Random(2019)
    stacking, sorting = DOMAINS / "blocksworld", DOMAINS / "sorting"
    files: dict[Path, dict] = {}

    abc = ["a", "b", "c"]
    blocks3 = {b: "block" for b in abc}
    start3 = {"(clear c)", "(on c a)", "(ontable a)", "(clear b)", "(ontable b)", "(handempty)"}
    files[stacking / "stack-3.json"] = _problem(
        "stack-3",
        "blocksworld",
        blocks3,
        dict.fromkeys(sorted(start3), 1.0),
        {"(on a b)": 1.0, "(on b c)": 1.0},
    )
    files[stacking / "stack-3-noisy.json"] = _problem(
        "stack-3-noisy",
        "blocksworld",
        blocks3,
        noisy_atoms(block_atoms(abc), start3, rng),
        noisy_atoms(block_atoms(abc), tower_state([["c", "b", "a"]]), rng),
    )
    for n in (8, 64):
        files[stacking / f"stack-{n}-noisy.json"] = noisy_stacking_problem(n, seed=n)

    # Figure 3: eight blocks A-H on the table, SGN-like beliefs without confusions, and a goal
    # distribution with one telling mistake.
    letters = list("abcdefgh")
    objects = {b: "block" for b in letters}
    atoms = block_atoms(letters)

    def start() -> dict[str, float]:
        return noisy_atoms(atoms, tower_state([[b] for b in letters]), rng, confusions=0)

    # (a) On(H,G) falls just below 0.5, though Clear(G) and OnTable(H) say that H is on G
    goal = noisy_atoms(
        atoms, tower_state([["g", "h"], ["b", "a", "c"], ["e", "d"], ["f"]]), rng, confusions=0
    )
    goal["(on h g)"] = 0.42
    files[stacking / "figure3a-missing-on-h-g.json"] = _problem(
        "figure3a-missing-on-h-g", "blocksworld", objects, start(), goal
    )
    # (b) On(E,A) and Clear(A) both likely: thresholded, the goal is an invalid state
    goal = noisy_atoms(
        atoms, tower_state([["a", "e"], ["b", "f", "c"], ["g", "h"], ["d"]]), rng, confusions=0
    )
    goal["(clear a)"] = 0.74
    files[stacking / "figure3b-on-e-a-and-clear-a.json"] = _problem(
        "figure3b-on-e-a-and-clear-a", "blocksworld", objects, start(), goal
    )

    items = [f"item_{i}" for i in range(4)]
    objects = {i: "item" for i in items} | {c: "container" for c in CONTAINERS}
    start = {
        "(handempty)",
        "(ontable item_0)",
        "(ontable item_1)",
        "(in item_2 container_0)",
        "(in item_3 container_1)",
    }
    wanted = {
        "(handempty)",
        "(in item_0 container_2)",
        "(in item_1 container_3)",
        "(in item_2 container_1)",
        "(in item_3 container_1)",
    }
    files[sorting / "sort-4.json"] = _problem(
        "sort-4",
        "sorting",
        objects,
        dict.fromkeys(sorted(start), 1.0),
        {a: 1.0 for a in sorted(wanted - {"(handempty)"})},
    )
    files[sorting / "sort-4-noisy.json"] = _problem(
        "sort-4-noisy",
        "sorting",
        objects,
        noisy_atoms(sorting_atoms(items), start, rng, miss=0.1, confusions=1),
        noisy_atoms(sorting_atoms(items), wanted, rng, miss=0.1, confusions=1),
    )
    # the SGN sees item_1 in two containers: thresholded, no state can match the goal
    goal = noisy_atoms(sorting_atoms(items), wanted, rng, confusions=0)
    goal["(in item_1 container_2)"] = 0.63
    files[sorting / "sort-4-two-containers.json"] = _problem(
        "sort-4-two-containers",
        "sorting",
        objects,
        noisy_atoms(sorting_atoms(items), start, rng, confusions=0),
        goal,
    )
    return files


def write_domains() -> None:
    for path, problem in example_problems().items():
        path.write_text(json.dumps(problem, indent=1) + "\n")
        print("wrote", path.relative_to(ROOT))


def decode_times(sizes: list[int], problems: int, repeat: int, seed: int) -> None:
    """Seconds to decode the most probable valid pair (probplan.belief.decode) of noisy
    stacking problems: building the program and solving it, the median of ``repeat``."""
    import json
    import statistics
    import time

    from probplan.belief.decode import Decoder
    from probplan.jsonproblem import ground_json_problem, parse_json_problem
    from probplan.pddl.parser import load_domain

    domain = load_domain(ROOT / "domains" / "blocksworld" / "domain.pddl")
    print("| blocks | problems | atoms | decode s (median) | max |")
    print("|---:|---:|---:|---:|---:|")
    for n in sizes:
        seconds, atoms = [], 0
        for k in range(problems):
            text = json.dumps(noisy_stacking_problem(n, seed + k))
            belief = ground_json_problem(domain, parse_json_problem(text, "<decode>", domain))
            atoms = belief.task.num_basic
            runs = []
            for _ in range(repeat):
                clock = time.perf_counter()
                Decoder(belief.task, belief.initial, belief.goal).best()
                runs.append(time.perf_counter() - clock)
            seconds.append(statistics.median(runs))
        print(f"| {n} | {problems} | {atoms} | {statistics.median(seconds):.3f} | {max(seconds):.3f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[8, 16, 32, 64])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--exact", action="store_true", help="the 2^n marginalisation curve")
    parser.add_argument("--order", action="store_true", help="wrong-order stacks per search")
    parser.add_argument("--exactness", type=int, metavar="N", help="N fresh random attempts vs enumeration")
    parser.add_argument("--max-atoms", type=int, default=10, help="with --exactness (enumeration is 2^n)")
    parser.add_argument("--write-domains", action="store_true", help="regenerate domains/*.json")
    parser.add_argument("--decode", type=int, metavar="N", help="decoding times on N problems per size")
    args = parser.parse_args()
    if args.decode:
        decode_times(args.sizes, args.decode, args.repeat, args.seed)
    elif args.write_domains:
        write_domains()
    elif args.exact:
        exact_curve(args.repeat)
    elif args.order:
        stacking_order(10)
    elif args.exactness:
        exactness(args.exactness, args.max_atoms)
    else:
        table(args.sizes, args.repeat, args.seed)


if __name__ == "__main__":
    main()
