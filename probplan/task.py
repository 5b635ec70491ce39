"""The compiled STRIPS task: the one thing grounding hands to the discrete and belief planners.

Atoms are numbered.  Basic atoms (changed by actions) come first, ``0 .. num_basic - 1``;
derived atoms (heads of axioms, evaluated from the basic atoms of a state) follow.  An
action has positive and negative preconditions, add and delete effects, conditional
effects and a non-negative integer cost.  Applying an action deletes first and adds
second, so an atom both added and deleted ends up true (PDDL semantics).  Conditional
effects are evaluated on the state before the action.

Axioms are stratified: ``axioms`` is sorted by ``layer``, and an axiom of layer k only
reads derived atoms negatively if they belong to layers below k.  Derived atoms are the
least fixpoint of their layer's rules given the lower layers (negation as failure).

Two cached views serve the two planners: :attr:`Task.bits` packs every atom set into a
Python int (bit i = atom i) for the discrete search, and :attr:`Task.arrays` gives numpy
index arrays (CSR layout) for the vectorised belief planner.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # numpy is imported where the array view is built: start-up time counts
    import numpy as np


@dataclass(frozen=True)
class ConditionalEffect:
    """An effect of an action that fires when its condition holds in the state before it."""

    condition_pos: tuple[int, ...]
    condition_neg: tuple[int, ...]
    add: tuple[int, ...]
    delete: tuple[int, ...]


@dataclass(frozen=True)
class Action:
    """A ground action: preconditions, effects and cost over the task's atom numbers.

    ``name`` is the plan line, ``(stack a b)``: the schema's name and the objects bound to
    its parameters, which :attr:`schema` and :attr:`args` give as fields.  They are read
    from the name rather than stored beside it, so the two can never disagree and grounding
    builds nothing more per action.

    >>> action = Action("(stack a b)", (0,), (), (1,), (0,))
    >>> action.schema, action.args
    ('stack', ('a', 'b'))
    """

    name: str  # the plan line, e.g. "(stack a b)"
    pre_pos: tuple[int, ...]
    pre_neg: tuple[int, ...]
    add: tuple[int, ...]
    delete: tuple[int, ...]
    conditional: tuple[ConditionalEffect, ...] = ()
    cost: int = 1

    @property
    def schema(self) -> str:
        """The name of the action schema this action instantiates, ``stack``."""
        return self.name[1:-1].split(maxsplit=1)[0]

    @property
    def args(self) -> tuple[str, ...]:
        """The objects bound to the schema's parameters, in order: ``("a", "b")``."""
        return tuple(self.name[1:-1].split()[1:])


@dataclass(frozen=True)
class Axiom:
    """A rule deriving atom ``head`` when its body holds; ``layer`` is its stratum."""

    head: int
    body_pos: tuple[int, ...]
    body_neg: tuple[int, ...]
    layer: int


@dataclass(frozen=True)
class InvariantGroup:
    """One instance of a lifted mutex invariant: no valid state holds two of ``atoms``.

    ``invariant`` numbers the lifted invariant the group is an instance of (the groups of
    one invariant follow one law, e.g. "each block has exactly one thing on it, is clear or
    is held"); ``count_preserving`` says that no action changes how many of the atoms are
    true, so a group that holds exactly one atom in some state does so in every state
    reached from it.  The belief decoder reads these (docs/belief.md).
    """

    atoms: tuple[int, ...]
    invariant: int
    count_preserving: bool


@dataclass(frozen=True)
class Task:
    """A grounded planning problem, the one interface between grounding and the planners.

    Atoms are numbered (``atoms[i]`` is atom i as text, basic atoms first, derived ones
    after ``num_basic``); a state is a frozenset of the numbers of its true atoms.  The
    methods below are the reference semantics on such sets, slow but obviously right; the
    searches use :attr:`bits` and :attr:`arrays` instead.
    """

    name: str
    domain_name: str
    atoms: tuple[str, ...]  # atom i as text, e.g. "(on a b)"
    num_basic: int
    init: frozenset[int]  # basic atoms true in the initial state
    goal_pos: tuple[int, ...]
    goal_neg: tuple[int, ...]
    actions: tuple[Action, ...]
    axioms: tuple[Axiom, ...] = ()
    has_costs: bool = False  # the problem asks to minimise total-cost
    # Sets of basic atoms no state reachable from ``init`` holds two of (the grounder's
    # invariants): a layout hint for the successor generator, which stays right on states
    # that break them (a search from another initial state).  () is "unknown".
    mutex_groups: tuple[tuple[int, ...], ...] = ()
    # Every instance of the invariants (singletons too) over the basic atoms.  For a PDDL
    # problem they hold in the initial state; for a belief problem (grounded with
    # ``assume_invariants``) they are the laws the actions keep, assumed of the real world.
    invariants: tuple[InvariantGroup, ...] = ()

    @property
    def num_atoms(self) -> int:
        """How many atoms, basic and derived."""
        return len(self.atoms)

    @property
    def num_layers(self) -> int:
        """How many strata the axioms have (0 without axioms)."""
        return self.axioms[-1].layer + 1 if self.axioms else 0

    @cached_property
    def atom_index(self) -> dict[str, int]:
        """Atom text → its number, ``task.atom_index["(on a b)"]``."""
        return {text: i for i, text in enumerate(self.atoms)}

    @cached_property
    def bits(self) -> BitsetView:
        """The task's atom sets as ints (built on first use, for the discrete search)."""
        return BitsetView.of(self)

    @cached_property
    def arrays(self) -> ArrayView:
        """The actions as numpy CSR arrays (built on first use, for the belief planner)."""
        return ArrayView.of(self)

    # --- reference semantics, on sets: slow but obviously right, for tests and tools ---

    def derive(self, basic: Iterable[int]) -> frozenset[int]:
        """The basic atoms plus every derived atom the axioms yield from them."""
        state = set(basic)
        for layer in range(self.num_layers):
            rules = [ax for ax in self.axioms if ax.layer == layer]
            changed = True
            while changed:
                changed = False
                for ax in rules:
                    if ax.head not in state and _holds(state, ax.body_pos, ax.body_neg):
                        state.add(ax.head)
                        changed = True
        return frozenset(state)

    def applicable(self, state: frozenset[int], action: Action) -> bool:
        """Whether ``action`` applies in ``state`` (a state with its derived atoms)."""
        return _holds(state, action.pre_pos, action.pre_neg)

    def successor(self, state: frozenset[int], action: Action) -> frozenset[int]:
        """The state (with derived atoms) after applying an applicable action."""
        added = set(action.add)
        deleted = set(action.delete)
        for effect in action.conditional:
            if _holds(state, effect.condition_pos, effect.condition_neg):
                added.update(effect.add)
                deleted.update(effect.delete)
        basic = {a for a in state if a < self.num_basic}
        return self.derive((basic - deleted) | added)

    def is_goal(self, state: frozenset[int]) -> bool:
        """Whether ``state`` (with its derived atoms) satisfies the goal."""
        return _holds(state, self.goal_pos, self.goal_neg)

    def initial_state(self) -> frozenset[int]:
        """The initial state with its derived atoms."""
        return self.derive(self.init)


def _holds(state: frozenset[int] | set[int], pos: Sequence[int], neg: Sequence[int]) -> bool:
    return all(a in state for a in pos) and not any(a in state for a in neg)


def _mask(atoms: Iterable[int]) -> int:
    mask = 0
    for a in atoms:
        mask |= 1 << a
    return mask


@dataclass(frozen=True)
class BitsetView:
    """Every atom set of the task as an int: bit i is atom i (derived atoms included)."""

    init: int
    goal_pos: int
    goal_neg: int
    basic: int  # mask of the basic atoms
    pre_pos: tuple[int, ...]
    pre_neg: tuple[int, ...]
    add: tuple[int, ...]
    delete: tuple[int, ...]
    # per action: ((condition_pos, condition_neg, add, delete), ...)
    conditional: tuple[tuple[tuple[int, int, int, int], ...], ...]
    costs: tuple[int, ...]

    @classmethod
    def of(cls, task: Task) -> BitsetView:
        """The bitset view of ``task`` (use :attr:`Task.bits`, which caches it)."""
        acts = task.actions
        return cls(
            init=_mask(task.init),
            goal_pos=_mask(task.goal_pos),
            goal_neg=_mask(task.goal_neg),
            basic=(1 << task.num_basic) - 1,
            pre_pos=tuple(_mask(a.pre_pos) for a in acts),
            pre_neg=tuple(_mask(a.pre_neg) for a in acts),
            add=tuple(_mask(a.add) for a in acts),
            delete=tuple(_mask(a.delete) for a in acts),
            conditional=tuple(
                tuple(
                    (_mask(e.condition_pos), _mask(e.condition_neg), _mask(e.add), _mask(e.delete))
                    for e in a.conditional
                )
                for a in acts
            ),
            costs=tuple(a.cost for a in acts),
        )


@dataclass(frozen=True)
class CSR:
    """A ragged list of index lists: row r is ``indices[indptr[r]:indptr[r + 1]]``."""

    indptr: np.ndarray  # int64, length rows + 1
    indices: np.ndarray  # int64

    @classmethod
    def of(cls, rows: Sequence[Sequence[int]]) -> CSR:
        """Pack ``rows`` of indices."""
        import numpy as np

        lengths = np.fromiter((len(r) for r in rows), dtype=np.int64, count=len(rows))
        indptr = np.zeros(len(rows) + 1, dtype=np.int64)
        np.cumsum(lengths, out=indptr[1:])
        indices = np.fromiter((i for r in rows for i in r), dtype=np.int64, count=int(indptr[-1]))
        return cls(indptr, indices)

    @property
    def num_rows(self) -> int:
        """How many rows."""
        return len(self.indptr) - 1

    def row(self, r: int) -> np.ndarray:
        """The indices of row ``r`` (a view, not a copy)."""
        return self.indices[self.indptr[r] : self.indptr[r + 1]]

    def row_ids(self) -> np.ndarray:
        """For every stored index, the row it belongs to (to scatter per-row sums)."""
        import numpy as np

        return np.repeat(np.arange(self.num_rows, dtype=np.int64), np.diff(self.indptr))


@dataclass(frozen=True)
class ArrayView:
    """The actions as CSR index arrays over atoms, for whole-task numpy operations."""

    pre_pos: CSR
    pre_neg: CSR
    add: CSR
    delete: CSR
    costs: np.ndarray  # int64 per action
    goal_pos: np.ndarray
    goal_neg: np.ndarray

    @classmethod
    def of(cls, task: Task) -> ArrayView:
        """The array view of ``task`` (use :attr:`Task.arrays`, which caches it)."""
        import numpy as np

        acts = task.actions
        return cls(
            pre_pos=CSR.of([a.pre_pos for a in acts]),
            pre_neg=CSR.of([a.pre_neg for a in acts]),
            add=CSR.of([a.add for a in acts]),
            delete=CSR.of([a.delete for a in acts]),
            costs=np.fromiter((a.cost for a in acts), dtype=np.int64, count=len(acts)),
            goal_pos=np.asarray(task.goal_pos, dtype=np.int64),
            goal_neg=np.asarray(task.goal_neg, dtype=np.int64),
        )
