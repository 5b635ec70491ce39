"""The belief planner's methods: plan on a belief and a goal distribution, four ways.

- ``cp``: the paper's Continuous Planner, search on beliefs towards the goal distribution
  (probplan.belief.search); its answer is ``solved`` when the goal test passes on the
  attempted belief and ``closest`` (the plan to the closest belief found) otherwise.
- ``sp``: the paper's baseline: threshold the belief and the goal, plan classically.
- ``mpv``: decode the most probable valid pair (state, goal) (probplan.belief.decode), plan
  classically from the state to the goal; when the goal cannot be reached (proved, or not
  found within the budget), the next most probable pair, up to ``readings`` pairs.
- ``robust``: plan for each of the ``candidates`` most probable reachable pairs, then keep
  the plan most likely to reach the goal under the belief: the fraction of ``samples``
  valid states drawn from the belief from which executing the plan, with attempt
  semantics (an inapplicable action changes nothing), ends in the goal of the most
  probable reachable pair.

Every answer carries that success probability for its plan (``success_probability``: the
plan judged on the most probable valid goal, from the same drawn states for every method,
when ``samples`` > 0).  Why the default is
what it is: docs/belief.md, with the benchmark's numbers.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from probplan.belief.decode import Decoder, Reading, broken_groups, valid_actions
from probplan.belief.goal import GoalDistribution
from probplan.belief.model import BeliefModel
from probplan.belief.options import DEFAULT_METHOD, METHODS, BeliefSearchOptions
from probplan.belief.search import search as belief_search
from probplan.outcome import Limits, Status
from probplan.task import InvariantGroup, Task

THRESHOLD = 0.5
CLASSICAL_ENGINES = ("probplan", "fd")  # the classical search of sp, mpv and robust


@dataclass(frozen=True)
class MethodOptions:
    """What every method may read; each reads only its own part."""

    belief_search: BeliefSearchOptions = BeliefSearchOptions()  # cp
    threshold: float = THRESHOLD  # sp
    classical_search: str = "lazy-gbfs"  # sp, mpv, robust
    classical_heuristic: str | None = None  # None: the search's default (hFF)
    plan_expansions: int = 20000  # per classical plan: beyond it, that pair counts as unreachable
    classical_engine: str = "probplan"  # or "fd": Fast Downward's search (probplan.engines.fd)
    fd_config: str | None = None  # fd: a named configuration (None: the engine's default)
    fd_search: str | None = None  # fd: a raw search string instead
    fd_path: str | None = None  # fd: the 'downward' binary (None: the extra's, or PATH's)
    fd_seconds: float = 60.0  # fd: per most probable pair (the next ones an eighth each)
    readings: int = 32  # mpv and robust: most probable pairs tried before giving up
    candidates: int = 4  # robust: reachable pairs planned for and compared
    samples: int = 32  # valid pairs drawn to estimate success probabilities (0: none)
    seed: int = 0  # of the draws: the same problem gives the same answer
    goal_cuts: bool = True  # mpv, robust: a goal not reached within the expansion budget is not read again
    # sp, mpv, robust with probplan's search: reach the goal atoms layer by layer in their
    # reasonable order (probplan.search.agenda).  It plans random 64-block towers in seconds
    # where one search of the whole goal finds nothing in a minute, and is as successful on
    # the 8-block noise benchmark (docs/belief.md)
    goal_agenda: bool = True


@dataclass(frozen=True)
class BeliefAnswer:
    """A method's plan (indices into the task's actions; None: no plan) and why."""

    method: str
    plan: tuple[int, ...] | None
    status: str  # solved, closest, unsolvable, unsolved, timeout, out-of-memory
    reason: str = ""  # a sentence on what the status rests on
    reading: Reading | None = None  # mpv and robust: the decoded pair the plan is for
    success_probability: float | None = None
    expanded: int = 0
    generated: int = 0
    statistics: dict[str, Any] = field(default_factory=dict)


def plan_on_belief(
    model: BeliefModel,
    goal: GoalDistribution,
    initial: np.ndarray,
    method: str = DEFAULT_METHOD,
    options: MethodOptions = MethodOptions(),
    limits: Limits = Limits(),
    *,
    progress: Callable[[str], None] | None = None,
) -> BeliefAnswer:
    """Plan with ``method`` from the belief ``initial`` towards ``goal`` (see the module doc)."""
    if method not in METHODS:
        raise ValueError(f"unknown belief method {method!r}; expected one of {', '.join(METHODS)}")
    if options.classical_engine not in CLASSICAL_ENGINES:
        raise ValueError(
            f"unknown classical engine {options.classical_engine!r}; "
            f"expected one of {', '.join(CLASSICAL_ENGINES)}"
        )
    initial = np.asarray(initial, dtype=np.float64)
    answer = _PLANNERS[method](model, goal, initial, options, limits, progress)
    if answer.plan is not None and options.samples > 0 and answer.success_probability is None:
        success = estimated_success(model, goal, initial, answer.plan, options)
        answer = dataclasses.replace(answer, success_probability=success)
    return answer


def estimated_success(
    model: BeliefModel,
    goal: GoalDistribution,
    initial: np.ndarray,
    plan: tuple[int, ...],
    options: MethodOptions,
) -> float | None:
    """The share of ``options.samples`` valid states drawn from the belief from which the
    attempted plan reaches the most probable valid goal (None when ``samples`` is 0)."""
    if options.samples <= 0:
        return None
    decoder = Decoder(model.task, initial, goal)
    target = goal_literals(model.task, goal, decoder.best().goal)
    return success_probability(model.task, plan, _draws(decoder, options), target)


# --- the methods -----------------------------------------------------------------------------


def _cp(model, goal, initial, options, limits, progress) -> BeliefAnswer:
    crisp = bool(np.isin(initial, (0.0, 1.0)).all()) and goal.is_crisp
    result = belief_search(
        model, goal, initial, options.belief_search, limits, crisp=crisp, progress=progress
    )
    stats = result.statistics
    common = {"expanded": result.expanded, "generated": result.generated, "statistics": dict(stats)}
    if result.plan is None:
        return BeliefAnswer(
            "cp", None, result.status.value, _cp_failure(model, initial, options, stats), **common
        )
    if stats.get("goal_reached"):
        return BeliefAnswer(
            "cp", result.plan, "solved", "the goal test passes on the attempted belief", **common
        )
    return BeliefAnswer(
        "cp",
        result.plan,
        "closest",
        f"the goal test is not met; the plan leads to the closest belief found ({stats.get('stopped')})",
        **common,
    )


def _cp_failure(model: BeliefModel, initial: np.ndarray, options: MethodOptions, stats: dict) -> str:
    if stats.get("stopped") == "limit":
        return "the search reached its limit before it found a plan"
    app = model.applicability(initial)
    floor = options.belief_search.min_applicability
    if len(app) and app.max() < floor:
        best = int(app.argmax())
        return (
            f"no action reaches --min-applicability {floor:g}: the most applicable, "
            f"{model.task.actions[best].name}, has {app[best]:.3g}"
        )
    if options.belief_search.require_goal:
        return "no plan passes the goal test (--require-goal)"
    return "no attempt brings the belief closer to the goal distribution"


def _sp(model, goal, initial, options, limits, progress) -> BeliefAnswer:
    task = model.task
    state = initial >= options.threshold
    wanted = np.zeros(task.num_basic, dtype=bool)
    inside = goal.index >= 0
    wanted[goal.index[inside][goal.target[inside] >= options.threshold]] = True
    broken = broken_groups(task, wanted)
    if broken and not broken_groups(task, state):
        return BeliefAnswer(
            "sp", None, "unsolvable", "the thresholded goal " + describe_broken(task, broken[0], wanted)
        )
    classical = _classical(task, state, tuple(np.flatnonzero(wanted).tolist()), ())
    result = _classical_plan(classical, options, limits, progress)
    if result.plan is None:
        return BeliefAnswer(
            "sp", None, result.status.value, _classical_failure(result), expanded=result.expanded
        )
    return BeliefAnswer(
        "sp", result.plan, "solved", "a plan for the thresholded problem", expanded=result.expanded
    )


def _mpv(model, goal, initial, options, limits, progress) -> BeliefAnswer:
    decoder = Decoder(model.task, initial, goal)
    for tried, reading, result in _reachable(decoder, model.task, goal, options, limits, progress):
        if result is None:
            return _no_reading(tried, options)
        if result.status is Status.TIMEOUT:
            return BeliefAnswer("mpv", None, "timeout", "out of time while planning for the decoded pairs")
        return BeliefAnswer(
            "mpv",
            result.plan,
            "solved",
            _reading_reason(tried),
            reading,
            None,
            result.expanded,
            statistics={"readings_tried": tried},
        )
    raise AssertionError("unreachable")


def _robust(model, goal, initial, options, limits, progress) -> BeliefAnswer:
    task = model.task
    decoder = Decoder(task, initial, goal)
    candidates: list[tuple[Reading, tuple[int, ...], int]] = []
    tried = 0
    for tried, reading, result in _reachable(decoder, task, goal, options, limits, progress):
        if result is None or result.status is Status.TIMEOUT:
            break
        if all(plan != result.plan for _, plan, _ in candidates):
            candidates.append((reading, result.plan, tried))
        if len(candidates) >= options.candidates:
            break
    if not candidates:
        if limits.expired():
            return BeliefAnswer("robust", None, "timeout", "out of time while planning for the decoded pairs")
        return _no_reading(tried, options, "robust")
    # every plan is judged on the goal of the most probable reachable pair
    target = goal_literals(task, goal, candidates[0][0].goal)
    states = _draws(decoder, options)
    outcomes = [successes(task, plan, states, target) for _, plan, _ in candidates]
    scores = [float(o.mean()) if len(o) else float("nan") for o in outcomes]
    best = _most_successful(outcomes)
    reading, plan, which = candidates[best]
    return BeliefAnswer(
        "robust",
        plan,
        "solved",
        f"the most successful of {len(candidates)} plans for the most probable valid readings "
        f"(reading {which})",
        reading,
        scores[best] if states else None,
        statistics={"readings_tried": tried, "candidate_success": scores},
    )


_PLANNERS = {"cp": _cp, "sp": _sp, "mpv": _mpv, "robust": _robust}


# --- classical planning on a decoded pair ------------------------------------------------------


def goal_literals(
    task: Task, goal: GoalDistribution, values: np.ndarray
) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """The classical goal of a goal reading: its true atoms, and its false atoms that no
    true atom of one of their invariant groups already rules out (in the task only)."""
    inside = goal.index >= 0
    atoms, wanted = goal.index[inside], values[inside]
    positive = set(atoms[wanted].tolist())
    excluded = set()
    for group in task.invariants:
        if positive.intersection(group.atoms):
            excluded.update(group.atoms)
    negative = sorted(set(atoms[~wanted].tolist()) - excluded)
    return tuple(sorted(positive)), tuple(negative)


@dataclass(frozen=True, eq=False)
class _Classical:
    """A decoded pair as a classical task: the actions that can apply in a valid state only
    (a precondition with two atoms of one invariant group never holds, e.g. (stack b0 b0)),
    so that a goal no valid state sequence reaches is a relaxed dead end at once."""

    task: Task
    actions: tuple[int, ...]  # the index in the belief task of each kept action


def _classical(
    task: Task, state: np.ndarray, goal_pos: tuple[int, ...], goal_neg: tuple[int, ...]
) -> _Classical:
    kept = valid_actions(task)
    return _Classical(
        dataclasses.replace(
            task,
            init=frozenset(np.flatnonzero(state).tolist()),
            goal_pos=goal_pos,
            goal_neg=goal_neg,
            actions=tuple(task.actions[i] for i in kept),
            # a decoded state obeys the invariants, and so does every state reached from it
            mutex_groups=tuple(g.atoms for g in task.invariants if len(g.atoms) > 1) or task.mutex_groups,
        ),
        kept,
    )


def _classical_plan(problem: _Classical, options: MethodOptions, limits: Limits, progress):
    if options.classical_engine == "fd":
        result = fd_search(problem.task, options, limits, options.fd_seconds)
    else:
        from probplan.search import plan as classical_plan

        budget = Limits(limits.deadline, options.plan_expansions)
        result = classical_plan(
            problem.task,
            options.classical_search,
            options.classical_heuristic,
            budget,
            goal_agenda=options.goal_agenda,
            progress=progress,
        )
    if result.plan is None:
        return result
    return dataclasses.replace(result, plan=tuple(problem.actions[i] for i in result.plan))


def fd_search(task: Task, options: MethodOptions, limits: Limits, seconds: float | None = None):
    """Fast Downward's search (options.fd_*) on a classical task, within ``seconds`` if
    given (its budget is time: FD counts no expansions for us); out of that budget is
    "unsolved", as a spent expansion budget is, and only ``limits`` make a timeout."""
    from probplan.engines import fd

    own = None if seconds is None else time.monotonic() + seconds
    if own is not None and limits.deadline is not None and own >= limits.deadline:
        own = None  # the caller's limit comes first
    budget = Limits(limits.deadline if own is None else own)
    config = options.fd_config or fd.DEFAULT_CONFIG
    result = fd.plan(task, config, search=options.fd_search, limits=budget, downward=options.fd_path)
    if result.status is Status.TIMEOUT and own is not None:
        return dataclasses.replace(result, status=Status.UNSOLVED)
    return result


def _reachable(decoder: Decoder, task: Task, goal: GoalDistribution, options, limits, progress):
    """(readings tried, reading, plan result) for each decoded pair whose goal is reached,
    most probable first; (tried, None, None) once ``options.readings`` pairs failed.

    Invariants cannot say everything — a cycle of (on ...) atoms breaks none — so a pair
    may be unreachable without proof (a goal with a cycle), or proved so at once (a state
    with one: nothing in it is clear, a relaxed dead end).  The most probable pair gets the
    whole budget; the next ones an eighth of it each (at least 1000 expansions), or, once a
    pair was planned for, ten times its expansions; all of them together at most twice the
    budget.  With Fast Downward's search (``classical_engine="fd"``) the budget is
    ``fd_seconds`` per most probable pair, an eighth of it for each next one.

    A pair proved unreachable (a relaxed dead end, an exhausted space) is passed over as a
    pair; one whose search ran out of budget without a proof (``goal_cuts``) is taken to
    have the wrong goal, and no later reading reads that goal again.  The budget is far
    above what a valid pair of the benchmarks needs, and the next most probable pairs of a
    wrong goal differ from it in the state alone: with pair cuts only, a goal read with a
    cycle took all 32 readings (stacking at σ = 3: 11 % of the decoded goals).  Fast
    Downward's budget is time, which a loaded machine shortens: its running out says
    nothing of the goal, so it cuts the pair only."""
    goal_cuts = options.goal_cuts and options.classical_engine == "probplan"
    tried = 0
    spent = 0.0  # in budgets: expansions over plan_expansions, or FD's seconds over fd_seconds
    share = max(1000, options.plan_expansions // 8)
    budget = options
    for reading in decoder.readings():
        if tried >= options.readings or spent >= 2.0:
            break
        tried += 1
        goal_pos, goal_neg = goal_literals(task, goal, reading.goal)
        clock = time.monotonic()
        result = _classical_plan(_classical(task, reading.state, goal_pos, goal_neg), budget, limits, None)
        if options.classical_engine == "fd":
            spent += (time.monotonic() - clock) / options.fd_seconds
        else:
            spent += result.expanded / options.plan_expansions
        if progress is not None:
            found = "no plan" if result.plan is None else f"a plan of {len(result.plan)} steps"
            progress(
                f"reading {tried} (log probability {reading.log_probability:.2f}): {found}, "
                f"{result.expanded} expansions"
            )
        if result.plan is not None or result.status is Status.TIMEOUT:
            yield tried, reading, result
            share = min(share, max(1000, 10 * result.expanded))
        elif result.status is Status.UNSOLVED and goal_cuts:
            decoder.exclude_goal(reading)
        budget = dataclasses.replace(options, plan_expansions=share, fd_seconds=options.fd_seconds / 8)
    yield tried, None, None


def _reading_reason(tried: int) -> str:
    if tried == 1:
        return "a plan for the most probable valid reading of the belief and goal"
    return (
        f"a plan for the valid reading {tried} in order of probability "
        f"(no plan found for the {tried - 1} more probable within the budget)"
    )


def _no_reading(tried: int, options: MethodOptions, method: str = "mpv") -> BeliefAnswer:
    return BeliefAnswer(
        method,
        None,
        "unsolved",
        f"the goal of none of the {tried} most probable valid readings was reached within "
        f"{options.plan_expansions} expansions each",
    )


def _classical_failure(result) -> str:
    if result.status is Status.UNSOLVABLE:
        return "the thresholded goal is unreachable from the thresholded state"
    return f"no plan for the thresholded problem ({result.status.value})"


def describe_broken(task: Task, group: InvariantGroup, atoms: np.ndarray) -> str:
    """'holds (clear a) and (on e a), but no valid state holds two of {…}' for the true
    ``atoms`` (a bool vector) and a group they break."""
    held = " and ".join(task.atoms[a] for a in group.atoms if atoms[a])
    members = ", ".join(task.atoms[a] for a in group.atoms)
    return f"holds {held}, but no valid state holds two of {{{members}}} (an invariant of the domain)"


# --- success probability ---------------------------------------------------------------------


def _draws(decoder: Decoder, options: MethodOptions) -> list[np.ndarray]:
    """Valid states drawn from the belief (the states of perturb-and-MAP pairs)."""
    if options.samples <= 0:
        return []
    return decoder.state_samples(options.samples, np.random.default_rng(options.seed))


def executed(task: Task, plan: tuple[int, ...], state: int) -> int:
    """The state (a bitset) after attempting the plan's actions in turn: an action whose
    precondition fails changes nothing (the executor rejects it) and the next is tried."""
    bits = task.bits
    for a in plan:
        if state & bits.pre_pos[a] != bits.pre_pos[a] or state & bits.pre_neg[a]:
            continue
        added, deleted = bits.add[a], bits.delete[a]
        for cpos, cneg, cadd, cdel in bits.conditional[a]:
            if state & cpos == cpos and not state & cneg:
                added |= cadd
                deleted |= cdel
        state = (state & ~deleted) | added
    return state


def _mask(atoms) -> int:
    mask = 0
    for a in atoms:
        mask |= 1 << int(a)
    return mask


def successes(
    task: Task,
    plan: tuple[int, ...],
    states: list[np.ndarray],
    goal: tuple[tuple[int, ...], tuple[int, ...]],
) -> np.ndarray:
    """Per state of ``states`` (bool vectors): whether the attempted plan ends in the
    classical goal ``(positive atoms, negative atoms)``."""
    pos, neg = _mask(goal[0]), _mask(goal[1])
    reached = []
    for state in states:
        final = executed(task, plan, _mask(np.flatnonzero(state)))
        reached.append(final & pos == pos and not final & neg)
    return np.array(reached, dtype=bool)


def success_probability(
    task: Task,
    plan: tuple[int, ...],
    states: list[np.ndarray],
    goal: tuple[tuple[int, ...], tuple[int, ...]],
) -> float:
    """The fraction of ``states`` from which the plan reaches ``goal``; NaN without states."""
    return float(successes(task, plan, states, goal).mean()) if states else float("nan")


def _most_successful(outcomes: list[np.ndarray]) -> int:
    """The candidate to keep: the first (the most probable reading's plan) unless another
    succeeds on significantly more of the same drawn states — a paired sign test at two
    standard errors, b − c > 2·√(b + c) with b (c) the states where only the challenger
    (only the first) succeeds.  The draws approximate the belief; an advantage within
    their noise is no reason to leave the most probable reading."""
    if not outcomes or not len(outcomes[0]):
        return 0
    first = outcomes[0]
    best, margin = 0, 0.0
    for k, other in enumerate(outcomes[1:], start=1):
        b = int((other & ~first).sum())
        c = int((first & ~other).sum())
        if b - c > 2.0 * np.sqrt(b + c) and b - c > margin:
            best, margin = k, b - c
    return best
