"""A belief filter for the closed loop: what earlier observations and attempted plans say
about the state, fused with each new observation.

The paper's loop (Algorithm 2) hands the planner each new observation alone and forgets
the last.  Perception noise is drawn afresh with every look, so two looks at an unchanged
atom are two independent pieces of evidence; forgetting the first wastes it.  Under heavy
noise (σ = 3 in the noise benchmark: one atom in six on the wrong side of 0.5) a single
look decodes to a wrong state most of the time, the plan is rejected after a step or two,
and the loop runs out of plans.  A filter keeps a posterior over the state:

- **predict**: the posterior pushed through the plan that was attempted, with the
  executor's attempt semantics in the planner's own independent-atom arithmetic
  (probplan.belief.model).  With ``stop_on_rejection`` (the simulator's executor: a
  rejected action drops the rest of the plan) the prediction is the mixture of "stopped
  before step i" (the belief so far, conditioned on step i's precondition failing) and
  "ran every step"; without it, each action is attempted in turn as the CP attempts it.
  Then ``drift``: every atom may have changed by itself with that probability (a tower
  that fell, a wrong model of the executor), which bounds how sure a prediction can get,
  so that a new look can always overrule it;
- **update**: Bayes' rule with the observation read as a posterior under a uniform prior:
  the log-odds add, atom by atom (the noise of different looks independent).

The filter stays a product of Bernoullis, like the planner's beliefs, and costs one pass
over the plan per iteration.  Which methods it helps and by how much: docs/belief.md.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from probplan.belief.model import BeliefModel

DRIFT = 0.01
"""Per atom and iteration: the chance the state changed in a way the plan does not explain."""

_EPSILON = 1e-9  # keeps log-odds finite: an observation of exactly 0 or 1 is nearly certain


def logit(p: np.ndarray) -> np.ndarray:
    q = np.clip(p, _EPSILON, 1.0 - _EPSILON)
    return np.log(q) - np.log1p(-q)


def fuse(prior: np.ndarray, observation: np.ndarray) -> np.ndarray:
    """The posterior of a prior belief and an independent observation (both per atom)."""
    return 1.0 / (1.0 + np.exp(-(logit(prior) + logit(observation))))


def predict(
    model: BeliefModel, belief: np.ndarray, plan: Sequence[int], *, stop_on_rejection: bool = True
) -> np.ndarray:
    """The belief after attempting ``plan`` from ``belief`` (see the module doc)."""
    belief = np.asarray(belief, dtype=np.float64)
    if not stop_on_rejection:
        for action in plan:
            belief = model.attempt(belief, int(action))
        return belief
    running = 1.0  # the probability that every step so far was applicable
    stopped = np.zeros_like(belief)  # Σ_i P(stopped at i) · P(atom | stopped at i)
    for action in plan:
        action = int(action)
        applicable = float(model.applicability(belief)[action])
        if applicable < 1.0:
            stopped += running * _failed(model, belief, action, applicable)
        running *= applicable
        if running <= 0.0:
            return stopped
        belief = _applied(model, belief, action)
    return stopped + running * belief


def _given_precondition(model: BeliefModel, belief: np.ndarray, action: int) -> np.ndarray:
    """The belief conditioned on the action's precondition (independent atoms: its atoms
    become certain, the others keep their probabilities)."""
    conditioned = belief.copy()
    conditioned[model.pre_pos.row(action)] = 1.0
    conditioned[model.pre_neg.row(action)] = 0.0
    return conditioned


def _applied(model: BeliefModel, belief: np.ndarray, action: int) -> np.ndarray:
    """The belief after the action, given that it was applicable."""
    return model.attempt(_given_precondition(model, belief, action), action, 1.0)


def _failed(model: BeliefModel, belief: np.ndarray, action: int, applicable: float) -> np.ndarray:
    """P(stopped here) · P(atom | the precondition failed): the belief minus the part in
    which the precondition held, P(g) − P(γ)·P(g | γ)."""
    return belief - applicable * _given_precondition(model, belief, action)


def executed(
    model: BeliefModel, belief: np.ndarray, prefix: Sequence[int], rejected: int | None = None
) -> np.ndarray:
    """The belief after ``prefix`` was applied and then ``rejected`` refused: conditioned on
    every step of the prefix having been applicable and on the rejected action's
    precondition failing (exact marginals for actions without conditional effects).  A
    rejection the belief held impossible (applicability 1) leaves the belief as the prefix
    made it: the look that follows will say more."""
    belief = np.asarray(belief, dtype=np.float64)
    for action in prefix:
        belief = _applied(model, belief, int(action))
    if rejected is None:
        return belief
    applicable = float(model.applicability(belief)[int(rejected)])
    if applicable >= 1.0:
        return belief
    return _failed(model, belief, int(rejected), applicable) / (1.0 - applicable)


class BeliefFilter:
    """The posterior over the state in a closed loop: ``observe`` each new look, then tell
    it the plan that was ``attempted`` (or, from an executor that reports where it
    stopped, what was ``executed``)."""

    def __init__(self, model: BeliefModel, *, drift: float = DRIFT, stop_on_rejection: bool = True) -> None:
        if not 0.0 <= drift < 0.5:
            raise ValueError(f"drift must be in [0, 0.5), got {drift}")
        self.model = model
        self.drift = drift
        self.stop_on_rejection = stop_on_rejection
        self.prior: np.ndarray | None = None  # None: nothing seen yet (a uniform prior)

    def observe(self, observation: np.ndarray) -> np.ndarray:
        """Fuse a new look (P(atom) per atom of the model's task) into the posterior."""
        observation = np.asarray(observation, dtype=np.float64)
        posterior = observation.copy() if self.prior is None else fuse(self.prior, observation)
        self.prior = posterior
        return posterior

    def attempted(self, plan: Sequence[int]) -> None:
        """The executor attempted ``plan`` (action indices) since the last look; how far
        it got is not known."""
        belief = self._posterior()
        self._predicted(predict(self.model, belief, plan, stop_on_rejection=self.stop_on_rejection))

    def executed(self, prefix: Sequence[int], rejected: int | None = None) -> None:
        """The executor applied ``prefix`` (action indices), then rejected ``rejected`` (if
        not None) since the last look: an executor that reports rejections (the
        simulator's) says how far the plan got."""
        self._predicted(executed(self.model, self._posterior(), prefix, rejected))

    def _predicted(self, belief: np.ndarray) -> None:
        """The prior of the next look: the prediction, each atom drifted (the module doc)."""
        self.prior = self.drift + (1.0 - 2.0 * self.drift) * belief

    def _posterior(self) -> np.ndarray:
        if self.prior is None:
            raise ValueError("a plan before the first observe(): there is no belief to push through it")
        return self.prior
