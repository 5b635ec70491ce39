"""Training labels by the paper's Algorithm 1: ``SymbolicStates(d, a, O)``.

The annotation of a demonstration is its initial symbolic state and its actions (as in
the NTG/NTP setups the paper follows).  The symbolic state of every later step is not read
from the simulator: it is computed by applying the annotated actions, one after the other,
with the compiled task's semantics (``Task.successor``), and an action whose precondition
does not hold in the computed state is an error of the annotation.  The simulator's
geometry-derived truth of those steps is what the tests compare the labels with.

The SGN predicts every atom of the dataset's vocabulary, so the task that computes the
labels must carry every one of them.  Grounding normally compiles away static atoms, never
reachable ones and those irrelevant to the goal; so the labelling task is grounded once
per domain and object set with *every* vocabulary atom possibly true and of uncertain
initial truth, and no goal: nothing is static, nothing unreachable, nothing irrelevant, and
``task.atoms`` covers the vocabulary exactly (checked, not assumed).  Each demonstration
then starts from its own initial state in that task.  (With everything possibly true no
mutex invariant holds initially, so actions such as ``(stack a a)`` stay in the task; their
preconditions never hold in a real state, so they never apply.)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from probplan.errors import InputError
from probplan.pddl import syntax as ast
from probplan.task import Action, Task

if TYPE_CHECKING:
    from probplan_grounding.signature import Signature
    from probplan_sim.dataset import Dataset, Demonstration


class AnnotationError(InputError):
    """An annotated action that is no action of the domain, or does not apply where annotated."""


@dataclass(frozen=True)
class SymbolicStates:
    """Algorithm 1's ``SymbolicStates`` for one domain and object set."""

    task: Task
    vocabulary: tuple[str, ...]
    columns: np.ndarray  # int64: column of each task atom in the vocabulary
    actions: dict[str, Action]

    @classmethod
    def of(cls, signature: Signature) -> SymbolicStates:
        from probplan.ground import ground
        from probplan_sim.symbolic import load_domain, problem

        domain = load_domain(signature.domain)
        every_atom = problem("labels", domain.name, signature.typed_objects, signature.vocabulary, ())
        every_atom = replace(every_atom, goal=ast.TRUE)
        task = ground(domain, every_atom, uncertain=every_atom.init, prune_irrelevant=False)
        where = {atom: j for j, atom in enumerate(signature.vocabulary)}
        if set(task.atoms) != set(where):
            missing = sorted(set(where) - set(task.atoms))
            extra = sorted(set(task.atoms) - set(where))
            raise AssertionError(f"the labelling task lacks {missing[:3]} and adds {extra[:3]}")
        return cls(
            task=task,
            vocabulary=signature.vocabulary,
            columns=np.array([where[atom] for atom in task.atoms], dtype=np.int64),
            actions={action.name: action for action in task.actions},
        )

    def __call__(
        self, initial: frozenset[str], actions: Sequence[str], demo: str = "a demonstration"
    ) -> np.ndarray:
        """bool (len(actions) + 1, atoms): the symbolic state before each action and after the last."""
        index = self.task.atom_index
        unknown = sorted(initial - index.keys())
        if unknown:
            raise AnnotationError(f"{demo}: the initial state has atoms outside the vocabulary: {unknown}")
        state = self.task.derive(index[atom] for atom in initial)
        rows = np.zeros((len(actions) + 1, len(self.vocabulary)), dtype=bool)
        rows[0, self.columns[sorted(state)]] = True
        for step, text in enumerate(actions, start=1):
            action = self.actions.get(_action_name(text))
            if action is None:
                raise AnnotationError(
                    f"{demo}, step {step}: {text} is no action of domain {self.task.domain_name}"
                )
            if not self.task.applicable(state, action):
                unmet = [self.task.atoms[a] for a in action.pre_pos if a not in state]
                unmet += [f"(not {self.task.atoms[a]})" for a in action.pre_neg if a in state]
                raise AnnotationError(
                    f"{demo}, step {step}: {action.name} does not apply in the state the earlier "
                    f"actions lead to; false: {' '.join(unmet)}"
                )
            state = self.task.successor(state, action)
            rows[step, self.columns[sorted(state)]] = True
        return rows


def demo_labels(states: SymbolicStates, demo: Demonstration, name: str) -> np.ndarray:
    """The labels of one demonstration, from its initial ground truth and its actions."""
    initial = demo.atoms(0, states.vocabulary)
    return states(initial, demo.actions, name)


def dataset_labels(dataset: Dataset, signature: Signature) -> np.ndarray:
    """bool (all steps of all demonstrations, atoms), demonstrations in dataset order."""
    states = SymbolicStates.of(signature)
    blocks = [
        demo_labels(states, demo, f"demonstration {k} ({demo.task.get('name', '?')}, seed {demo.seed})")
        for k, demo in enumerate(dataset.demos)
    ]
    return np.concatenate(blocks) if blocks else np.zeros((0, len(signature.vocabulary)), dtype=bool)


def _action_name(text: str) -> str | None:
    """``"(Stack a  b)"`` → ``"(stack a b)"``, as the task names actions; None if malformed."""
    from probplan_sim.symbolic import ActionError, atom_text, split_atom

    try:
        return atom_text(*split_atom(text))
    except ActionError:
        return None
