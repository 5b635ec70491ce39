"""``probplan solve DOMAIN PROBLEM``: plan for a PDDL problem, or hand a .json one to the belief planner.

A ``.pddl`` problem goes parse → ground → discrete search (probplan.search); a ``.json``
problem goes to ``probplan.commands.solve_belief.run_solve`` with the same options.  The plan goes
to stdout (and ``--plan-file``) in the IPC format, progress and statistics to stderr, or
one JSON object with ``--json`` (probplan.commands.report).

The limits hold for the whole process, parsing and grounding included:

- ``--time-limit``: the search polls a deadline, and a timer signal a moment after it
  interrupts whatever stage is still running (a long grounding, one slow heuristic
  evaluation).  Either way: status ``timeout``, exit 23.  The clock starts when the command
  starts; the interpreter's start-up before it takes a few hundredths of a second.
- ``--memory-limit``: the address space is capped (RLIMIT_AS), so an allocation beyond it
  raises MemoryError; the search catches it, frees its tables, and the run ends with
  status ``out-of-memory``, exit 22.

``--engine fd`` hands the grounded task to Fast Downward's C++ search (probplan.engines.fd,
docs/engines.md) with the time left and the memory limit; its plan is checked with the
lifted validator before it is printed, so a wrong SAS+ encoding is a bug (exit 35), never a
wrong plan.
"""

from __future__ import annotations

import argparse
import resource

from probplan.commands.report import check_plan_file, emit, to_stderr
from probplan.engines.fd_configs import CONFIGS as FD_CONFIGS
from probplan.engines.fd_configs import DEFAULT_CONFIG as FD_DEFAULT_CONFIG
from probplan.errors import InputError
from probplan.outcome import Limits, SearchResult, Status
from probplan.search import (
    DEFAULT_SEARCH,
    DEFAULT_WEIGHT,
    HEURISTIC_COSTS,
    HEURISTICS,
    SEARCHES,
    default_heuristic,
)
from probplan.search.monitor import Alarm, OutOfTime
from probplan.timing import StageTimes

_ALARM_GRACE = 0.25  # seconds past the deadline before the timer interrupts a stage
# the contract's keys in the --json object of a run that failed before a search (probplan.cli)
ENGINES = ("probplan", "fd")
_FD_OPTIONS = (("--fd-config", "fd_config"), ("--fd-search", "fd_search"), ("--fd-path", "fd_path"))
_PROBPLAN_OPTIONS = (
    ("--search", "search"),
    ("--heuristic", "heuristic"),
    ("--weight", "weight"),
    ("--preferred", "preferred"),
    ("--heuristic-costs", "heuristic_costs"),
    ("--goal-agenda", "goal_agenda"),
)
JSON_ERROR_FIELDS = {"plan": None, "cost": None, "expanded": 0, "generated": 0, "time": {}}


def _positive(kind: type):
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not value > 0:
            raise argparse.ArgumentTypeError(f"must be positive, got {text}")
        return value

    return parse


def configure(parser: argparse.ArgumentParser) -> None:
    from probplan.commands.solve_belief import add_arguments

    parser.add_argument("domain", help="the domain file (.pddl)")
    parser.add_argument("problem", help="the problem: .pddl (discrete) or .json (probabilistic)")
    parser.add_argument(
        "--search",
        choices=SEARCHES,
        help=f"the search algorithm (default {DEFAULT_SEARCH}; see docs/search.md)",
    )
    parser.add_argument(
        "--heuristic",
        choices=HEURISTICS,
        help="the heuristic (default: hff for gbfs, lazy-gbfs and wastar, lmcut for astar; "
        "bfs and ucs take none)",
    )
    parser.add_argument(
        "--weight",
        type=_positive(float),
        help=f"wastar: f = g + WEIGHT * h (default {DEFAULT_WEIGHT:g})",
    )
    parser.add_argument(
        "--preferred",
        action=argparse.BooleanOptionalAction,
        help="use hff's preferred operators (default: on for gbfs and lazy-gbfs with hff)",
    )
    parser.add_argument(
        "--heuristic-costs",
        choices=HEURISTIC_COSTS,
        help="what the heuristic counts: the actions' costs, or 1 per action "
        "(default: unit for gbfs and lazy-gbfs, task for the others)",
    )
    parser.add_argument(
        "--goal-agenda",
        action=argparse.BooleanOptionalAction,
        help="search for the goal atoms layer by layer in their reasonable order, falling back "
        "to one search (default: off for PDDL problems, on for belief problems; docs/search.md)",
    )
    parser.add_argument(
        "--engine",
        choices=ENGINES,
        default=ENGINES[0],
        help="the search engine: probplan's own (default) or Fast Downward's C++ search on "
        "probplan's grounding (needs the [fd] extra; docs/engines.md)",
    )
    parser.add_argument(
        "--fd-config",
        choices=tuple(FD_CONFIGS),
        help=f"--engine fd: the search configuration (default {FD_DEFAULT_CONFIG})",
    )
    parser.add_argument(
        "--fd-search", metavar="STRING", help="--engine fd: a raw Fast Downward search string"
    )
    parser.add_argument("--fd-path", metavar="PATH", help="--engine fd: Fast Downward's 'downward' binary")
    parser.add_argument("--time-limit", type=_positive(float), metavar="SECONDS")
    parser.add_argument("--memory-limit", type=_positive(int), metavar="MB")
    parser.add_argument("--plan-file", metavar="PATH", help="also write the plan to PATH")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument("--quiet", action="store_true", help="no progress, statistics or warnings on stderr")
    classical = {action.dest for action in parser._actions}
    add_arguments(parser)
    # the belief planner's options, so that a .pddl problem can refuse them by name
    belief = [(a.option_strings[0], a.dest, a.default) for a in parser._actions if a.dest not in classical]
    parser.set_defaults(belief_options=tuple(belief))


def _refuse_belief_options(args: argparse.Namespace) -> None:
    given = [option for option, dest, default in args.belief_options if getattr(args, dest) != default]
    if given:
        verb = "applies" if len(given) == 1 else "apply"
        raise InputError(
            f"{' and '.join(given)} {verb} to probabilistic (.json) problems only, and "
            f"'{args.problem}' is a PDDL problem (docs/belief.md describes the .json format)"
        )


def _check_engine_options(args: argparse.Namespace) -> None:
    """The options of the other engine are an input error naming them, not ignored."""
    other = _PROBPLAN_OPTIONS if args.engine == "fd" else _FD_OPTIONS
    given = [option for option, dest in other if getattr(args, dest) is not None]
    if given:
        verb = "applies" if len(given) == 1 else "apply"
        owner = "probplan" if args.engine == "fd" else "fd"
        raise InputError(f"{' and '.join(given)} {verb} to --engine {owner} only")
    if args.engine == "fd" and args.fd_config and args.fd_search:
        raise InputError("--fd-config and --fd-search name the search twice; give one")


def run(args: argparse.Namespace) -> int:
    _check_engine_options(args)
    if args.plan_file:  # before the search: its plan must not be lost to a bad path
        check_plan_file(args.plan_file)
    if args.engine == "fd":  # before the parse: a missing engine is exit 34 at once
        from probplan.engines.fd import find_downward

        find_downward(args.fd_path)
    if not args.problem.lower().endswith(".json"):
        _refuse_belief_options(args)
    if args.memory_limit is not None:
        _limit_memory(args.memory_limit)
    limits = Limits()
    times = StageTimes()
    task = None
    alarm = Alarm()
    try:
        if args.time_limit is not None:
            limits = Limits.from_seconds(args.time_limit)
            alarm.start(args.time_limit + _ALARM_GRACE)
        if args.problem.lower().endswith(".json"):
            from probplan.commands.solve_belief import run_solve

            code = run_solve(args)
            alarm.disarm()
            return code
        solve = _solve_fd if args.engine == "fd" else _solve_pddl
        task, result = solve(args, limits, times)
        alarm.disarm()
    except OutOfTime:
        result = SearchResult(Status.TIMEOUT)
    finally:
        alarm.stop()
    return emit(task, result, times, as_json=args.json, plan_file=args.plan_file, quiet=args.quiet)


def _solve_pddl(args: argparse.Namespace, limits: Limits, times: StageTimes):
    from probplan import api
    from probplan.search import plan

    progress = None if args.quiet else to_stderr("; ")
    task = api.load_task(args.domain, args.problem, times=times, warn=None if args.quiet else to_stderr())
    search = args.search or DEFAULT_SEARCH
    heuristic = args.heuristic or default_heuristic(search)
    if progress:
        progress(
            f"{task.num_atoms} atoms, {len(task.actions)} actions, {len(task.axioms)} axioms; "
            f"search {search}" + (f" with {heuristic}" if heuristic else "")
        )
    with times.stage("search"):
        result = plan(
            task,
            search,
            args.heuristic,
            limits,
            weight=args.weight or DEFAULT_WEIGHT,
            preferred=args.preferred,
            heuristic_costs=args.heuristic_costs,
            goal_agenda=bool(args.goal_agenda),
            progress=progress,
        )
    return task, result


def _solve_fd(args: argparse.Namespace, limits: Limits, times: StageTimes):
    from probplan import api
    from probplan.engines import fd

    quiet = args.quiet
    with times.stage("parse"):
        domain, problem = api.load(args.domain, args.problem)
    api.warn_requirements(None if quiet else to_stderr(), domain, problem)
    with times.stage("ground"):
        task = api.ground(domain, problem)
    config = args.fd_config or FD_DEFAULT_CONFIG
    if not quiet:
        what = f"--fd-search {args.fd_search}" if args.fd_search else config
        to_stderr("; ")(
            f"{task.num_atoms} atoms, {len(task.actions)} actions, {len(task.axioms)} axioms; "
            f"Fast Downward {what}"
        )
    result = fd.plan(
        task,
        config,
        search=args.fd_search,
        limits=limits,
        memory_limit_mb=args.memory_limit,
        downward=args.fd_path,
        log=None if quiet else to_stderr(),
        times=times,
        check=False,  # the lifted validator checks it below
    )
    if result.plan is not None:
        with times.stage("validate"):
            check = api.validate(domain, problem, [task.actions[i].name for i in result.plan])
        if not check.valid or check.cost != result.cost:
            raise RuntimeError(f"Fast Downward's plan fails the lifted validator: {check.reason}")
    return task, result


def _limit_memory(megabytes: int) -> None:
    _, hard = resource.getrlimit(resource.RLIMIT_AS)
    limit = megabytes << 20
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
