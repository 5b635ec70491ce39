"""Search in belief space: best-first (greedy, weighted A*, A*) and breadth-first.

A node is a belief reached by attempting actions; its distance to the goal distribution is
the heuristic h, the summed cost of its attempts is g.  Expanding a node computes the
applicability of every action at once, keeps the actions with applicability ≥
``min_applicability`` (an attempt far below it shaves a hair off the distance; the floor is
low because applicabilities decay along a plan, see options.py), ranks them by applicability
(ties by action order; on crisp beliefs, in the order the discrete search lists them) and
attempts them all in one batch.  A successor differs from its parent in a few atoms, so its
distance, its count of violated goal atoms and its duplicate key are updated from the
parent's on those atoms only.

Duplicate detection bins every atom's probability into ``duplicate_bins`` equal bins (2
bins: the belief thresholded at 0.5) and treats beliefs with equal bins as one node; finer
keys let near-identical beliefs flood the open list.  The key is a 128-bit Zobrist hash of
the bins, updated incrementally.  A successor whose key is known is dropped unless its path
is cheaper (A*, uniform cost: the search reopens) or, on soft beliefs, no dearer and its
belief closer to the goal distribution by more than ``min_improvement``: then it takes the
key over, and the node it replaces is skipped when it comes off the open list.  One soft
key covers beliefs that differ (0.05 and 0.45 are one bin), and keeping whichever came
first lost the closer ones: on a noisy 8-block problem (benchmarks/belief_noise.py,
stacking task 34 at σ = 1) A* then missed, for 20000 expansions, the belief that the plan
stacking the towers bottom-up reaches; it finds it after 177 when the closer belief wins.

Two kinds of problem (docs/belief.md):

- *crisp* (all probabilities 0 or 1): the beliefs stay 0/1, the goal test is classical goal
  satisfaction, and the search is exactly the discrete one of the same algorithm: it ends at
  a goal, or proves that there is none (open list exhausted).
- *soft*: the goal test (each goal atom within ``tolerance`` of its wanted value) may be
  out of reach — an SGN goal can be contradictory — and soft beliefs never stop improving by
  a hair.  So the search also stops once ``patience`` expansions have passed without the best
  distance improving by more than ``min_improvement``, or when the open list runs out, and
  returns the plan to the closest belief it found (status solved, ``goal_reached`` false),
  unless ``require_goal`` asks for failure instead.  Best-first search crosses plateaus by
  itself: the first action a plan needs (a pick-up) usually makes the distance worse.  A
  soft node that passes the goal test ends the search only if it is as close as the
  closest node found (``_Search.stops_at``).
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from probplan.belief.goal import DISTANCES, GoalDistribution
from probplan.belief.model import BeliefModel
from probplan.belief.options import ALGORITHMS, BeliefSearchOptions
from probplan.outcome import Limits, SearchResult, Status
from probplan.search.best_first import ordering
from probplan.search.monitor import Monitor
from probplan.search.open_lists import BucketQueue


@dataclass
class _Nodes:
    """The search graph as parallel lists; node 0 is the initial belief.

    A generated node is its parent's belief with a few entries changed: the changes of one
    expansion are kept once, as (atoms, values, row bounds), and a node points at its row.
    """

    parent: list[int] = field(default_factory=list)
    action: list[int] = field(default_factory=list)
    g: list[int] = field(default_factory=list)
    h: list[float] = field(default_factory=list)
    violations: list[int] = field(default_factory=list)  # goal atoms failing the goal test
    key: list[int] = field(default_factory=list)
    change: list[tuple[tuple[np.ndarray, np.ndarray, list[int]], int] | None] = field(default_factory=list)
    beliefs: dict[int, np.ndarray] = field(default_factory=dict)  # expanded nodes only

    def belief(self, node: int) -> np.ndarray:
        if node in self.beliefs:
            return self.beliefs[node]
        (atoms, values, bounds), row = self.change[node]
        lo, hi = bounds[row], bounds[row + 1]
        p = self.beliefs[self.parent[node]].copy()
        p[atoms[lo:hi]] = values[lo:hi]
        return p

    def plan(self, node: int) -> tuple[int, ...]:
        steps = []
        while self.parent[node] >= 0:
            steps.append(self.action[node])
            node = self.parent[node]
        return tuple(reversed(steps))


class _Keys:
    """128-bit Zobrist keys of binned beliefs: XOR of one random word pair per (atom, bin)."""

    def __init__(self, num_atoms: int, bins: int) -> None:
        rng = np.random.default_rng(20190401)  # fixed: same input, same search, every run
        self.bins = bins
        self.high = rng.integers(0, 2**64, size=(num_atoms, bins), dtype=np.uint64)
        self.low = rng.integers(0, 2**64, size=(num_atoms, bins), dtype=np.uint64)

    def binned(self, values: np.ndarray) -> np.ndarray:
        return np.minimum(values * self.bins, self.bins - 1).astype(np.int64)

    def of(self, p: np.ndarray) -> int:
        atoms, b = np.arange(len(p)), self.binned(p)
        high = np.bitwise_xor.reduce(self.high[atoms, b])
        low = np.bitwise_xor.reduce(self.low[atoms, b])
        return (int(high) << 64) | int(low)

    def updated(
        self,
        key: int,
        rows: np.ndarray,
        atoms: np.ndarray,
        old: np.ndarray,
        new: np.ndarray,
        k: int,
    ) -> list[int]:
        """The keys of k successors, given their changed entries grouped by row."""
        keys = [key] * k
        if len(rows) == 0:
            return keys
        before, after = self.binned(old), self.binned(new)
        high = self.high[atoms, before] ^ self.high[atoms, after]
        low = self.low[atoms, before] ^ self.low[atoms, after]
        starts = np.flatnonzero(np.r_[True, rows[1:] != rows[:-1]])
        high_by_row = np.bitwise_xor.reduceat(high, starts)
        low_by_row = np.bitwise_xor.reduceat(low, starts)
        for r, hi, lo in zip(rows[starts].tolist(), high_by_row.tolist(), low_by_row.tolist(), strict=True):
            keys[r] = key ^ ((hi << 64) | lo)
        return keys


def search(
    model: BeliefModel,
    goal: GoalDistribution,
    initial: np.ndarray,
    options: BeliefSearchOptions,
    limits: Limits,
    *,
    crisp: bool,
    progress: Callable[[str], None] | None = None,
) -> SearchResult:
    """Search from ``initial`` towards ``goal``; ``crisp`` says the problem is all 0/1.

    The plan is a tuple of indices into the task's actions.  ``statistics`` holds
    ``goal_reached`` (the last node passes the goal test), ``stopped`` (``goal``,
    ``patience``, ``exhausted`` or ``limit``) and ``best_distance`` (of the closest node).
    """
    return _Search(model, goal, initial, options, limits, crisp, progress).run()


class _Search:
    def __init__(self, model, goal, initial, options, limits, crisp, progress) -> None:
        if options.algorithm not in ALGORITHMS:
            raise ValueError(f"unknown belief search {options.algorithm!r}")
        self.model: BeliefModel = model
        self.goal: GoalDistribution = goal
        self.options: BeliefSearchOptions = options
        self.crisp = crisp
        self.monitor = Monitor(limits, progress)
        self.terms = DISTANCES[options.distance]
        self.goal_column = np.full(model.num_atoms, -1, dtype=np.int64)
        inside = goal.index >= 0
        self.goal_column[goal.index[inside]] = np.flatnonzero(inside)
        self.keys = _Keys(model.num_atoms, options.duplicate_bins)
        self.nodes = nodes = _Nodes()
        marginals = goal.marginals(initial)
        nodes.parent.append(-1)
        nodes.action.append(-1)
        nodes.g.append(0)
        nodes.h.append(float(self.terms(marginals, goal.target).sum()))
        nodes.violations.append(int(goal.violated(marginals, options.tolerance).sum()))
        nodes.key.append(self.keys.of(initial))
        nodes.change.append(None)
        nodes.beliefs[0] = initial
        self.best_g: dict[int, int] = {nodes.key[0]: 0}
        self.node_of: dict[int, int] = {nodes.key[0]: 0}  # the node holding each key's best g
        self.breadth_first = options.algorithm == "bfs"
        if self.breadth_first:
            self.fifo: deque[int] = deque()
            self.reopen = False
            self.goal_at_generation = True
        else:
            order = ordering(options.algorithm, options.weight)
            self.key_of, self.reopen = order.key, order.reopen
            # as the discrete search: greedy search stops at a goal child, A* at expansion
            self.goal_at_generation = order.goal_at_generation
            self.queue: BucketQueue[int] = BucketQueue()
        # a crisp key is a state, so a cheaper path may take over the node (as in the discrete
        # search); a soft key covers beliefs that differ, and each node keeps its own path
        self.repoint = crisp and not self.reopen and not self.breadth_first
        self.expanded = self.generated = 0
        self.best = 0
        self.best_improved = False
        self.stop = "exhausted"

    def push(self, node: int) -> None:
        if self.breadth_first:
            self.fifo.append(node)
        else:
            self.queue.push(self.key_of(self.nodes.g[node], self.nodes.h[node]), node)

    def pop(self) -> int | None:
        if self.breadth_first:
            return self.fifo.popleft() if self.fifo else None
        return self.queue.pop() if len(self.queue) else None

    def finish(self, status: Status, node: int | None = None) -> SearchResult:
        nodes = self.nodes
        self.monitor.check(self.expanded, self.generated)
        plan = None if node is None else (self.crisp_plan(node) if self.crisp else nodes.plan(node))
        return SearchResult(
            status,
            plan,
            None if plan is None else int(self.model.costs[list(plan)].sum()),
            self.expanded,
            self.generated,
            {
                "goal_reached": node is not None and nodes.violations[node] == 0,
                "stopped": self.stop,
                "best_distance": nodes.h[self.best],
            },
        )

    def crisp_plan(self, node: int) -> tuple[int, ...]:
        """The plan along the node's path, each step the cheapest (then lowest) action taking
        one state to the next: how the discrete search reads its plans off parent states."""
        path = [node]
        while self.nodes.parent[path[-1]] >= 0:
            path.append(self.nodes.parent[path[-1]])
        path.reverse()
        model, costs = self.model, self.model.costs
        plan = []
        for before, after in itertools.pairwise(path):
            p, q = self.nodes.belief(before), self.nodes.belief(after)
            app = model.applicability(p)
            applicable = np.flatnonzero(app == 1.0)
            successors = model.attempt_many(p, applicable, app[applicable])
            leading = applicable[(successors == q).all(axis=1)]
            plan.append(int(min(leading.tolist(), key=lambda a: (costs[a], a))))
        return tuple(plan)

    def stops_at(self, node: int) -> bool:
        """A node that passes the goal test ends the search; on soft beliefs only if no node
        found so far is closer to the goal distribution.

        A soft belief can pass the goal test by smearing: attempts of low applicability pull
        an atom that a confused goal wants false (a true ``on`` read at 0.46) just under 0.5
        while every other atom drifts away from its target.  Such a node is farther from the
        goal distribution than the closest node, often than the initial belief; stopping at
        it returned plans that undid a reached goal in the closed loop.
        """
        nodes = self.nodes
        if nodes.violations[node] != 0:
            return False
        return self.crisp or nodes.h[node] <= nodes.h[self.best] + self.options.min_improvement

    def run(self) -> SearchResult:
        nodes, options, monitor = self.nodes, self.options, self.monitor
        if self.breadth_first and nodes.violations[0] == 0:
            self.stop = "goal"
            return self.finish(Status.SOLVED, 0)
        self.push(0)
        since_best = 0
        while (node := self.pop()) is not None:
            if self.node_of[nodes.key[node]] != node:
                continue  # another node took the key over after this one was pushed (see expand)
            stop = monitor.check(self.expanded, self.generated)
            if stop is not None:
                self.stop = "limit"
                return self.finish(stop)
            self.expanded += 1
            if not self.breadth_first and self.stops_at(node):
                self.stop = "goal"
                return self.finish(Status.SOLVED, node)
            since_best += 1
            goal_child = self.expand(node)
            if goal_child is not None:
                self.stop = "goal"
                return self.finish(Status.SOLVED, goal_child)
            if self.best_improved:
                since_best = 0
            if not self.crisp and since_best >= options.patience:
                self.stop = "patience"
                break
        if self.crisp or options.require_goal or self.best == 0:
            crisp_proof = self.crisp and self.stop == "exhausted"
            return self.finish(Status.UNSOLVABLE if crisp_proof else Status.UNSOLVED)
        return self.finish(Status.SOLVED, self.best)

    def expand(self, node: int) -> int | None:
        """Generate the node's successors; the first goal child where the search tests the
        goal at generation (breadth-first and greedy search)."""
        nodes, model, options = self.nodes, self.model, self.options
        self.best_improved = False
        p = nodes.belief(node)
        nodes.beliefs[node] = p
        nodes.change[node] = None
        app = model.applicability(p)
        candidates = np.flatnonzero((app >= options.min_applicability) & (app > 0.0))
        if len(candidates) == 0:
            return None
        # by applicability; ties in action order, on crisp beliefs in the discrete search's order
        ties = self.model.generation_rank[candidates] if self.crisp else candidates
        candidates = candidates[np.lexsort((ties, -app[candidates]))]
        k = len(candidates)
        rows, atoms, values = model.attempt_changes(p, candidates, app[candidates])
        old = p[atoms]
        columns = self.goal_column[atoms]
        in_goal = columns >= 0
        goal_rows, goal_cols = rows[in_goal], columns[in_goal]
        old_goal, new_goal = old[in_goal], values[in_goal]
        target = self.goal.target[goal_cols]
        dh = self.terms(new_goal, target) - self.terms(old_goal, target)
        h = nodes.h[node] + np.bincount(goal_rows, weights=dh, minlength=k)
        wanted = self.goal.wanted[goal_cols]
        tol = options.tolerance
        dv = (np.abs(new_goal - wanted) > tol).astype(np.int64) - (np.abs(old_goal - wanted) > tol).astype(
            np.int64
        )
        violations = nodes.violations[node] + np.bincount(goal_rows, weights=dv, minlength=k)
        keys = self.keys.updated(nodes.key[node], rows, atoms, old, values, k)
        batch = (atoms, values, np.searchsorted(rows, np.arange(k + 1)).tolist())
        g = nodes.g[node] + model.costs[candidates]
        g_list, h_list = g.tolist(), h.tolist()
        violation_list = np.rint(violations).astype(np.int64).tolist()
        best_g, node_of, reopen = self.best_g, self.node_of, self.reopen
        closer_by = None if self.crisp else options.min_improvement
        self.generated += k
        for r, action in enumerate(candidates.tolist()):
            key, g_child = keys[r], g_list[r]
            known = best_g.get(key)
            if known is not None and not (
                closer_by is not None and g_child <= known and h_list[r] < nodes.h[node_of[key]] - closer_by
            ):
                if g_child >= known:
                    continue
                if not reopen:
                    if self.repoint:
                        same = node_of[key]
                        nodes.parent[same], nodes.action[same] = node, action
                        nodes.g[same], nodes.change[same] = g_child, (batch, r)
                        best_g[key] = g_child
                    continue
            best_g[key] = g_child
            child = len(nodes.parent)
            node_of[key] = child
            nodes.parent.append(node)
            nodes.action.append(action)
            nodes.g.append(g_child)
            nodes.h.append(h_list[r])
            nodes.violations.append(violation_list[r])
            nodes.key.append(key)
            nodes.change.append((batch, r))
            if h_list[r] < nodes.h[self.best] - options.min_improvement:
                self.best = child
                self.best_improved = True
                self.monitor.check(self.expanded, self.generated)
                self.monitor.report(f"best distance {h_list[r]:.4f} at g {g_child}")
            if self.goal_at_generation and self.stops_at(child):
                return child
            self.push(child)
        return None
