"""The planners of the closed loop, on beliefs over a scene's whole atom vocabulary.

The Symbol Grounding Network reads every atom of the vocabulary (``env.domain.vocabulary()``)
from a state, so the loop grounds one task per scene kind in which every vocabulary atom
is of uncertain truth (nothing static, nothing unreachable, no goal to be relevant to)
and compiles it for the belief planner once.  A re-plan is then a vector gather, never a
re-grounding: the belief is the SGN's output in task order, the goal distribution the
SGN's reading of the demonstration in the same order.

- :func:`continuous_plan` is CP, the belief planner (probplan.belief.search);
- :func:`symbolic_plan` is SP: threshold the belief and the goal at 0.5, plan classically
  (probplan.search.plan) from the thresholded state to the conjunction of the goal's true
  atoms; "no plan" (proved, or not found within the expansion limit) is a failure;
- :func:`decoded_plan` is mpv or robust (probplan.belief.methods): decode the most probable
  valid state and goal, plan classically.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from probplan.belief.goal import GoalDistribution
from probplan.belief.model import BeliefModel, compile_model
from probplan.belief.options import BeliefSearchOptions
from probplan.belief.search import search as belief_search
from probplan.outcome import Limits, Status
from probplan.pddl import syntax as ast
from probplan.search import plan as classical_plan
from probplan.task import Task

THRESHOLD = 0.5  # the paper's discretisation of SGN outputs


@dataclass(frozen=True)
class PlannerSettings:
    """How every planner of the loop searches; shared so the comparison is fair.

    The classical planner's expansion limit turns an unsolvable discretised problem (an
    invalid goal such as ``(on e a)`` with ``(clear a)``) into a failure in bounded time:
    proving it unsolvable would exhaust millions of 8-block states.  Greedy search with
    h_FF solves the oracle's problems in 9–25 expansions (8 blocks, NTP tasks), so 2000 is
    a hundred-fold margin; an unsolvable problem costs ~0.4 s instead of minutes.
    """

    belief: BeliefSearchOptions = BeliefSearchOptions()
    belief_expansions: int = 5000
    classical_search: str = "gbfs"
    classical_heuristic: str = "hff"
    classical_expansions: int = 2000
    # mpv and robust in the sweeps ran without the goal agenda (the command line's default
    # for belief problems since): their plans for 8 cubes are as successful either way
    # (docs/belief.md), and the stored results stay reproducible
    goal_agenda: bool = False


@dataclass(frozen=True)
class PlanOutcome:
    """A planner's answer: the actions to execute (empty: the goal is believed reached), or
    ``actions`` None when the planner found no plan; ``status`` says why."""

    actions: tuple[str, ...] | None
    status: str
    expanded: int = 0


@dataclass(frozen=True, eq=False)
class VocabularyTask:
    """A scene kind's task over its whole vocabulary, and the index maps to and from it."""

    task: Task
    vocabulary: tuple[str, ...]
    columns: np.ndarray  # int64: the vocabulary column of each basic atom of the task

    @classmethod
    def of(cls, domain: ast.Domain, objects: dict[str, str], vocabulary: Sequence[str]) -> VocabularyTask:
        from probplan.ground import ground
        from probplan_sim.symbolic import problem

        every_atom = problem("vocabulary", domain.name, objects, vocabulary, ())
        every_atom = dataclasses.replace(every_atom, goal=ast.TRUE)
        # every atom possibly true: the invariants of the real state are the laws the actions keep
        task = ground(
            domain, every_atom, uncertain=every_atom.init, prune_irrelevant=False, assume_invariants=True
        )
        where = {atom: j for j, atom in enumerate(vocabulary)}
        basic = task.atoms[: task.num_basic]
        missing = sorted(set(where) - set(basic))
        if missing or task.axioms:
            raise ValueError(f"the vocabulary task lacks atoms {missing[:3]} or has axioms")
        return cls(task, tuple(vocabulary), np.array([where[a] for a in basic], dtype=np.int64))

    @cached_property
    def model(self) -> BeliefModel:
        return compile_model(self.task)

    def belief(self, probabilities: np.ndarray) -> np.ndarray:
        """P(atom) per task atom from P(atom) per vocabulary column."""
        return np.asarray(probabilities, dtype=np.float64)[self.columns]

    def goal(self, probabilities: np.ndarray) -> GoalDistribution:
        """The goal distribution over every atom of the vocabulary."""
        index = np.empty(len(self.vocabulary), dtype=np.int64)
        index[self.columns] = np.arange(len(self.columns))
        return GoalDistribution(
            atoms=self.vocabulary,
            index=index,
            constant=np.zeros(len(self.vocabulary)),
            target=np.asarray(probabilities, dtype=np.float64).copy(),
        )

    def names(self, plan: Sequence[int]) -> tuple[str, ...]:
        return tuple(self.task.actions[i].name for i in plan)


def continuous_plan(
    vocabulary: VocabularyTask, current: np.ndarray, goal: np.ndarray, settings: PlannerSettings
) -> PlanOutcome:
    """CP: belief search from the belief ``current`` towards the goal distribution ``goal``
    (both per vocabulary column).  The plan to the closest belief found is returned even
    when the goal test is not met (the loop re-plans); none when no attempt gets closer."""
    initial = vocabulary.belief(current)
    distribution = vocabulary.goal(goal)
    crisp = bool(np.isin(initial, (0.0, 1.0)).all()) and distribution.is_crisp
    result = belief_search(
        vocabulary.model,
        distribution,
        initial,
        settings.belief,
        Limits(max_expansions=settings.belief_expansions),
        crisp=crisp,
    )
    if result.plan is None:
        return PlanOutcome(None, result.status.value, result.expanded)
    return PlanOutcome(vocabulary.names(result.plan), result.statistics.get("stopped", ""), result.expanded)


def symbolic_plan(
    vocabulary: VocabularyTask, current: np.ndarray, goal: np.ndarray, settings: PlannerSettings
) -> PlanOutcome:
    """SP: the classical planner from the thresholded belief to the thresholded goal's true
    atoms.  Crisp 0/1 inputs make this the exact classical problem (the oracle)."""
    initial = vocabulary.belief(current) >= THRESHOLD
    wanted = vocabulary.belief(goal) >= THRESHOLD
    task = dataclasses.replace(
        vocabulary.task,
        init=frozenset(np.flatnonzero(initial).tolist()),
        goal_pos=tuple(np.flatnonzero(wanted).tolist()),
        goal_neg=(),
    )
    result = classical_plan(
        task,
        settings.classical_search,
        settings.classical_heuristic,
        Limits(max_expansions=settings.classical_expansions),
    )
    if result.status is not Status.SOLVED or result.plan is None:
        return PlanOutcome(None, result.status.value, result.expanded)
    return PlanOutcome(vocabulary.names(result.plan), "goal", result.expanded)


def decoded_plan(method: str):
    """The planner of the belief method ``mpv`` or ``robust`` (docs/belief.md)."""
    from probplan.belief.methods import MethodOptions, plan_on_belief

    def plan(vocabulary: VocabularyTask, current: np.ndarray, goal: np.ndarray, settings: PlannerSettings):
        options = MethodOptions(
            classical_search=settings.classical_search,
            classical_heuristic=settings.classical_heuristic,
            plan_expansions=settings.classical_expansions,
            samples=32 if method == "robust" else 0,  # mpv needs no draws to plan
            goal_agenda=settings.goal_agenda,
        )
        answer = plan_on_belief(
            vocabulary.model, vocabulary.goal(goal), vocabulary.belief(current), method, options
        )
        if answer.plan is None:
            return PlanOutcome(None, answer.status, answer.expanded)
        return PlanOutcome(vocabulary.names(answer.plan), "goal", answer.expanded)

    return plan
