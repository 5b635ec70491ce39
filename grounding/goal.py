"""Goal recognition from a demonstration: its final state, or the whole demonstration.

The paper takes the goal to be the SGN's reading of the demonstration's final state
(``SGN(d_T)``, eq. 1), and suggests conditioning on the entire demonstration instead.
The ``whole`` variant does that with a two-state hidden Markov model per atom: the atom's
truth x_t changes rarely from one step to the next (an action changes a handful of the
vocabulary's atoms), and the SGN's probability at every step is evidence about x_t.  The
forward pass (filtering) gives P(x_T | s_1 … s_T), so an atom the SGN reads confidently
for many steps of the demonstration is not lost to one doubtful final reading.

The transition probabilities and the prior come from the training labels, pooled per
predicate (Laplace-smoothed counts): with one to fifteen training tasks an atom seen
true once says little, its predicate's atoms together say more.  The SGN's output p_t is
a posterior under the training prior π, so its evidence is the likelihood ratio
(p_t / (1 − p_t)) / (π / (1 − π)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GOAL_METHODS = ("final", "whole")
CLIP = 1e-6  # probabilities are kept in [CLIP, 1 − CLIP] where odds are formed


@dataclass(frozen=True)
class AtomDynamics:
    """Per atom: the prior P(true), P(true next | true now), P(true next | false now)."""

    prior: np.ndarray
    stay_true: np.ndarray
    become_true: np.ndarray

    @classmethod
    def of(cls, labels: np.ndarray, starts: np.ndarray, predicate_of_column: np.ndarray) -> AtomDynamics:
        """Estimated from label sequences (demonstration k: rows ``starts[k]:starts[k + 1]``)."""
        labels = labels.astype(bool)
        groups = int(predicate_of_column.max()) + 1 if len(predicate_of_column) else 0
        before = np.concatenate(
            [labels[starts[k] : starts[k + 1] - 1] for k in range(len(starts) - 1)] or [labels[:0]]
        )
        after = np.concatenate(
            [labels[starts[k] + 1 : starts[k + 1]] for k in range(len(starts) - 1)] or [labels[:0]]
        )

        def pooled(counts: np.ndarray) -> np.ndarray:
            return np.bincount(predicate_of_column, weights=counts, minlength=groups)

        true = pooled(labels.sum(axis=0))
        seen = pooled(np.full(labels.shape[1], len(labels), dtype=float))
        kept = pooled((before & after).sum(axis=0))
        was_true = pooled(before.sum(axis=0))
        rose = pooled((~before & after).sum(axis=0))
        was_false = pooled((~before).sum(axis=0))
        per_predicate = (
            (true + 1) / (seen + 2),
            (kept + 1) / (was_true + 2),
            (rose + 1) / (was_false + 2),
        )
        prior, stay_true, become_true = (values[predicate_of_column] for values in per_predicate)
        return cls(prior, stay_true, become_true)

    def filtered(self, probabilities: np.ndarray) -> np.ndarray:
        """P(x_T true | the SGN's readings of all T steps), per atom; input (T, atoms)."""
        readings = np.clip(probabilities, CLIP, 1 - CLIP)
        prior = np.clip(self.prior, CLIP, 1 - CLIP)
        prior_odds = prior / (1 - prior)
        belief = readings[0]
        for reading in readings[1:]:
            predicted = np.clip(belief * self.stay_true + (1 - belief) * self.become_true, CLIP, 1 - CLIP)
            odds = predicted / (1 - predicted) * (reading / (1 - reading)) / prior_odds
            belief = odds / (1 + odds)
        return belief


def recognise_goal(probabilities: np.ndarray, method: str, dynamics: AtomDynamics) -> np.ndarray:
    """P(atom) of the goal state from the SGN's readings (T, atoms) of a demonstration."""
    if method == "final":
        return probabilities[-1]
    if method == "whole":
        return dynamics.filtered(probabilities)
    raise ValueError(f"goal method must be one of {', '.join(GOAL_METHODS)}, got {method!r}")
