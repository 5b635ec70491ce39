"""Most probable valid readings of a belief: the state and goal it most likely describes.

A belief is a product of Bernoullis, one per atom (an SGN's outputs).  Thresholding it at
0.5 gives its most probable *state*, but not always a valid one: a network that is right
but unsure reads ``(on e a)`` at 0.9 and ``(clear a)`` at 0.74 (Figure 3(b) of Huang et
al.), or a true ``(on h g)`` at 0.42 (Figure 3(a)).  The task's invariants
(:attr:`Task.invariants`, the laws its actions keep) say which states are possible; this
module finds the most probable state that obeys them, and the most probable goal with it:

    maximise  Σ_i x_i·logit(p_i) + Σ_j y_j·logit(t_j)
    s.t.      Σ_{i ∈ G} x_i ≤ 1 for every invariant group G        (= 1 for exactly-one groups)
              Σ_{j ∈ G} y_j ≤ 1 for every group with a goal atom   (the same laws in the goal)
              Σ_{j ∈ G} y_j = Σ_{i ∈ G} x_i for count-preserving G (no plan changes the count)

with x the state's atoms, y the goal's (an unlisted atom of a group that has a goal atom is
free), and y_j ≤ x_j for an atom no valid action adds, y_j ≥ x_j for one none deletes (an
action is valid when its precondition breaks no group: (stack b0 b0) is not, so (on b0 b0)
cannot fill b0's groups in the goal).
Σ logit · x is log P(x) up to a constant, so the optimum is the most
probable pair; it is solved exactly, as an integer program, by HiGHS (``highspy``, the
``decode`` extra: docs/belief.md has the measurements that chose it).  Probabilities are
clipped to [1e-9, 1 − 1e-9], so a belief that is certain of an impossible state is read
as the nearest possible one rather than refused.

**Exactly one.**  A lifted invariant whose groups keep their count under every action
(``count_preserving``) holds the same number of atoms, 0 or 1, forever; the task cannot say
which, the world can.  Such an invariant is read as *exactly one* when more than half of
its groups have an atom at p ≥ 0.5 in the initial belief (the belief shows the law: "every
block is somewhere"); a group whose atoms are all at p = 0 stays at most one.  This is what
repairs Figure 3(a): the group of G needs one of clear G, held G, or something on G, and
(on h g) at 0.42 is the most probable of them.  When the exactly-one groups cannot all be
filled at once (a law the belief seems to show that the task cannot keep), every group is
read as at most one, which the all-false pair always satisfies.

**The next readings.**  :meth:`Decoder.readings` yields the pairs in order of probability
(k-best by no-good cuts: each new solve excludes the pairs found so far), for when the best
goal cannot be reached from the best state.  :meth:`Decoder.samples` draws valid pairs by
perturb-and-MAP (Papandreou and Yuille, 2011): logistic noise on every logit, then the
optimum.  An atom in no group is then exactly Bernoulli(p); where groups couple atoms the
draws approximate the belief conditioned on validity (they are not exact samples of it).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from probplan.errors import UnsupportedFeature
from probplan.task import InvariantGroup, Task

if TYPE_CHECKING:
    from probplan.belief.goal import GoalDistribution

CLIP = 1e-9
"""Probabilities are read in [CLIP, 1 − CLIP]: a certain atom costs 20.7 nats to overrule."""
TIE_BREAK = 1e-3
"""An unlisted goal atom of the scope weighs this fraction of its initial logit."""


def _highs() -> Any:
    try:
        import highspy
    except ImportError:  # the optional extra
        raise UnsupportedFeature(
            "decoding a belief into its most probable valid state needs HiGHS: "
            "pip install 'probplan[decode]' (highspy); or plan with --method cp or sp"
        ) from None
    return highspy


def logits(probabilities: np.ndarray) -> np.ndarray:
    p = np.clip(np.asarray(probabilities, dtype=np.float64), CLIP, 1.0 - CLIP)
    return np.log(p) - np.log1p(-p)


def log_likelihood(values: np.ndarray, probabilities: np.ndarray) -> float:
    """log P(values) under independent Bernoullis (clipped as the decoder reads them)."""
    p = np.clip(np.asarray(probabilities, dtype=np.float64), CLIP, 1.0 - CLIP)
    return float(np.where(values, np.log(p), np.log1p(-p)).sum())


@dataclass(frozen=True, eq=False)
class Reading:
    """A valid pair: the state (bool per basic atom of the task) and the goal (bool per goal
    atom of the distribution; atoms outside the task take their wanted value)."""

    state: np.ndarray
    goal: np.ndarray
    log_probability: float  # log P(state | belief) + log P(goal atoms | goal distribution)

    def state_atoms(self, task: Task) -> tuple[str, ...]:
        return tuple(task.atoms[i] for i in np.flatnonzero(self.state))


def exactly_one(task: Task, initial: np.ndarray) -> np.ndarray:
    """Per invariant group of the task: read as exactly one (the rule in the module doc)."""
    groups = task.invariants
    shows = {}
    for group in groups:
        if group.count_preserving:
            votes = shows.setdefault(group.invariant, [0, 0])
            votes[0] += bool(initial[list(group.atoms)].max() >= 0.5)
            votes[1] += 1
    law = {inv: 2 * yes > total for inv, (yes, total) in shows.items()}
    return np.array(
        [law.get(g.invariant, False) and bool(initial[list(g.atoms)].max() > 0.0) for g in groups],
        dtype=bool,
    )


def valid_actions(task: Task) -> tuple[int, ...]:
    """The actions that can apply in a valid state: a precondition with two atoms of one
    invariant group never holds (e.g. (stack b0 b0) needs (holding b0) and (clear b0))."""
    group_of: dict[int, list[int]] = {}
    for k, group in enumerate(task.invariants):
        for atom in group.atoms:
            group_of.setdefault(atom, []).append(k)
    kept = []
    for i, action in enumerate(task.actions):
        groups = [k for atom in set(action.pre_pos) for k in group_of.get(atom, ())]
        if len(groups) == len(set(groups)):
            kept.append(i)
    return tuple(kept)


def changed_atoms(task: Task) -> tuple[frozenset[int], frozenset[int]]:
    """The atoms some valid action may add, and those it may delete."""
    added: set[int] = set()
    deleted: set[int] = set()
    for i in valid_actions(task):
        action = task.actions[i]
        added.update(action.add)
        deleted.update(action.delete)
        for effect in action.conditional:
            added.update(effect.add)
            deleted.update(effect.delete)
    return frozenset(added), frozenset(deleted)


def broken_groups(task: Task, atoms: np.ndarray) -> list[InvariantGroup]:
    """The invariant groups that hold two or more of the true ``atoms`` (a bool vector)."""
    return [g for g in task.invariants if int(atoms[list(g.atoms)].sum()) > 1]


class Decoder:
    """The integer program of one belief and goal distribution, solved by HiGHS.

    Variables: the task's basic atoms (the state), then the goal's *scope*: its atoms in
    the task and every atom of a group that holds one of them.  A group only partly in
    the scope (it shares an unlisted atom with such a group) is at most one there.
    """

    def __init__(self, task: Task, initial: np.ndarray, goal: GoalDistribution) -> None:
        self.task = task
        self.initial = np.asarray(initial, dtype=np.float64)
        self.goal = goal
        n = task.num_basic
        in_task = goal.index >= 0
        listed = goal.index[in_task]
        scope = set(listed.tolist())
        listed_set = frozenset(scope)
        for group in task.invariants:
            if listed_set.intersection(group.atoms):
                scope.update(group.atoms)
        self.scope = np.array(sorted(scope), dtype=np.int64)
        self.goal_column = np.full(n, -1, dtype=np.int64)
        self.goal_column[self.scope] = n + np.arange(len(self.scope))
        cost = np.zeros(n + len(self.scope))
        cost[:n] = logits(self.initial)
        # an unlisted goal atom is free: the goal says nothing of it (a hair towards how the
        # belief reads it now breaks ties)
        cost[self.goal_column[self.scope]] = TIE_BREAK * cost[self.scope]
        # a goal atom listed twice in the distribution cannot happen (the JSON checker refuses it)
        cost[self.goal_column[listed]] = logits(goal.target[in_task])
        self.cost = cost
        # what makes two readings different: the state and the listed goal atoms (an unlisted
        # scope atom is not part of the goal)
        self.distinct = np.concatenate([np.arange(n), np.unique(self.goal_column[listed])])
        self.exactly_one = exactly_one(task, self.initial)
        self.baseline = float(np.log1p(-np.clip(self.initial, CLIP, 1 - CLIP)).sum()) + float(
            np.log1p(-np.clip(goal.target[in_task], CLIP, 1 - CLIP)).sum()
        )  # log P of the all-false pair (unlisted goal atoms count as weights only)
        self._found: list[np.ndarray] = []

    @property
    def num_columns(self) -> int:
        return len(self.cost)

    def _rows(self) -> tuple[list[int], list[int], list[float], list[float], list[float]]:
        starts, indices, values, lower, upper = [0], [], [], [], []

        def row(columns: list[int], coefficients: list[float], lo: float, hi: float) -> None:
            indices.extend(columns)
            values.extend(coefficients)
            starts.append(len(indices))
            lower.append(lo)
            upper.append(hi)

        added, deleted = changed_atoms(self.task)
        for atom, column in zip(self.scope.tolist(), self.goal_column[self.scope].tolist(), strict=True):
            if atom not in added:  # no valid state sequence makes it true: true in the goal only if now
                row([column, atom], [1.0, -1.0], -np.inf, 0.0)
            if atom not in deleted:  # nor false
                row([column, atom], [1.0, -1.0], 0.0, np.inf)
        for group, one in zip(self.task.invariants, self.exactly_one.tolist(), strict=True):
            atoms = list(group.atoms)
            row(atoms, [1.0] * len(atoms), 1.0 if one else 0.0, 1.0)
            goal_columns = self.goal_column[atoms]
            inside = goal_columns >= 0
            if not inside.any():
                continue
            if not inside.all():  # only through another group's goal atoms: at most one
                row(goal_columns[inside].tolist(), [1.0] * int(inside.sum()), 0.0, 1.0)
                continue
            goal_atoms = goal_columns.tolist()
            row(goal_atoms, [1.0] * len(atoms), 1.0 if one else 0.0, 1.0)
            if group.count_preserving:
                row(goal_atoms + atoms, [1.0] * len(atoms) + [-1.0] * len(atoms), 0.0, 0.0)
        return starts, indices, values, lower, upper

    @cached_property
    def _solver(self) -> Any:
        highspy = _highs()
        solver = highspy.Highs()
        solver.setOptionValue("output_flag", False)
        solver.setOptionValue("threads", 1)
        solver.setOptionValue("mip_rel_gap", 0.0)
        solver.setOptionValue("mip_abs_gap", 1e-9)
        # the relaxation of these programs is nearly always integral: presolve costs more
        # than it saves (64 blocks: 0.04 s a solve without, 0.14 s with)
        solver.setOptionValue("presolve", "off")
        starts, indices, values, lower, upper = self._rows()
        columns = self.num_columns
        lp = highspy.HighsLp()
        lp.num_col_ = columns
        lp.num_row_ = len(lower)
        lp.col_cost_ = self.cost
        lp.col_lower_ = np.zeros(columns)
        lp.col_upper_ = np.ones(columns)
        lp.row_lower_ = np.array(lower, dtype=np.float64)
        lp.row_upper_ = np.array(upper, dtype=np.float64)
        lp.sense_ = highspy.ObjSense.kMaximize
        lp.a_matrix_.format_ = highspy.MatrixFormat.kRowwise
        lp.a_matrix_.num_col_ = columns
        lp.a_matrix_.num_row_ = len(lower)
        lp.a_matrix_.start_ = np.array(starts, dtype=np.int32)
        lp.a_matrix_.index_ = np.array(indices, dtype=np.int32)
        lp.a_matrix_.value_ = np.array(values, dtype=np.float64)
        lp.integrality_ = [highspy.HighsVarType.kInteger] * columns
        solver.passModel(lp)
        self._optimal = highspy.HighsModelStatus.kOptimal
        return solver

    def _solve(self, cost: np.ndarray | None = None) -> np.ndarray | None:
        if self.num_columns == 0:  # nothing uncertain: the one reading is the empty one
            return None if self._found else np.zeros(0, dtype=bool)
        solver = self._solver
        if cost is not None:
            solver.changeColsCost(self.num_columns, np.arange(self.num_columns, dtype=np.int32), cost)
        solver.run()
        if solver.getModelStatus() != self._optimal:
            if self._found or not self.exactly_one.any():
                return None  # no reading left (k-best), or none at all
            # exactly-one groups no valid assignment fills together (a law the belief seemed
            # to show but that cannot hold): read every group as at most one, always possible
            self.exactly_one = np.zeros_like(self.exactly_one)
            del self.__dict__["_solver"]
            return self._solve(cost)
        return np.asarray(solver.getSolution().col_value) > 0.5

    def _reading(self, columns: np.ndarray) -> Reading:
        n = self.task.num_basic
        goal = self.goal
        values = goal.wanted.copy()  # atoms outside the task: their wanted value
        in_task = goal.index >= 0
        values[in_task] = columns[self.goal_column[goal.index[in_task]]]
        return Reading(
            state=columns[:n].copy(),
            goal=values,
            log_probability=self.baseline + float(self.cost[columns].sum()),
        )

    def best(self) -> Reading:
        """The most probable valid pair (the first of :meth:`readings`)."""
        return next(self.readings())

    def readings(self) -> Iterator[Reading]:
        """Valid pairs from the most probable down, each different from all before it."""
        index = 0
        while True:
            if index < len(self._found):
                yield self._reading(self._found[index])
                index += 1
                continue
            if self._found:  # exclude the last pair: a state or listed goal atom must differ
                self._exclude(self.distinct, self._found[-1][self.distinct])
            columns = self._solve()
            if columns is None:
                return
            self._found.append(columns)

    def exclude_goal(self, reading: Reading) -> None:
        """Every later reading has a goal other than ``reading``'s (in some listed goal atom
        of the task): for a goal no plan was found for, whatever the state."""
        in_task = self.goal.index >= 0
        columns = self.goal_column[self.goal.index[in_task]]
        if not len(columns):
            return
        self._exclude(columns, reading.goal[in_task])

    def _exclude(self, columns: np.ndarray, values: np.ndarray) -> None:
        """A no-good cut: every later solution differs from ``values`` on ``columns``
        (Σ_{v=1} (1 − x) + Σ_{v=0} x ≥ 1)."""
        self._solver.addRow(
            1.0 - float(values.sum()),
            np.inf,
            len(columns),
            columns.astype(np.int32),
            np.where(values, -1.0, 1.0),
        )

    def samples(self, count: int, rng: np.random.Generator) -> list[Reading]:
        """``count`` valid pairs drawn by perturb-and-MAP (see the module doc)."""
        sampler = Decoder(self.task, self.initial, self.goal)  # its own model: no cuts
        return sampler._perturbed(count, rng)

    def state_samples(self, count: int, rng: np.random.Generator) -> list[np.ndarray]:
        """``count`` valid states drawn by perturb-and-MAP from the belief alone (the goal
        left out: a program half the size)."""
        from probplan.belief.goal import GoalDistribution

        nothing = GoalDistribution((), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0))
        return [draw.state for draw in Decoder(self.task, self.initial, nothing)._perturbed(count, rng)]

    def _perturbed(self, count: int, rng: np.random.Generator) -> list[Reading]:
        draws = []
        for _ in range(count):
            u = rng.uniform(CLIP, 1.0 - CLIP, size=self.num_columns)
            columns = self._solve(self.cost + np.log(u) - np.log1p(-u))
            if columns is not None:
                draws.append(self._reading(columns))
        return draws
