"""Brute-force belief semantics for the belief tests: enumerate every state of a small task.

The oracle never looks at the belief model: it reads the product distribution as 2^n
weighted states, applies the action with the Task's reference set semantics where its
precondition holds, and sums the weights back into marginals.  Shared by the belief tests
(strategies for random tasks included) so each test file stays about one property.
"""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import strategies as st

from probplan.task import Action, ConditionalEffect, Task


def states(p: np.ndarray):
    """Every state of the atoms with its probability under the product distribution."""
    n = len(p)
    for values in itertools.product((False, True), repeat=n):
        weight = 1.0
        for value, prob in zip(values, p, strict=True):
            weight *= prob if value else 1.0 - prob
        if weight:
            yield frozenset(i for i, v in enumerate(values) if v), weight


def applicability(task: Task, p: np.ndarray, action: Action) -> float:
    return sum(w for s, w in states(p) if task.applicable(s, action))


def attempt_marginals(task: Task, p: np.ndarray, action: Action) -> np.ndarray:
    """Marginals of Z'(s') = Σ_{s: γ, a(s)=s'} Z(s) + Σ_{s: ¬γ, s=s'} Z(s), by enumeration."""
    marginals = np.zeros(len(p))
    for state, weight in states(p):
        after = task.successor(state, action) if task.applicable(state, action) else state
        for atom in after:
            marginals[atom] += weight
    return marginals


# --- hypothesis strategies for random small tasks ------------------------------------


def _subset(n: int, max_size: int = 3):
    return st.lists(st.integers(0, n - 1), max_size=max_size, unique=True).map(tuple)


@st.composite
def actions(draw, n: int, index: int, conditional: bool = True) -> Action:
    pre_pos = draw(_subset(n))
    # mostly disjoint from pre_pos, sometimes not: such an action can never apply
    pre_neg = draw(_subset(n, 2))
    if not draw(st.integers(0, 9)) == 0:
        pre_neg = tuple(a for a in pre_neg if a not in pre_pos)
    add = draw(_subset(n))
    delete = draw(_subset(n))  # may overlap add (add wins) and lie outside the precondition
    effects = ()
    if conditional:
        effects = tuple(
            draw(
                st.lists(
                    st.builds(
                        ConditionalEffect,
                        _subset(n, 2),
                        _subset(n, 2),
                        _subset(n, 2),
                        _subset(n, 2),
                    ),
                    max_size=3,
                )
            )
        )
    cost = draw(st.integers(0, 3))
    return Action(f"(act{index})", pre_pos, pre_neg, add, delete, effects, cost)


@st.composite
def tasks(draw, max_atoms: int = 8, max_actions: int = 4, conditional: bool = True) -> Task:
    n = draw(st.integers(1, max_atoms))
    count = draw(st.integers(1, max_actions))
    acts = tuple(draw(actions(n, i, conditional)) for i in range(count))
    goal_pos = draw(_subset(n))
    goal_neg = tuple(a for a in draw(_subset(n)) if a not in goal_pos)
    init = frozenset(draw(_subset(n, n)))
    return Task(
        name="random",
        domain_name="random",
        atoms=tuple(f"(p{i})" for i in range(n)),
        num_basic=n,
        init=init,
        goal_pos=goal_pos,
        goal_neg=goal_neg,
        actions=acts,
        has_costs=any(a.cost != 1 for a in acts),
    )


@st.composite
def search_tasks(draw, max_atoms: int = 8, max_actions: int = 10) -> Task:
    """Tasks worth searching: many small actions, a goal away from the initial state."""
    n = draw(st.integers(3, max_atoms))
    count = draw(st.integers(3, max_actions))
    acts = []
    for i in range(count):
        pre_pos = draw(_subset(n, 2))
        pre_neg = tuple(a for a in draw(_subset(n, 1)) if a not in pre_pos)
        add = draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=2, unique=True).map(tuple))
        delete = draw(_subset(n, 2))
        effects = ()
        if draw(st.integers(0, 3)) == 0:
            effects = (
                ConditionalEffect(
                    draw(_subset(n, 1)),
                    draw(_subset(n, 1)),
                    draw(_subset(n, 1)),
                    draw(_subset(n, 1)),
                ),
            )
        acts.append(Action(f"(act{i})", pre_pos, pre_neg, add, delete, effects, draw(st.integers(0, 3))))
    init = frozenset(draw(_subset(n, n)))
    goal_pos = tuple(a for a in draw(_subset(n, 3)) if a not in init) or (n - 1,)
    goal_neg = tuple(a for a in draw(_subset(n, 1)) if a not in goal_pos)
    return Task(
        "random",
        "random",
        tuple(f"(p{i})" for i in range(n)),
        n,
        init,
        goal_pos,
        goal_neg,
        tuple(acts),
        has_costs=any(a.cost != 1 for a in acts),
    )


probabilities = st.one_of(
    st.sampled_from([0.0, 1.0, 0.5]),
    st.floats(0.0, 1.0, allow_nan=False, allow_subnormal=False),
)


def beliefs(n: int):
    return st.lists(probabilities, min_size=n, max_size=n).map(np.array)


# --- the oracle's own checks: it must be right for the other tests to mean anything ---


def test_states_of_the_papers_example_form_a_distribution():
    p = np.array([0.6, 0.3, 0.7])  # Clear(A), Clear(B), On(A, B), section IV-C
    weighted = list(states(p))
    assert len(weighted) == 8
    assert abs(sum(w for _, w in weighted) - 1.0) < 1e-12
    for atom in range(3):
        assert abs(sum(w for s, w in weighted if atom in s) - p[atom]) < 1e-12


def test_attempt_marginals_follow_the_papers_three_cases():
    # unstack A from B: pre On(A,B) Clear(A); adds Clear(B); deletes On(A,B)
    task = Task("t", "d", ("(clear a)", "(clear b)", "(on a b)"), 3, frozenset(), (), (), ())
    action = Action("(unstack a b)", (0, 2), (), (1,), (2,))
    p = np.array([0.6, 0.3, 0.7])
    app = 0.6 * 0.7
    assert abs(applicability(task, p, action) - app) < 1e-12
    expected = [0.6, app + (1 - app) * 0.3, 0.7 - app]
    assert np.allclose(attempt_marginals(task, p, action), expected, atol=1e-12)
