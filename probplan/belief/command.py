"""``probplan solve DOMAIN PROBLEM.json``: the belief planner, or the SP baseline.

``probplan.commands.solve`` owns the command line; it adds the options below
(:func:`add_arguments`) and hands a ``.json`` problem to :func:`run_solve`.  Without
``--discretize`` the Continuous Planner searches in belief space; with ``--discretize T``
the probabilities are thresholded into a classical problem and the discrete search plans
for it — the paper's SP baseline, which fails (exit 11) when the thresholded state or goal
is invalid.  Either way the plan is then attempted on the belief, and the ``belief`` object
of ``--json`` says how close it gets: the final distance to the goal distribution and the
probability that every goal atom takes its wanted value.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from typing import TYPE_CHECKING, Any

from probplan.belief.options import ALGORITHMS, DEFAULT_ALGORITHM, DISTANCE_NAMES, BeliefSearchOptions
from probplan.errors import InputError

if TYPE_CHECKING:  # the planner is imported when it runs: `probplan solve x.pddl` never pays
    from probplan.belief.model import BeliefModel
    from probplan.jsonproblem import BeliefProblem
    from probplan.outcome import SearchResult

_DEFAULTS = BeliefSearchOptions()


def _probability(text: str) -> float:
    value = float(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a probability in [0, 1], got {text}")
    return value


def _positive_probability(text: str) -> float:
    value = _probability(text)
    if value == 0.0:
        raise argparse.ArgumentTypeError("must be greater than 0 (0 would attempt everything)")
    return value


def _tolerance(text: str) -> float:
    value = float(text)
    if not 0.0 <= value < 1.0:
        raise argparse.ArgumentTypeError(f"expected a tolerance in [0, 1), got {text}")
    return value


def _at_least(minimum: int):
    def parse(text: str) -> int:
        value = int(text)
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected an integer ≥ {minimum}, got {text}")
        return value

    return parse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("probabilistic (.json) problems (docs/belief.md)")
    group.add_argument(
        "--discretize",
        type=_probability,
        metavar="THRESHOLD",
        help="the SP baseline: an atom is true iff p >= THRESHOLD, then classical search",
    )
    group.add_argument(
        "--distance",
        choices=DISTANCE_NAMES,
        default=_DEFAULTS.distance,
        help=f"distance of a belief to the goal distribution (default {_DEFAULTS.distance})",
    )
    group.add_argument(
        "--goal-tolerance",
        type=_tolerance,
        default=_DEFAULTS.tolerance,
        metavar="TOL",
        help=f"goal test: each goal atom within TOL of its wanted value (default {_DEFAULTS.tolerance})",
    )
    group.add_argument(
        "--min-applicability",
        type=_positive_probability,
        default=_DEFAULTS.min_applicability,
        metavar="P",
        help=f"attempt only actions at least this applicable (default {_DEFAULTS.min_applicability})",
    )
    group.add_argument(
        "--duplicate-bins",
        type=_at_least(2),
        default=_DEFAULTS.duplicate_bins,
        metavar="N",
        help="duplicate detection: beliefs with the same of N bins per atom are one node "
        f"(default {_DEFAULTS.duplicate_bins}: thresholded at 0.5)",
    )
    group.add_argument(
        "--patience",
        type=_at_least(1),
        default=_DEFAULTS.patience,
        metavar="N",
        help="soft problems: stop after N expansions without a better distance "
        f"(default {_DEFAULTS.patience})",
    )
    group.add_argument(
        "--require-goal",
        action="store_true",
        help="fail (exit 12) instead of returning the plan to the closest belief found "
        "when the goal test is never met",
    )


def run_solve(args: argparse.Namespace) -> int:
    from probplan.api import warn_requirements
    from probplan.belief.model import compile_model
    from probplan.belief.search import search
    from probplan.commands.report import StageTimes, to_stderr
    from probplan.jsonproblem import ground_json_problem, load_json_problem
    from probplan.outcome import Limits, SearchResult, Status
    from probplan.pddl.parser import load_domain

    limits = Limits.from_seconds(args.time_limit)
    times = StageTimes()
    if args.discretize is None:
        options = _options(args)  # before any work: a bad combination fails at once
    with times.stage("parse"):
        domain = load_domain(args.domain)
        problem = load_json_problem(args.problem, domain)
    warn_requirements(None if args.quiet else to_stderr(), domain)
    with times.stage("ground"):
        # the SP plan is attempted on the belief afterwards: keep every applicable action
        belief = ground_json_problem(domain, problem, prune_irrelevant=args.discretize is None)
        model = compile_model(belief.task)
    if args.discretize is not None:
        return _run_discretized(args, domain, problem, belief, model, limits, times)
    progress = None if args.quiet else to_stderr("; ")
    try:
        with times.stage("search"):
            result = search(
                model,
                belief.goal,
                belief.initial,
                options,
                limits,
                crisp=belief.is_crisp,
                progress=progress,
            )
    except MemoryError:
        result = SearchResult(Status.OUT_OF_MEMORY, statistics={"stopped": "limit"})
    report = _belief_report(model, belief, result.plan, options.distance, options.tolerance)
    report["stopped"] = result.statistics["stopped"]  # goal, patience, exhausted or limit
    return _emit(args, belief, result, times, report)


def _options(args: argparse.Namespace) -> BeliefSearchOptions:
    for option, value in (("--heuristic", args.heuristic), ("--preferred", args.preferred)):
        if value is not None:
            raise InputError(
                f"{option} is for classical search; the belief planner's heuristic is the "
                "distance to the goal distribution (--distance), or plan classically with "
                "--discretize"
            )
    if args.search is not None and args.search not in ALGORITHMS:
        raise InputError(
            f"the belief planner has no search {args.search}; it offers {', '.join(ALGORITHMS)} "
            "(or plan classically with --discretize)"
        )
    return BeliefSearchOptions(
        algorithm=args.search or DEFAULT_ALGORITHM,
        distance=args.distance,
        weight=_DEFAULTS.weight if args.weight is None else args.weight,
        tolerance=args.goal_tolerance,
        min_applicability=args.min_applicability,
        duplicate_bins=args.duplicate_bins,
        patience=args.patience,
        require_goal=args.require_goal,
    )


def _run_discretized(args, domain, problem, belief, model, limits, times) -> int:
    from probplan.ground import ground
    from probplan.search import DEFAULT_SEARCH, DEFAULT_WEIGHT
    from probplan.search import plan as classical_plan

    with times.stage("ground"):
        task = ground(domain, problem.classical(args.discretize))
    with times.stage("search"):
        result = classical_plan(
            task,
            args.search or DEFAULT_SEARCH,
            args.heuristic,
            limits,
            weight=DEFAULT_WEIGHT if args.weight is None else args.weight,
            preferred=args.preferred,
        )
    plan = None
    if result.plan is not None:  # the same actions in the belief task (absent: never applicable)
        index = {a.name: i for i, a in enumerate(belief.task.actions)}
        plan = tuple(index.get(task.actions[i].name, -1) for i in result.plan)
    report = _belief_report(model, belief, plan, args.distance, args.goal_tolerance)
    report["discretize"] = args.discretize
    return _emit(args, belief, result, times, report, task=task)


def _belief_report(
    model: BeliefModel,
    belief: BeliefProblem,
    plan: tuple[int, ...] | None,
    distance: str,
    tolerance: float,
) -> dict[str, Any]:
    """The plan attempted on the initial belief: where it ends relative to the goal."""
    import numpy as np

    goal = belief.goal
    p = belief.initial
    applicability = []
    for action in plan or ():
        app = float(model.applicability(p)[action]) if action >= 0 else 0.0
        applicability.append(app)
        if action >= 0:
            p = model.attempt(p, action, app)
    marginals = goal.marginals(p)
    violated = goal.violated(marginals, tolerance)
    return {
        "distance": distance,
        "initial_distance": float(goal.distance(belief.initial, distance)),
        "final_distance": float(goal.distance(p, distance)),
        "initial_goal_probability": float(goal.probability(belief.initial)),
        "goal_probability": float(goal.probability(p)),
        "goal_test": not violated.any(),
        "tolerance": tolerance,
        "applicability": applicability,
        # the goal atoms the goal test finds too far from their wanted value: P(atom) at the end
        "violated": {goal.atoms[i]: float(marginals[i]) for i in np.flatnonzero(violated)},
    }


def _emit(args, belief, result: SearchResult, times, report, task=None) -> int:
    from probplan.commands.report import emit

    code = emit(
        task or belief.task,
        dataclasses.replace(result, statistics={}),
        times,
        as_json=args.json,
        plan_file=args.plan_file,
        quiet=args.quiet,
        extra={"belief": report},
    )
    if not args.quiet and not args.json:
        sys.stdout.flush()  # the plan first, then what it does to the belief
        print(
            f"; belief: {report['distance']} distance {report['initial_distance']:.4f} -> "
            f"{report['final_distance']:.4f}, goal probability "
            f"{report['initial_goal_probability']:.4g} -> {report['goal_probability']:.4g}, "
            f"goal test {'passed' if report['goal_test'] else 'not passed'}",
            file=sys.stderr,
        )
    return code
