"""The noise benchmark (issue 12, item 5): the paper's Algorithm 2 in closed loop, without
the simulator, on symbolic states with simulated perception noise.

    python benchmarks/belief_noise.py [--tasks 200] [--cells ...] [--methods ...]
                                      [--domains stacking sorting] [--jobs 1]
                                      [--out benchmarks/results/belief-noise]
    python benchmarks/belief_noise.py ... --cp-option patience=200 --method-suffix @p200
    python benchmarks/belief_noise.py --first 100 --tasks 100 ... (tasks 100-199, to extend a run)
    python benchmarks/belief_noise.py --summarize A.csv [B.csv ...] [--methods ...] --out PREFIX

The true state is a set of atoms.  Every iteration the method sees a noisy belief,
p = sigmoid(±L + σ·z) per vocabulary atom (+ for a true atom, − for a false one, z ~ N(0, 1)
drawn afresh every iteration), and a noisy goal, drawn the same way once per episode from
the task's final state (every atom of the vocabulary).  The method plans; the plan is
executed on the true state with the simulator's attempt semantics (an action whose
precondition is false is rejected: nothing happens and the rest of the plan is dropped);
then the method observes again and re-plans, at most ``MAX_ITERATIONS`` plans.  An empty
plan ends the episode (``done``), no plan too (``no-plan``).  Success: every goal ``on``
relation (stacking) / every item in its container (sorting) holds in the true final state.

- **Block Stacking**: 8-block NTP tasks (the protocol's held-out order of the
  NTP task set that the package ships), every block on the table at the start.
- **Object Sorting**: tasks of ``probplan_sim.tasks.generate_sorting_task`` (8 items), four of them
  pre-placed in random containers as the simulator's test scenes are.

Cells: σ at L = 3 and L = 6, and two confusions at σ = 0.5, L = 3, in the goal: ``fig3b``
(stacking: a ``(clear y)`` at U(0.6, 0.9) under a true ``(on x y)``; sorting: an item also
seen, at U(0.6, 0.9), in a second container) and ``fig3a`` (a true ``(on x y)`` / ``(in i c)``
at U(0.35, 0.49)).

Methods: ``cp-l1`` and ``cp-kl`` (the Continuous Planner, probplan.belief.search on the
vocabulary task's model, called as probplan.experiment.planners.continuous_plan calls it,
with the L1 or KL distance), ``sp`` (threshold at 0.5, classical search), ``sp-rules`` (the
paper's manual rules, probplan.experiment.rectify, then SP), ``oracle`` (SP on the true
state and goal), all with the loop's ``PlannerSettings()``; and every name that
``probplan.belief.methods.METHODS`` lists, planned through its ``plan_on_belief`` with its
own defaults (a name that clashes with one above gets the suffix ``-api``; the API's ``cp``
and ``sp`` are not run unless named), skipped with a message while that module does not
exist.

Every method sees the same noise: the draws are seeded per (domain, cell, task, iteration)
only.  A method's belief at iteration k still differs from another's, because its true
state does.  CPU seconds are ``time.process_time`` around the planning call only.

Outputs: PREFIX.csv (one row per episode) and PREFIX.md (per cell and method: success %
with a Wilson 95 % interval, the paired difference to the reference method — the first one
listed unless ``--reference`` — with a 95 % normal interval on the paired outcomes,
open-loop success, mean iterations, CPU seconds per planning call, the episodes' ends).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import sys
import time
import zlib
from collections import Counter, defaultdict
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

# Run as a script, this file's folder comes first on sys.path, and its modules (sim.py, ...)
# would shadow packages.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np  # noqa: E402

from probplan.belief.search import search as belief_search  # noqa: E402
from probplan.experiment.planners import PlannerSettings, VocabularyTask, symbolic_plan  # noqa: E402
from probplan.experiment.rectify import RECTIFIERS  # noqa: E402
from probplan.experiment.summary import Z_975, wilson  # noqa: E402
from probplan.outcome import Limits  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_OUT = ROOT / "benchmarks" / "results" / "belief-noise"
MAX_ITERATIONS = 5
SPLIT_SEED = 2019  # the experiment protocol's: stacking tasks in its held-out order
BLOCKS = 8
ITEMS = 8
CONTAINERS = 4
PREPLACED = 4  # sorting items that start in a container, as in the protocol's test scenes


# --- cells and noise ----------------------------------------------------------------------


@dataclass(frozen=True)
class Cell:
    name: str
    sigma: float
    level: float  # L: the logit of a true atom before noise
    confusion: str = ""  # "", "fig3a" or "fig3b": one confused atom in the goal


CELLS = {
    c.name: c
    for c in (
        Cell("sigma-0.5", 0.5, 3.0),
        Cell("sigma-1", 1.0, 3.0),
        Cell("sigma-2", 2.0, 3.0),
        Cell("sigma-3", 3.0, 3.0),
        Cell("sigma-4", 4.0, 3.0),
        Cell("L6-sigma-2", 2.0, 6.0),
        Cell("L6-sigma-4", 4.0, 6.0),
        Cell("fig3b", 0.5, 3.0, "fig3b"),
        Cell("fig3a", 0.5, 3.0, "fig3a"),
    )
}


def _code(text: str) -> int:
    return zlib.crc32(text.encode())


def noise_rng(domain: str, cell: Cell, task: int, draw: int) -> np.random.Generator:
    """Draw 0 is the goal's, draw k ≥ 1 the observation of iteration k: never the method's."""
    return np.random.default_rng((_code(domain), _code(cell.name), task, draw))


def noisy(truth: np.ndarray, cell: Cell, rng: np.random.Generator) -> np.ndarray:
    logits = np.where(truth > 0.5, cell.level, -cell.level) + cell.sigma * rng.standard_normal(len(truth))
    return 1.0 / (1.0 + np.exp(-logits))


# --- scenes and episodes --------------------------------------------------------------------


@dataclass(frozen=True)
class Problem:
    index: int
    name: str
    start: frozenset[str]
    goal: frozenset[str]  # the task's final state: every true atom
    success: frozenset[str]  # the relations that judge success (on / in)


@dataclass(frozen=True, eq=False)
class Scene:
    """A scene kind: its vocabulary task (grounded once), and the index maps of the loop."""

    domain: str  # "stacking" or "sorting"
    vocabulary: VocabularyTask
    column: dict[str, int]  # vocabulary atom -> column
    task_atom: np.ndarray  # int64: the task atom of each vocabulary column
    action_index: dict[str, int]

    @classmethod
    def of(cls, domain: str) -> Scene:
        from probplan_sim.symbolic import SceneDomain, load_domain

        pddl = load_domain({"stacking": "blocksworld", "sorting": "sorting"}[domain])
        vocabulary = SceneDomain(pddl, scene_objects(domain)).vocabulary()
        task = VocabularyTask.of(pddl, scene_objects(domain), vocabulary)
        task_atom = np.empty(len(vocabulary), dtype=np.int64)
        task_atom[task.columns] = np.arange(len(task.columns))
        return cls(
            domain,
            task,
            {a: j for j, a in enumerate(vocabulary)},
            task_atom,
            {a.name: i for i, a in enumerate(task.task.actions)},
        )

    def truth(self, atoms: Iterable[str]) -> np.ndarray:
        vector = np.zeros(len(self.column))
        vector[[self.column[a] for a in atoms]] = 1.0
        return vector

    def state(self, atoms: Iterable[str]) -> frozenset[int]:
        return frozenset(int(self.task_atom[self.column[a]]) for a in atoms)

    def vector(self, state: frozenset[int]) -> np.ndarray:
        vector = np.zeros(len(self.column))
        vector[self.vocabulary.columns[sorted(state)]] = 1.0
        return vector

    def execute(self, state: frozenset[int], plan: Sequence[int]) -> tuple[frozenset[int], int, bool]:
        """Attempt the plan on the true state: (state, actions attempted, a rejection)."""
        task = self.vocabulary.task
        for done, index in enumerate(plan):
            action = task.actions[index]
            if not task.applicable(state, action):
                return state, done + 1, True
            state = task.successor(state, action)
        return state, len(plan), False


def scene_objects(domain: str) -> dict[str, str]:
    if domain == "stacking":
        from probplan_sim.tasks import block_names

        return dict.fromkeys(block_names(BLOCKS), "block")
    items = {f"item_{i}": "item" for i in range(ITEMS)}
    return items | {f"container_{c}": "container" for c in range(CONTAINERS)}


def problems(domain: str, count: int) -> list[Problem]:
    return stacking_problems(count) if domain == "stacking" else sorting_problems(count)


def stacking_problems(count: int) -> list[Problem]:
    from probplan_sim.tasks import block_names, load_ntp_tasks

    tasks = load_ntp_tasks()  # the NTP set the package ships (its MIT licence beside it)
    order = np.random.default_rng(SPLIT_SEED).permutation(len(tasks))
    if count > len(tasks):
        raise SystemExit(f"the NTP file has {len(tasks)} tasks, not {count}")
    blocks = block_names(BLOCKS)
    start = frozenset({"(handempty)"} | {f"(ontable {b})" for b in blocks} | {f"(clear {b})" for b in blocks})
    out = []
    for k in range(count):
        task = tasks[order[k]]
        uppers = {u for u, _ in task.on}
        lowers = {lo for _, lo in task.on}
        goal = (
            task.goal()
            | {f"(ontable {b})" for b in blocks if b not in uppers}
            | {f"(clear {b})" for b in blocks if b not in lowers}
            | {"(handempty)"}
        )
        out.append(Problem(k, task.name, start, frozenset(goal), task.goal()))
    return out


def sorting_problems(count: int) -> list[Problem]:
    from probplan_sim.tasks import generate_sorting_task

    out = []
    for k in range(count):
        rng = np.random.default_rng((SPLIT_SEED, k))
        task = generate_sorting_task(rng, ITEMS, f"sort-{k}")
        where = {i: f"(ontable item_{i})" for i in range(ITEMS)}
        for i in rng.permutation(ITEMS)[:PREPLACED].tolist():
            where[i] = f"(in item_{i} container_{int(rng.integers(CONTAINERS))})"
        start = frozenset(where.values()) | {"(handempty)"}
        out.append(Problem(k, task.name, start, task.goal() | {"(handempty)"}, task.goal()))
    return out


def noisy_goal(scene: Scene, problem: Problem, cell: Cell) -> np.ndarray:
    """The goal distribution of an episode, with the cell's confusion, from draw 0."""
    rng = noise_rng(scene.domain, cell, problem.index, 0)
    goal = noisy(scene.truth(problem.goal), cell, rng)
    if not cell.confusion:
        return goal
    from probplan_sim.symbolic import atom_text, split_atom

    relations = sorted(problem.success)
    _, (upper, lower) = split_atom(relations[int(rng.integers(len(relations)))])
    if cell.confusion == "fig3a":
        goal[scene.column[atom_text("on" if scene.domain == "stacking" else "in", (upper, lower))]] = (
            rng.uniform(0.35, 0.49)
        )
    elif scene.domain == "stacking":
        goal[scene.column[atom_text("clear", (lower,))]] = rng.uniform(0.6, 0.9)
    else:
        others = [f"container_{c}" for c in range(CONTAINERS) if f"container_{c}" != lower]
        goal[scene.column[atom_text("in", (upper, others[int(rng.integers(len(others)))]))]] = rng.uniform(
            0.6, 0.9
        )
    return goal


# --- methods ------------------------------------------------------------------------------------

SETTINGS = PlannerSettings()


@dataclass(frozen=True)
class Answer:
    plan: tuple[int, ...] | None
    status: str
    expanded: int = 0


Method = Callable[[Scene, np.ndarray, np.ndarray, np.ndarray, np.ndarray], Answer]
"""(scene, observed belief, goal distribution, true state, true goal), per vocabulary column."""


def _indices(scene: Scene, names: tuple[str, ...] | None) -> tuple[int, ...] | None:
    return None if names is None else tuple(scene.action_index[n] for n in names)


CP_OPTIONS: dict[str, object] = {}  # --cp-option: BeliefSearchOptions fields over the loop's
API_OPTIONS: dict[str, object] = {}  # --api-option: MethodOptions fields over their defaults


def cp_method(distance: str) -> Method:
    def plan(scene, observed, goal, truth, true_goal):
        belief = dataclasses.replace(SETTINGS.belief, **(CP_OPTIONS | {"distance": distance}))
        settings = dataclasses.replace(SETTINGS, belief=belief)
        # continuous_plan's call, keeping why a search without a plan stopped (patience,
        # exhausted, limit), which continuous_plan folds into "unsolved"
        vocabulary = scene.vocabulary
        initial, distribution = vocabulary.belief(observed), vocabulary.goal(goal)
        crisp = bool(np.isin(initial, (0.0, 1.0)).all()) and distribution.is_crisp
        limits = Limits(max_expansions=settings.belief_expansions)
        result = belief_search(vocabulary.model, distribution, initial, settings.belief, limits, crisp=crisp)
        stopped = str(result.statistics.get("stopped", ""))
        if result.plan is None:
            return Answer(None, f"{result.status.value}:{stopped}", result.expanded)
        return Answer(tuple(result.plan), stopped, result.expanded)

    return plan


def sp(scene, observed, goal, truth, true_goal):
    outcome = symbolic_plan(scene.vocabulary, observed, goal, SETTINGS)
    return Answer(_indices(scene, outcome.actions), outcome.status, outcome.expanded)


def sp_rules(scene, observed, goal, truth, true_goal):
    rectify = RECTIFIERS[scene.vocabulary.task.domain_name](scene.vocabulary.vocabulary)
    return sp(scene, rectify(observed), rectify(goal), truth, true_goal)


def oracle(scene, observed, goal, truth, true_goal):
    return sp(scene, truth, true_goal, truth, true_goal)


BUILT_IN: dict[str, Method] = {
    "cp-l1": cp_method("l1"),
    "cp-kl": cp_method("kl"),
    "sp": sp,
    "sp-rules": sp_rules,
    "oracle": oracle,
}


def api_methods() -> dict[str, Method]:
    """The methods of probplan.belief.methods, when that module exists."""
    import importlib

    try:
        module = importlib.import_module("probplan.belief.methods")
    except ModuleNotFoundError as error:
        if error.name != "probplan.belief.methods":
            raise
        return {}

    def method(name: str) -> Method:
        def plan(scene, observed, goal, truth, true_goal, belief=None):
            model = scene.vocabulary.model
            belief = scene.vocabulary.belief(observed) if belief is None else belief
            options = module.MethodOptions(**API_OPTIONS)
            answer = module.plan_on_belief(model, scene.vocabulary.goal(goal), belief, name, options)
            steps = None if answer.plan is None else tuple(int(a) for a in answer.plan)
            status = str(getattr(answer.status, "value", answer.status))
            return Answer(steps, status, int(getattr(answer, "expanded", 0)))

        return plan

    plain = {(n if n not in BUILT_IN else f"{n}-api"): method(n) for n in module.METHODS}
    return plain | {f"{n}+filter": Filtered(method(n)) for n in FILTERED if n in module.METHODS}


FILTERED = ("mpv", "robust", "cp")
"""The API's methods also run with probplan.belief.filter between the looks (``NAME+filter``)."""


@dataclass
class Filtered:
    """A method that plans on the filter's posterior instead of the look alone: the filter
    fuses every look of the episode with the plans attempted in between (the executor's
    semantics: a rejected action drops the rest).  ``start`` begins an episode."""

    planner: Callable[..., Answer]
    filter: object = None

    def start(self, scene: Scene) -> None:
        from probplan.belief.filter import BeliefFilter

        self.filter = BeliefFilter(scene.vocabulary.model, stop_on_rejection=True)

    def __call__(self, scene, observed, goal, truth, true_goal):
        posterior = self.filter.observe(scene.vocabulary.belief(observed))
        answer = self.planner(scene, observed, goal, truth, true_goal, belief=posterior)
        if answer.plan:
            self.filter.attempted(answer.plan)
        return answer


# the API's methods that are built-in ones reached through plan_on_belief: available, but
# not run by default
COUNTERPARTS = {"cp": "cp-l1", "sp-api": "sp"}


def available_methods() -> dict[str, Method]:
    return BUILT_IN | api_methods()


def default_methods() -> list[str]:
    return [m for m in available_methods() if m not in COUNTERPARTS]


# --- the loop -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Episode:
    domain: str
    cell: str
    method: str
    task: int
    name: str
    success: bool
    open_loop: bool  # the first plan alone, executed on the true start
    iterations: int  # plans asked for
    stop: str  # done, no-plan, iterations
    executed: int
    rejected: int
    cpu: float  # process seconds in the planner, summed over the calls
    cpu_max: float
    statuses: str  # per call, "/"-separated
    lengths: str  # plan length per call ("-" for no plan)
    expanded: str  # per call (0 when the planner does not say)


def run_episode(scene: Scene, problem: Problem, cell: Cell, label: str, method: Method) -> Episode:
    goal = noisy_goal(scene, problem, cell)
    true_goal = scene.truth(problem.goal)
    wanted = scene.state(problem.success)
    state = scene.state(problem.start)
    open_loop = False
    executed = rejected = 0
    cpu: list[float] = []
    statuses, lengths, expanded = [], [], []
    stop = "iterations"
    if hasattr(method, "start"):
        method.start(scene)
    for iteration in range(1, MAX_ITERATIONS + 1):
        truth = scene.vector(state)
        observed = noisy(truth, cell, noise_rng(scene.domain, cell, problem.index, iteration))
        clock = time.process_time()
        answer = method(scene, observed, goal, truth, true_goal)
        cpu.append(time.process_time() - clock)
        statuses.append(answer.status)
        expanded.append(str(answer.expanded))
        lengths.append("-" if answer.plan is None else str(len(answer.plan)))
        if answer.plan is None:
            stop = "no-plan"
            break
        if not answer.plan:
            stop = "done"
            break
        state, attempted, failed = scene.execute(state, answer.plan)
        executed += attempted
        rejected += failed
        if iteration == 1:
            open_loop = wanted <= state
    return Episode(
        scene.domain,
        cell.name,
        label,
        problem.index,
        problem.name,
        wanted <= state,
        open_loop,
        len(cpu),
        stop,
        executed,
        rejected,
        sum(cpu),
        max(cpu),
        "/".join(statuses),
        "/".join(lengths),
        "/".join(expanded),
    )


# --- running, in process or over worker processes ------------------------------------------------

_WORKER: dict[str, object] = {}


def _setup(domains: Sequence[str], count: int, methods: Sequence[str]) -> None:
    every = available_methods()
    _WORKER["scenes"] = {d: Scene.of(d) for d in domains}
    _WORKER["problems"] = {d: problems(d, count) for d in domains}
    _WORKER["methods"] = {m: every[m] for m in methods}


def _work(job: tuple[str, str, int, str]) -> list[Episode]:
    domain, cell, task, suffix = job
    scene = _WORKER["scenes"][domain]
    problem = _WORKER["problems"][domain][task]
    return [
        run_episode(scene, problem, CELLS[cell], name + suffix, method)
        for name, method in _WORKER["methods"].items()
    ]


def run(args: argparse.Namespace, methods: list[str]) -> list[Episode]:
    jobs = [
        (d, c, k, args.method_suffix)
        for d in args.domains
        for c in args.cells
        for k in range(args.first, args.first + args.tasks)
    ]
    out = Path(args.out + ".csv")
    out.parent.mkdir(parents=True, exist_ok=True)
    episodes: list[Episode] = []
    start = time.monotonic()
    with out.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow([f.name for f in dataclasses.fields(Episode)])
        if args.jobs <= 1:
            _setup(args.domains, args.first + args.tasks, methods)
            results: Iterable[list[Episode]] = map(_work, jobs)
        else:
            import multiprocessing

            pool = multiprocessing.get_context("fork").Pool(
                args.jobs, _setup, (args.domains, args.first + args.tasks, methods)
            )
            results = pool.imap(_work, jobs, chunksize=1)
        for done, batch in enumerate(results, 1):
            for episode in batch:
                writer.writerow(dataclasses.astuple(episode))
            handle.flush()
            episodes += batch
            if done % 20 == 0 or done == len(jobs):
                print(
                    f"; {done}/{len(jobs)} episodes per method, {time.monotonic() - start:.0f} s",
                    file=sys.stderr,
                )
        if args.jobs > 1:
            pool.close()
            pool.join()
    return episodes


def read_csv(paths: Sequence[str]) -> list[Episode]:
    episodes = []
    types = {f.name: f.type for f in dataclasses.fields(Episode)}
    convert = {"int": int, "float": float, "bool": lambda v: v == "True", "str": str}
    for path in paths:
        with open(path, newline="") as handle:
            for row in csv.DictReader(handle):
                episodes.append(Episode(**{k: convert[types[k]](v) for k, v in row.items()}))
    return episodes


# --- the summary --------------------------------------------------------------------------------


def paired_difference(a: Sequence[bool], b: Sequence[bool]) -> tuple[float, float, float]:
    """Mean of a − b over paired outcomes, with a 95 % normal interval (the McNemar variance:
    only the discordant pairs count)."""
    n = len(a)
    gains = sum(x and not y for x, y in zip(a, b))
    losses = sum(y and not x for x, y in zip(a, b))
    d = (gains - losses) / n
    half = Z_975 * math.sqrt(max(gains + losses - (gains - losses) ** 2 / n, 0.0)) / n
    return d, d - half, d + half


def summary(episodes: Sequence[Episode], reference: str | None, command: str) -> str:
    by_cell: dict[tuple[str, str], dict[str, dict[int, Episode]]] = defaultdict(lambda: defaultdict(dict))
    methods: list[str] = []
    for e in episodes:
        by_cell[e.domain, e.cell][e.method][e.task] = e
        if e.method not in methods:
            methods.append(e.method)
    reference = reference or methods[0]
    lines = [
        "# Noise benchmark: the symbolic closed loop (benchmarks/belief_noise.py)",
        "",
        f"    {command}",
        "",
        f"Success % with a Wilson 95 % interval; Δ: paired difference to `{reference}` on the same",
        "tasks, in points, with a 95 % interval; open loop: the first plan alone reaches the goal;",
        "iterations: plans asked for (at most 5); CPU: process seconds per planning call (mean, max);",
        "ends: done / no-plan / iterations.",
        "",
        "## Overview (success %)",
        "",
        "| domain | cell | " + " | ".join(methods) + " |",
        "|---|---|" + "---:|" * len(methods),
    ]
    domains = list(dict.fromkeys(d for d, _ in by_cell))
    cells = [c for c in CELLS if any((d, c) in by_cell for d in domains)]
    for domain in domains:
        for cell in cells:
            if (domain, cell) not in by_cell:
                continue
            rates = []
            for m in methods:
                runs = by_cell[domain, cell].get(m, {})
                rates.append(f"{100 * sum(e.success for e in runs.values()) / len(runs):.1f}" if runs else "")
            lines.append(f"| {domain} | {cell} | " + " | ".join(rates) + " |")
    for domain in domains:
        for cell in cells:
            if (domain, cell) in by_cell:
                lines += [
                    "",
                    f"## {domain}, {cell}",
                    "",
                    *_cell_table(by_cell[domain, cell], methods, reference),
                ]
    return "\n".join(lines) + "\n"


def _cell_table(runs: dict[str, dict[int, Episode]], methods: list[str], reference: str) -> list[str]:
    lines = [
        "| method | n | success % [95 %] | Δ vs ref, points [95 %] | open loop % | iterations | "
        "CPU s/call (mean, max) | ends |",
        "|---|---:|---|---|---:|---:|---|---|",
    ]
    base = runs.get(reference, {})
    for m in methods:
        if m not in runs:
            continue
        episodes = list(runs[m].values())
        n, k = len(episodes), sum(e.success for e in episodes)
        low, high = wilson(k, n)
        shared = sorted(set(runs[m]) & set(base))
        if m == reference or not shared:
            delta = "—"
        else:
            d, dl, dh = paired_difference(
                [runs[m][t].success for t in shared], [base[t].success for t in shared]
            )
            delta = f"{100 * d:+.1f} [{100 * dl:+.1f}, {100 * dh:+.1f}]"
        calls = sum(e.iterations for e in episodes)
        cpu = sum(e.cpu for e in episodes) / max(calls, 1)
        ends = Counter(e.stop for e in episodes)
        lines.append(
            f"| {m} | {n} | {100 * k / n:.1f} [{100 * low:.1f}, {100 * high:.1f}] | {delta} | "
            f"{100 * sum(e.open_loop for e in episodes) / n:.1f} | {calls / n:.2f} | "
            f"{cpu:.3f}, {max(e.cpu_max for e in episodes):.2f} | "
            + " / ".join(str(ends[s]) for s in ("done", "no-plan", "iterations"))
            + " |"
        )
    return lines


# --- the command line -----------------------------------------------------------------------------


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tasks", type=int, default=200)
    parser.add_argument(
        "--first", type=int, default=0, help="the first task (to extend a run: --summarize both CSVs)"
    )
    parser.add_argument("--cells", nargs="+", default=list(CELLS), choices=list(CELLS))
    parser.add_argument(
        "--methods", nargs="+", default=None, help="default: every available method but the API's cp and sp"
    )
    parser.add_argument(
        "--domains", nargs="+", default=["stacking", "sorting"], choices=["stacking", "sorting"]
    )
    parser.add_argument("--jobs", type=int, default=1, help="worker processes over the tasks")
    parser.add_argument("--out", default=str(DEFAULT_OUT), help="PREFIX: writes PREFIX.csv and PREFIX.md")
    parser.add_argument("--reference", default=None, help="the method paired differences are taken to")
    parser.add_argument("--method-suffix", default="", help="appended to the method names in the output")
    parser.add_argument(
        "--summarize", nargs="+", default=None, metavar="CSV", help="only summarise CSVs (--methods: which)"
    )
    parser.add_argument(
        "--cp-option",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="a BeliefSearchOptions field for cp-l1 and cp-kl, e.g. patience=200 (repeatable)",
    )
    parser.add_argument(
        "--api-option",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="a MethodOptions field for the API's methods (mpv, robust, ...), e.g. goal_agenda=true",
    )
    args = parser.parse_args(argv)
    for option in args.api_option:
        name, _, value = option.partition("=")
        from probplan.belief.methods import MethodOptions

        default = getattr(MethodOptions(), name, None)
        if default is None or not isinstance(default, bool | int | float | str):
            parser.error(f"--api-option {option}: not a plain MethodOptions field")
        API_OPTIONS[name] = value == "true" if isinstance(default, bool) else type(default)(value)
    for option in args.cp_option:
        name, _, value = option.partition("=")
        default = getattr(SETTINGS.belief, name, None)
        if default is None or name == "distance":
            parser.error(f"--cp-option {option}: not a BeliefSearchOptions field (or distance)")
        CP_OPTIONS[name] = type(default)(value) if not isinstance(default, bool) else value == "true"
    command = "python benchmarks/belief_noise.py " + " ".join(sys.argv[1:] if argv is None else argv)
    if args.summarize:
        episodes = read_csv(args.summarize)
        if args.methods:  # these only, in this order
            episodes = sorted(
                (e for e in episodes if e.method in args.methods), key=lambda e: args.methods.index(e.method)
            )
    else:
        every = available_methods()
        if not api_methods():
            print("; probplan.belief.methods is not there yet: its methods are skipped", file=sys.stderr)
        methods = args.methods or default_methods()
        unknown = [m for m in methods if m not in every]
        if unknown:
            print(f"; unknown or unavailable methods {unknown}; available: {list(every)}", file=sys.stderr)
            methods = [m for m in methods if m in every]
        if not methods:
            return 2
        episodes = run(args, methods)
    reference = args.reference
    if reference is not None and args.method_suffix and not args.summarize:
        reference += args.method_suffix
    report = summary(episodes, reference, command)
    Path(args.out + ".md").write_text(report)
    print(report)
    return 0


if __name__ == "__main__":
    sys.exit(main())
