"""``probplan solve DOMAIN PROBLEM.json``: plan on a belief, with one of four methods.

``probplan.commands.solve`` owns the command line; it adds the options below
(:func:`add_arguments`) and hands a ``.json`` problem to :func:`run_solve`.  ``--method``
picks the planner (probplan/belief/methods.py): ``mpv`` (the default: decode the most
probable valid state and goal, plan classically), ``robust`` (the most successful of the
plans for the most probable readings), ``cp`` (the paper's Continuous Planner) or ``sp``
(the paper's baseline: threshold, then plan classically; ``--discretize T`` is SP at
threshold T).  Whatever the method, the plan is then attempted on the belief, and the
``belief`` object of ``--json`` says how close it gets (the final distance to the goal
distribution, the goal test) and how likely it is to succeed (the fraction of valid states
drawn from the belief from which it reaches the most probable valid goal).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from typing import TYPE_CHECKING, Any

from probplan.belief.options import (
    ALGORITHMS,
    DEFAULT_ALGORITHM,
    DEFAULT_METHOD,
    DISTANCE_NAMES,
    METHODS,
    BeliefSearchOptions,
)
from probplan.errors import InputError

if TYPE_CHECKING:  # the planner is imported when it runs: `probplan solve x.pddl` never pays
    from probplan.belief.methods import MethodOptions
    from probplan.belief.model import BeliefModel
    from probplan.jsonproblem import BeliefProblem
    from probplan.outcome import SearchResult

_DEFAULTS = BeliefSearchOptions()


class _METHOD_DEFAULTS:  # probplan.belief.methods.MethodOptions's, without importing numpy
    samples = 32
    readings = 32
    candidates = 4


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
        "--method",
        choices=METHODS,
        default=None,
        help=f"how to plan on the belief (default {DEFAULT_METHOD}): mpv decodes the most probable "
        "valid state and goal and plans classically, robust keeps the most successful of the plans "
        "for the most probable readings, cp is the paper's Continuous Planner, sp thresholds at 0.5",
    )
    group.add_argument(
        "--samples",
        type=_at_least(0),
        default=_METHOD_DEFAULTS.samples,
        metavar="N",
        help="valid states drawn from the belief to estimate a plan's success probability "
        f"(default {_METHOD_DEFAULTS.samples}; 0: none)",
    )
    group.add_argument(
        "--readings",
        type=_at_least(1),
        default=_METHOD_DEFAULTS.readings,
        metavar="K",
        help="mpv, robust: most probable valid readings tried when a goal cannot be reached "
        f"(default {_METHOD_DEFAULTS.readings})",
    )
    group.add_argument(
        "--candidates",
        type=_at_least(1),
        default=_METHOD_DEFAULTS.candidates,
        metavar="K",
        help=f"robust: plans compared (default {_METHOD_DEFAULTS.candidates})",
    )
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
    from probplan.api import load_belief
    from probplan.belief.model import compile_model
    from probplan.commands.report import to_stderr
    from probplan.outcome import Limits
    from probplan.timing import StageTimes

    limits = Limits.from_seconds(args.time_limit)
    times = StageTimes()
    method = _method(args)
    options = _method_options(args, method)  # before any work: a bad combination fails at once
    # the SP plan is attempted on the belief afterwards: keep every applicable action
    loaded = load_belief(
        args.domain,
        args.problem,
        times=times,
        prune_irrelevant=method != "sp",
        warn=None if args.quiet else to_stderr(),
    )
    domain, problem, belief = loaded.domain, loaded.problem, loaded.belief
    with times.stage("ground"):
        model = compile_model(belief.task)
    if method == "sp":
        threshold = 0.5 if args.discretize is None else args.discretize
        return _run_discretized(args, threshold, domain, problem, belief, model, options, limits, times)
    return _run_method(args, method, belief, model, options, limits, times)


def _method(args: argparse.Namespace) -> str:
    if args.discretize is not None:
        if args.method not in (None, "sp"):
            raise InputError(
                f"--discretize is the sp method's threshold; it does not apply to --method {args.method}"
            )
        return "sp"
    return args.method or DEFAULT_METHOD


def _method_options(args: argparse.Namespace, method: str) -> MethodOptions:
    from probplan.belief.methods import MethodOptions
    from probplan.search import DEFAULT_SEARCH, SEARCHES

    if method == "cp":
        if args.engine == "fd":
            raise InputError(
                "--engine fd is a classical search: it plans for --method mpv, robust and sp "
                "(cp searches on beliefs)"
            )
        return MethodOptions(belief_search=_options(args), samples=args.samples)
    if args.search is not None and args.search not in SEARCHES:
        raise InputError(
            f"--method {method} plans classically: no search {args.search}; it offers {', '.join(SEARCHES)}"
        )
    return MethodOptions(
        classical_search=args.search or DEFAULT_SEARCH,
        classical_heuristic=args.heuristic,
        readings=args.readings,
        candidates=args.candidates,
        samples=args.samples,
        classical_engine=args.engine,
        fd_config=args.fd_config,
        fd_search=args.fd_search,
        fd_path=args.fd_path,
        goal_agenda=MethodOptions.goal_agenda if args.goal_agenda is None else args.goal_agenda,
    )


def _run_method(args, method, belief, model, options, limits, times) -> int:
    from probplan.belief.methods import plan_on_belief
    from probplan.commands.report import to_stderr
    from probplan.outcome import SearchResult, Status

    progress = None if args.quiet else to_stderr("; ")
    try:
        with times.stage("search"):
            answer = plan_on_belief(
                model, belief.goal, belief.initial, method, options, limits, progress=progress
            )
    except MemoryError:
        result = SearchResult(Status.OUT_OF_MEMORY)
        return _emit(args, belief, result, times, {"method": method, "reason": "out of memory"})
    result = SearchResult(
        Status(answer.status),
        answer.plan,
        None if answer.plan is None else int(model.costs[list(answer.plan)].sum()),
        answer.expanded,
        answer.generated,
    )
    report: dict[str, Any] = {"method": method, "reason": answer.reason}
    search = options.belief_search
    figures = _belief_report(model, belief, answer.plan, search.distance, search.tolerance)
    if answer.plan is None:  # where the belief starts; nothing was attempted
        figures = {k: v for k, v in figures.items() if k.startswith("initial_") or k == "distance"}
    report |= figures
    report["success_probability"] = answer.success_probability
    report["samples"] = options.samples
    if answer.reading is not None:
        report["reading"] = _reading_report(belief, answer.reading)
    if "stopped" in answer.statistics:
        report["stopped"] = answer.statistics["stopped"]  # cp: goal, patience, exhausted or limit
    return _emit(args, belief, result, times, report)


def _reading_report(belief: BeliefProblem, reading) -> dict[str, Any]:
    """The decoded pair: the state's true atoms, the goal's wanted values."""
    import numpy as np

    goal = belief.goal
    return {
        "state": list(reading.state_atoms(belief.task)),
        "goal": {goal.atoms[j]: bool(reading.goal[j]) for j in range(len(goal.atoms))},
        "log_probability": reading.log_probability,
        "goal_changed": [goal.atoms[j] for j in np.flatnonzero(reading.goal != goal.wanted)],
    }


def _options(args: argparse.Namespace) -> BeliefSearchOptions:
    classical_only = (
        ("--heuristic", args.heuristic),
        ("--preferred", args.preferred),
        ("--goal-agenda", args.goal_agenda),
    )
    for option, value in classical_only:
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


def _run_discretized(args, threshold, domain, problem, belief, model, options, limits, times) -> int:
    import numpy as np

    from probplan.belief.decode import broken_groups
    from probplan.belief.methods import describe_broken, fd_search
    from probplan.ground import ground
    from probplan.search import DEFAULT_SEARCH, DEFAULT_WEIGHT
    from probplan.search import plan as classical_plan

    with times.stage("ground"):
        task = ground(domain, problem.classical(threshold))
    with times.stage("search"):
        if options.classical_engine == "fd":
            result = fd_search(task, options, limits)
        else:
            result = classical_plan(
                task,
                args.search or DEFAULT_SEARCH,
                args.heuristic,
                limits,
                weight=DEFAULT_WEIGHT if args.weight is None else args.weight,
                preferred=args.preferred,
                goal_agenda=options.goal_agenda,
            )
    plan = None
    if result.plan is not None:  # the same actions in the belief task (absent: never applicable)
        index = {a.name: i for i, a in enumerate(belief.task.actions)}
        plan = tuple(index.get(task.actions[i].name, -1) for i in result.plan)
    report: dict[str, Any] = {"method": "sp", "discretize": threshold}
    goal = belief.goal
    wanted = np.zeros(belief.task.num_basic, dtype=bool)
    inside = goal.index >= 0
    wanted[goal.index[inside][goal.target[inside] >= threshold]] = True
    broken = broken_groups(belief.task, wanted)
    if plan is None:
        report["reason"] = (
            "the thresholded goal " + describe_broken(belief.task, broken[0], wanted)
            if broken
            else f"no plan for the thresholded problem ({result.status.value})"
        )
    else:
        report["reason"] = "a plan for the thresholded problem"
        report |= _belief_report(model, belief, plan, args.distance, args.goal_tolerance)
        report["success_probability"] = _success(model, belief, plan, options)
        report["samples"] = options.samples
    return _emit(args, belief, result, times, report, task=task)


def _success(model, belief, plan, options) -> float | None:
    """The success probability of a plan found without decoding (None without HiGHS)."""
    from probplan.belief.methods import estimated_success
    from probplan.errors import UnsupportedFeature

    try:
        return estimated_success(model, belief.goal, belief.initial, plan, options)
    except UnsupportedFeature:
        return None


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
    applicability, beliefs = model.trajectory(belief.initial, plan or ())
    p = beliefs[-1] if beliefs else belief.initial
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
        for line in _summary(report):
            print(line, file=sys.stderr)
    return code


def _summary(report: dict[str, Any]) -> list[str]:
    """The ``; belief: ...`` lines of the plain output (docs/belief.md)."""
    lines = [f"; belief: method {report['method']}: {report['reason']}"]
    if "final_distance" in report:
        lines.append(
            f"; belief: {report['distance']} distance {report['initial_distance']:.4f} -> "
            f"{report['final_distance']:.4f}, goal probability "
            f"{report['initial_goal_probability']:.4g} -> {report['goal_probability']:.4g}, "
            f"goal test {'passed' if report['goal_test'] else 'not passed'}"
        )
        if report["violated"]:
            atoms = ", ".join(f"{atom} {p:.2f}" for atom, p in list(report["violated"].items())[:8])
            more = len(report["violated"]) - 8
            lines.append(
                f"; belief: goal atoms off their wanted value: {atoms}"
                + (f" and {more} more" if more > 0 else "")
            )
    success = report.get("success_probability")
    if success is not None:
        lines.append(
            f"; belief: success probability {success:.2f} (from {report['samples']} valid states "
            "drawn from the belief, to the most probable valid goal)"
        )
    changed = report.get("reading", {}).get("goal_changed")
    if changed:
        lines.append(
            f"; belief: the decoded goal corrects {', '.join(changed[:8])}"
            + (" ..." if len(changed) > 8 else "")
        )
    return lines
