"""Discrete search on a compiled Task: ``plan(task, search, heuristic, limits)``.

Searches: ``bfs`` (fewest actions), ``ucs`` (cheapest), ``gbfs`` (greedy best-first),
``lazy-gbfs`` (greedy, evaluating states when expanded), ``astar``, ``wastar`` (weighted
A*).  Heuristics: ``blind``, ``goalcount``, ``hmax``, ``hadd``, ``hff`` (with preferred
operators for greedy search), ``lmcut``.  Every combination handles negative
preconditions, conditional effects, axioms and action costs; ``bfs`` and ``ucs`` take no
heuristic (``blind`` is accepted: it is what they do).  See docs/search.md for what each
minimises and why the defaults are what they are.
"""

from __future__ import annotations

import functools
import mmap
from collections.abc import Callable

from probplan.errors import InputError, UnsupportedFeature
from probplan.outcome import Limits, SearchResult, Status
from probplan.search.agenda import agenda_search
from probplan.search.best_first import best_first_search, ordering
from probplan.search.bfs import breadth_first_search
from probplan.search.heuristics import HEURISTICS, make_heuristic
from probplan.search.lazy import lazy_greedy_search
from probplan.search.monitor import Monitor, OutOfTime
from probplan.search.successors import SuccessorGenerator
from probplan.task import Task

__all__ = [
    "plan",
    "SEARCHES",
    "HEURISTICS",
    "DEFAULT_SEARCH",
    "DEFAULT_HEURISTIC",
    "DEFAULT_WEIGHT",
    "HEURISTIC_COSTS",
    "default_heuristic",
    "check_options",
]

SEARCHES = ("bfs", "ucs", "gbfs", "lazy-gbfs", "astar", "wastar")
HEURISTIC_COSTS = ("task", "unit")
DEFAULT_SEARCH = "lazy-gbfs"
DEFAULT_HEURISTIC = "hff"
DEFAULT_WEIGHT = 2.0
_BLIND_SEARCHES = ("bfs", "ucs")
_CHEAP_HEURISTICS = ("blind", "goalcount")  # limits are checked every 64 expansions, not each
_GREEDY_SEARCHES = ("gbfs", "lazy-gbfs")
_HEURISTIC_OF = {"gbfs": "hff", "lazy-gbfs": "hff", "wastar": "hff", "astar": "lmcut"}
# Address space held back and released on MemoryError, so that reporting it has room under
# --memory-limit (RLIMIT_AS counts mappings).  An anonymous mmap, not a bytearray: its pages
# are never touched, where zeroing 16 MB cost every search 17 ms at start.
_RESERVE_BYTES = 16 << 20


def default_heuristic(search: str) -> str | None:
    """The heuristic a search uses when none is named (None for bfs and ucs)."""
    return _HEURISTIC_OF.get(search)


def check_options(
    search: str,
    heuristic: str | None = None,
    *,
    weight: float = DEFAULT_WEIGHT,
    preferred: bool | None = None,
    heuristic_costs: str | None = None,
) -> tuple[str | None, str]:
    """Check a search configuration before any task is seen, as :func:`plan` does: an
    unknown name is an ``InputError``, a combination that cannot run (``bfs`` with
    ``hff``, preferred operators without hFF) ``UnsupportedFeature``.  Returns the
    heuristic that will run (None for bfs and ucs) and what it counts (``"task"`` or
    ``"unit"``)."""
    if search not in SEARCHES:
        raise InputError(f"unknown search {search!r}; expected one of {', '.join(SEARCHES)}")
    if heuristic is None or (search in _BLIND_SEARCHES and heuristic == "blind"):
        # bfs and ucs are blind by nature: naming blind is accepted and changes nothing
        heuristic = default_heuristic(search)
    elif search in _BLIND_SEARCHES:
        raise UnsupportedFeature(
            f"search {search} takes no heuristic (got {heuristic}); use gbfs, astar or wastar"
        )
    if heuristic is not None and heuristic not in HEURISTICS:
        raise InputError(f"unknown heuristic {heuristic!r}; expected one of {', '.join(HEURISTICS)}")
    if preferred and heuristic != "hff":
        raise UnsupportedFeature(f"preferred operators need hff, not {heuristic}")
    if heuristic_costs is None:
        heuristic_costs = "unit" if search in _GREEDY_SEARCHES else "task"
    elif heuristic_costs not in HEURISTIC_COSTS:
        raise InputError(f"heuristic costs are 'task' or 'unit', not {heuristic_costs!r}")
    if search == "wastar" and not weight >= 1:
        raise InputError(f"the weight of weighted A* must be at least 1, got {weight}")
    return heuristic, heuristic_costs


def plan(
    task: Task,
    search: str = DEFAULT_SEARCH,
    heuristic: str | None = None,
    limits: Limits | None = None,
    *,
    weight: float = DEFAULT_WEIGHT,
    preferred: bool | None = None,
    heuristic_costs: str | None = None,
    goal_agenda: bool = False,
    progress: Callable[[str], None] | None = None,
) -> SearchResult:
    """Search ``task``; the plan in the result is a tuple of indices into ``task.actions``.

    ``heuristic`` None takes the search's default; ``preferred`` None uses preferred
    operators whenever greedy search runs with a heuristic that has them.
    ``heuristic_costs``: ``"task"`` (the actions' costs) or ``"unit"`` (every action 1:
    the heuristic estimates how many actions remain); None takes ``"unit"`` for greedy
    search, which does not minimise cost and finds plans faster aiming at few actions, and
    ``"task"`` for the others, whose cost bounds need it.  ``progress`` receives a line on
    every new best h (or f bound) and every few seconds.  ``goal_agenda`` runs the search
    layer by layer over the goal atoms in the order of :mod:`probplan.search.agenda`
    (incomplete, with a fall-back to one search of the whole goal).
    """
    heuristic, heuristic_costs = check_options(
        search, heuristic, weight=weight, preferred=preferred, heuristic_costs=heuristic_costs
    )
    configured = functools.partial(
        _search,
        search=search,
        heuristic=heuristic,
        weight=weight,
        preferred=preferred,
        heuristic_costs=heuristic_costs,
        progress=progress,
    )
    if goal_agenda:
        # every layer's task has the same actions: their applicability test compiles once
        return agenda_search(task, functools.partial(configured, compiled=[]), limits or Limits())
    return configured(task, limits or Limits())


def _search(
    task: Task,
    limits: Limits,
    *,
    search: str,
    heuristic: str | None,
    weight: float,
    preferred: bool | None,
    heuristic_costs: str,
    progress: Callable[[str], None] | None,
    compiled: list[Callable[[int], list[int]]] | None = None,
) -> SearchResult:
    """One search of ``task`` with checked options; ``compiled`` (a list of at most one
    applicability function) reuses, or keeps, the one its actions compile to."""
    monitor = Monitor(limits, progress)
    reserve = mmap.mmap(-1, _RESERVE_BYTES)
    try:
        model = SuccessorGenerator(task, compiled[0] if compiled else None)
        if compiled is not None and not compiled:
            compiled.append(model.applicable)
        if search == "bfs":
            return breadth_first_search(model, monitor)
        evaluator = (
            make_heuristic(heuristic, task, monitor, unit_cost=heuristic_costs == "unit")
            if heuristic
            else None
        )
        use_preferred = heuristic == "hff" and search in _GREEDY_SEARCHES if preferred is None else preferred
        check_every = 64 if heuristic in (None, *_CHEAP_HEURISTICS) else 1
        if search == "lazy-gbfs":
            return lazy_greedy_search(
                model, evaluator, monitor, use_preferred=use_preferred, check_every=check_every
            )
        return best_first_search(
            model,
            evaluator,
            ordering(search, weight),
            monitor,
            use_preferred=use_preferred,
            check_every=check_every,
        )
    except OutOfTime:
        status = Status.TIMEOUT
    except MemoryError:
        status = Status.OUT_OF_MEMORY
    # outside the except clauses: the traceback, and with it the search's dicts, is gone
    reserve.close()
    return monitor.result(status)
