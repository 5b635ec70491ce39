"""Actions compiled for attempts on a belief: the arithmetic of the Continuous Planner.

A belief is a float vector ``p`` over the task's fluent atoms, read as a product
distribution (the atoms independent).  For an action ``a`` with precondition γ (positive
atoms P+, negative atoms P−) the applicability is P(γ) = Π_{P+} p · Π_{P−} (1 − p).
Attempting ``a`` applies it in the states where γ holds and leaves the others unchanged
(the paper's Z'(s')).  Every new marginal follows from one identity:

    P'(g) = P(g) + app · (q_g − c_g),   c_g = P(g | γ),   q_g = P(g holds after a | γ)

where c_g is 1 on P+, 0 on P− and p_g elsewhere, and q_g is 1 for an add effect (add
wins over delete), 0 for a delete effect and c_g for an untouched atom.  This covers the
paper's three cases and what it leaves out (deletes outside the precondition, atoms both
added and deleted, negative preconditions).  For an atom touched by a conditional effect
q_g is the probability, given γ, of "some effect adding g fires, or g holds and no effect
deleting g fires": a function of the few atoms in those conditions, enumerated exactly at
run time over the rows where it is true.  One attempt from a product distribution gives
exactly the marginals of enumerating all 2^n states; the planner then keeps only the
marginals (the independence assumption), which is where multi-step beliefs become
approximate (docs/belief.md).

Everything that touches all actions is a numpy operation over index arrays: the
applicability of every action is two ``bincount`` sums of log-probabilities, and the
successors of a batch of actions come out of one gather/scatter.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from probplan.errors import UnsupportedFeature
from probplan.task import CSR, Action, Task

MAX_JOINT_ATOMS = 16
"""Atoms a conditional effect's outcome on one atom may jointly depend on (2^k rows)."""

_FREE = -1  # effect entry whose c_g is the atom's own probability, not fixed by γ


@dataclass(frozen=True, eq=False)
class JointOutcome:
    """q_g for an atom touched by conditional effects: Σ over the rows where g ends true.

    ``rows[r, j]`` says whether ``atoms[j]`` is true in row r; the probability of a row is
    the product of p or 1 − p over its atoms, so q_g = Σ_r Π_j ....
    """

    atoms: np.ndarray  # int64, the free atoms the outcome depends on
    rows: np.ndarray  # bool, (rows where g ends true) × len(atoms)

    def probability(self, p: np.ndarray) -> float:
        if self.rows.shape[0] == 0:
            return 0.0
        values = p[self.atoms]
        factors = np.where(self.rows, values, 1.0 - values)
        return float(factors.prod(axis=1).sum())


@dataclass(frozen=True, eq=False)
class BeliefModel:
    """The actions of a task as index arrays for applicability and attempts.

    Effect entries (one per atom an action may change) hold the atom, its q_g when that is
    a constant (1 add, 0 delete), its c_g when γ fixes it (1 or 0, ``_FREE`` otherwise) and,
    for atoms touched by conditional effects, the index of their :class:`JointOutcome`.
    """

    task: Task
    pre_pos: CSR
    pre_neg: CSR
    pre_pos_rows: np.ndarray
    pre_neg_rows: np.ndarray
    satisfiable: np.ndarray  # bool per action: P+ and P− are disjoint
    effects: CSR  # atoms per action
    effect_target: np.ndarray  # float64 q_g per entry (NaN where a JointOutcome decides)
    effect_given: np.ndarray  # float64 c_g per entry, _FREE where it is p_g
    effect_joint: np.ndarray  # int64 index into ``joint`` per entry, -1 if none
    joint: tuple[JointOutcome, ...]
    costs: np.ndarray  # int64 per action

    @property
    def num_atoms(self) -> int:
        return self.task.num_basic

    @property
    def num_actions(self) -> int:
        return len(self.task.actions)

    @cached_property
    def generation_rank(self) -> np.ndarray:
        """Each action's place in the order the discrete search lists applicable actions.

        On 0/1 beliefs the belief search breaks ties by it, so that it generates, and so
        expands, exactly what the discrete search does.
        """
        from probplan.search.successors import action_literals, listing_order

        order = listing_order(action_literals(self.task))
        rank = np.empty(len(order), dtype=np.int64)
        rank[order] = np.arange(len(order))
        return rank

    # --- applicability ---------------------------------------------------------------

    def applicability(self, p: np.ndarray) -> np.ndarray:
        """P(precondition) of every action at once, as sums of log-probabilities."""
        with np.errstate(divide="ignore"):
            log_true = np.log(p)
            log_false = np.log1p(-p)
        total = np.bincount(
            self.pre_pos_rows, weights=log_true[self.pre_pos.indices], minlength=self.num_actions
        ) + np.bincount(
            self.pre_neg_rows, weights=log_false[self.pre_neg.indices], minlength=self.num_actions
        )
        app = np.exp(total, dtype=np.float64)
        app[~self.satisfiable] = 0.0
        return app

    # --- attempts --------------------------------------------------------------------

    def attempt(self, p: np.ndarray, action: int, app: float | None = None) -> np.ndarray:
        """The belief after attempting one action (a new vector)."""
        if app is None:
            app = float(self.applicability(p)[action])
        return self.attempt_many(p, np.array([action]), np.array([app]))[0]

    def trajectory(
        self, p: np.ndarray, actions: Sequence[int | None]
    ) -> tuple[list[float], list[np.ndarray]]:
        """Attempt the actions in turn from ``p``: each one's applicability and the belief
        after it.  ``None`` (or a negative index) stands for a step that is not in the task,
        which can never apply: applicability 0, the belief unchanged."""
        applicabilities, beliefs = [], []
        for action in actions:
            if action is None or action < 0:
                app = 0.0
            else:
                app = float(self.applicability(p)[action])
                p = self.attempt(p, action, app)
            applicabilities.append(app)
            beliefs.append(p)
        return applicabilities, beliefs

    def attempt_many(self, p: np.ndarray, actions: np.ndarray, app: np.ndarray) -> np.ndarray:
        """One successor belief per action (rows), given the actions' applicabilities."""
        successors = np.tile(p, (len(actions), 1))
        rows, atoms, values = self.attempt_changes(p, actions, app)
        successors[rows, atoms] = values
        return successors

    def attempt_changes(
        self, p: np.ndarray, actions: np.ndarray, app: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The successors of :meth:`attempt_many` as changes to ``p``: (row, atom, new p).

        A successor differs from ``p`` only on its action's effect atoms, so a search can
        store it as these few entries instead of a whole vector.
        """
        actions = np.asarray(actions, dtype=np.int64)
        starts = self.effects.indptr[actions]
        lengths = self.effects.indptr[actions + 1] - starts
        offsets = np.cumsum(lengths) - lengths
        total = int(lengths.sum())
        entries = np.arange(total) - np.repeat(offsets - starts, lengths)
        rows = np.repeat(np.arange(len(actions)), lengths)
        atoms = self.effects.indices[entries]
        before = p[atoms]
        given = self.effect_given[entries]
        given = np.where(given == _FREE, before, given)
        target = self.effect_target[entries]
        joint = self.effect_joint[entries]
        for k in np.flatnonzero(joint >= 0):
            target[k] = self.joint[joint[k]].probability(p)
        after = before + np.asarray(app, dtype=np.float64)[rows] * (target - given)
        return rows, atoms, np.clip(after, 0.0, 1.0)


def compile_model(task: Task) -> BeliefModel:
    """Compile ``task`` for belief planning; axioms are refused (see docs/belief.md)."""
    if task.axioms:
        raise UnsupportedFeature(
            f"the belief planner does not support derived predicates (axioms): task "
            f"{task.name!r} has {len(task.axioms)} axiom(s); derived atoms are not "
            "independent of the atoms they are derived from"
        )
    pos_rows = [sorted(set(a.pre_pos)) for a in task.actions]
    neg_rows = [sorted(set(a.pre_neg)) for a in task.actions]
    satisfiable = np.array(
        [not set(pos).intersection(neg) for pos, neg in zip(pos_rows, neg_rows, strict=True)],
        dtype=bool,
    )
    effect_rows: list[list[int]] = []
    targets: list[float] = []
    givens: list[float] = []
    joints_of_entries: list[int] = []
    joints: list[JointOutcome] = []
    for action, pos, neg in zip(task.actions, pos_rows, neg_rows, strict=True):
        fixed = {a: True for a in pos} | {a: False for a in neg}
        row: list[int] = []
        for atom, target in _effect_targets(action, fixed):
            row.append(atom)
            givens.append(float(fixed[atom]) if atom in fixed else _FREE)
            if isinstance(target, JointOutcome):
                targets.append(np.nan)
                joints_of_entries.append(len(joints))
                joints.append(target)
            else:
                targets.append(target)
                joints_of_entries.append(-1)
        effect_rows.append(row)
    pre_pos = CSR.of(pos_rows)
    pre_neg = CSR.of(neg_rows)
    return BeliefModel(
        task=task,
        pre_pos=pre_pos,
        pre_neg=pre_neg,
        pre_pos_rows=pre_pos.row_ids(),
        pre_neg_rows=pre_neg.row_ids(),
        satisfiable=satisfiable,
        effects=CSR.of(effect_rows),
        effect_target=np.array(targets, dtype=np.float64),
        effect_given=np.array(givens, dtype=np.float64),
        effect_joint=np.array(joints_of_entries, dtype=np.int64),
        joint=tuple(joints),
        costs=np.fromiter((a.cost for a in task.actions), dtype=np.int64, count=len(task.actions)),
    )


Term = tuple[tuple[int, ...], tuple[int, ...]]  # a conjunction: (true atoms, false atoms)


def _effect_targets(action: Action, fixed: dict[int, bool]) -> list[tuple[int, float | JointOutcome]]:
    """(atom, q_g) for every atom the action may change, in atom order."""
    adders: dict[int, list[Term]] = {}
    deleters: dict[int, list[Term]] = {}
    for effect in action.conditional:
        term = _given(effect.condition_pos, effect.condition_neg, fixed)
        if term is None:
            continue
        for atom in effect.add:
            adders.setdefault(atom, []).append(term)
        for atom in effect.delete:
            deleters.setdefault(atom, []).append(term)
    always_added, always_deleted = set(action.add), set(action.delete)
    result: list[tuple[int, float | JointOutcome]] = []
    for atom in sorted(always_added | always_deleted | adders.keys() | deleters.keys()):
        if atom in always_added:
            result.append((atom, 1.0))
        elif atom not in adders and (atom in always_deleted or atom not in deleters):
            result.append((atom, 0.0))
        else:
            add_terms = adders.get(atom, [])
            delete_terms = [((), ())] if atom in always_deleted else deleters.get(atom, [])
            result.append((atom, _joint_outcome(atom, add_terms, delete_terms, fixed, action)))
    return result


def _given(pos: Sequence[int], neg: Sequence[int], fixed: dict[int, bool]) -> Term | None:
    """A condition simplified by what γ fixes; None when it cannot hold together with γ."""
    free_pos, free_neg = [], []
    for atoms, wanted, free in ((pos, True, free_pos), (neg, False, free_neg)):
        for atom in atoms:
            if atom in fixed:
                if fixed[atom] is not wanted:
                    return None
            else:
                free.append(atom)
    if set(free_pos) & set(free_neg):
        return None
    return tuple(sorted(set(free_pos))), tuple(sorted(set(free_neg)))


def _joint_outcome(
    atom: int,
    add_terms: list[Term],
    delete_terms: list[Term],
    fixed: dict[int, bool],
    action: Action,
) -> float | JointOutcome:
    """Enumerate the free atoms of g's conditions: q_g = P(added or (g and not deleted) | γ)."""
    free = sorted(
        {a for pos, neg in add_terms + delete_terms for a in pos + neg} | (set() if atom in fixed else {atom})
    )
    if len(free) > MAX_JOINT_ATOMS:
        raise UnsupportedFeature(
            f"the belief planner enumerates conditional effects exactly: in action "
            f"{action.name}, whether atom #{atom} holds afterwards depends on {len(free)} "
            f"uncertain atoms jointly (at most {MAX_JOINT_ATOMS} are supported)"
        )
    column = {a: j for j, a in enumerate(free)}
    kept: list[tuple[bool, ...]] = []
    for values in itertools.product((False, True), repeat=len(free)):

        def holds(term: Term, values: tuple[bool, ...] = values) -> bool:
            pos, neg = term
            return all(values[column[a]] for a in pos) and not any(values[column[a]] for a in neg)

        before = fixed[atom] if atom in fixed else values[column[atom]]
        added = any(holds(t) for t in add_terms)
        deleted = any(holds(t) for t in delete_terms)
        if added or (before and not deleted):
            kept.append(values)
    if not free:
        return 1.0 if kept else 0.0
    return JointOutcome(
        atoms=np.array(free, dtype=np.int64),
        rows=np.array(kept, dtype=bool).reshape(len(kept), len(free)),
    )
