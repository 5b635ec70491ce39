"""The goal distribution, the distances of a belief to it, and the goal test.

A JSON goal lists atoms with target probabilities t; unlisted atoms are free.  Each goal
atom has a *wanted value*: true when t ≥ 0.5, false otherwise.  A goal atom that grounding
removed from the task (static, unreachable, or read and changed by nothing) never changes:
it keeps its initial probability, and still counts in every distance.

Distances (smaller is closer; all are sums over the goal atoms, so they are heuristics in
the classical sense):

- ``l1``: Σ |p − t|.  With 0/1 beliefs and targets it is the number of unsatisfied goal
  atoms, exactly the goal-count heuristic, which makes the belief search reproduce the
  discrete one.
- ``kl``: Σ KL(Bernoulli(t) ‖ Bernoulli(p)).  Bernoulli cross-entropy differs from it by the
  goal's entropy, a constant, so it orders beliefs identically and is not offered twice.
  It is minimal at p = t and so penalises being more certain than a soft goal.
- ``goal-probability``: −log P(every goal atom takes its wanted value) = −Σ log P(wanted).

Logarithms clip probabilities to [EPSILON, 1 − EPSILON], so an impossible atom costs
−log(EPSILON) ≈ 27.6 rather than infinity.

Goal test: every goal atom lies within ``tolerance`` of its wanted value (p ≥ 1 − tol
for a wanted-true atom, p ≤ tol for a wanted-false one).  For tolerance < 1 and 0/1
beliefs this is exactly classical goal satisfaction.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from probplan.belief.options import DISTANCE_NAMES

EPSILON = 1e-12
WANTED_TRUE_FROM = 0.5


@dataclass(frozen=True, eq=False)
class GoalDistribution:
    atoms: tuple[str, ...]  # goal atom texts, as in the JSON problem
    index: np.ndarray  # int64 belief position per goal atom, -1 when not an atom of the task
    constant: np.ndarray  # float64 probability of the goal atoms not in the task
    target: np.ndarray  # float64 t per goal atom

    @property
    def wanted(self) -> np.ndarray:
        return self.target >= WANTED_TRUE_FROM

    @property
    def is_crisp(self) -> bool:
        return bool(np.isin(self.target, (0.0, 1.0)).all())

    def marginals(self, beliefs: np.ndarray) -> np.ndarray:
        """P(goal atom) per belief: shape (..., goal atoms) for beliefs of shape (..., atoms)."""
        inside = self.index >= 0
        values = np.broadcast_to(self.constant, beliefs.shape[:-1] + self.constant.shape).copy()
        values[..., inside] = beliefs[..., self.index[inside]]
        return values

    def violated(self, marginals: np.ndarray, tolerance: float) -> np.ndarray:
        """Per goal atom: farther than ``tolerance`` from its wanted value (the goal test)."""
        return np.abs(marginals - self.wanted) > tolerance

    def satisfied(self, beliefs: np.ndarray, tolerance: float) -> np.ndarray:
        """The goal test per belief: no goal atom violated."""
        return ~self.violated(self.marginals(beliefs), tolerance).any(axis=-1)

    def distance(self, beliefs: np.ndarray, name: str) -> np.ndarray:
        return DISTANCES[name](self.marginals(beliefs), self.target).sum(axis=-1)

    def probability(self, beliefs: np.ndarray) -> np.ndarray:
        """P(every goal atom takes its wanted value), unclipped (0 when one is impossible)."""
        marginals = self.marginals(beliefs)
        return np.where(self.wanted, marginals, 1.0 - marginals).prod(axis=-1)


DistanceTerms = Callable[[np.ndarray, np.ndarray], np.ndarray]
"""Per goal atom: (marginals, targets) -> each atom's share of the distance (summed to it)."""


def l1_terms(marginals: np.ndarray, target: np.ndarray) -> np.ndarray:
    return np.abs(marginals - target)


def kl_terms(marginals: np.ndarray, target: np.ndarray) -> np.ndarray:
    p = np.clip(marginals, EPSILON, 1.0 - EPSILON)
    t = np.broadcast_to(target, p.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        true_part = np.where(t > 0.0, t * np.log(t / p), 0.0)
        false_part = np.where(t < 1.0, (1.0 - t) * np.log((1.0 - t) / (1.0 - p)), 0.0)
    return true_part + false_part


def goal_probability_terms(marginals: np.ndarray, target: np.ndarray) -> np.ndarray:
    """−log P(the atom takes its wanted value): summed, −log P(every goal atom does)."""
    wanted = target >= WANTED_TRUE_FROM
    return -np.log(np.clip(np.where(wanted, marginals, 1.0 - marginals), EPSILON, 1.0))


DISTANCES: dict[str, DistanceTerms] = {
    "l1": l1_terms,
    "kl": kl_terms,
    "goal-probability": goal_probability_terms,
}
assert tuple(DISTANCES) == DISTANCE_NAMES
