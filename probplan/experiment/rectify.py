"""The SP + manual heuristics baseline's rules: make a thresholded SGN reading a valid state.

The paper (section V) hand-writes, per domain, rules that detect invalid states and keep
the most probable of the conflicting atoms:

- Block Stacking: what is under a block is not clear; a block is on at most one block;
  a block has at most one block on it.  ``on`` atoms are accepted from the most probable
  down, each only if neither of its blocks already has its one ``on`` of that side; then
  for every accepted ``(on x y)`` that conflicts with a true ``(clear y)`` the more probable
  of the two is kept.
- Object Sorting: an object is in one place (one container, the table, or the gripper).
  Under that hard constraint the most probable reading of an item is its most probable
  place if that place has p ≥ 0.5, and no place otherwise (the maximum of the product of
  the probabilities, as the paper maximises the total probability).

Exactly the paper's rules and nothing else: other inconsistencies (a block both on the
table and on a block, a held block that is clear, ``handempty`` while holding) stay, as
they would for a person who wrote only these rules.  The output is a 0/1 vector over the
vocabulary, which SP then plans on.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from probplan.experiment.planners import THRESHOLD

Rectifier = Callable[[np.ndarray], np.ndarray]


def _parse(vocabulary: Sequence[str]) -> list[tuple[str, tuple[str, ...]]]:
    from probplan_sim.symbolic import split_atom

    return [split_atom(atom) for atom in vocabulary]


def stacking_rectifier(vocabulary: Sequence[str]) -> Rectifier:
    atoms = _parse(vocabulary)
    on = [(j, args) for j, (name, args) in enumerate(atoms) if name == "on"]
    clear = {args[0]: j for j, (name, args) in enumerate(atoms) if name == "clear"}

    def rectify(probabilities: np.ndarray) -> np.ndarray:
        p = np.asarray(probabilities, dtype=np.float64)
        state = (p >= THRESHOLD).astype(np.float64)
        has_support: set[str] = set()
        has_load: set[str] = set()
        for j, (upper, lower) in sorted(on, key=lambda entry: -p[entry[0]]):
            if state[j] == 0.0:
                continue
            if upper in has_support or lower in has_load:
                state[j] = 0.0  # a less probable second support or second load
                continue
            has_support.add(upper)
            has_load.add(lower)
        for j, (_, lower) in on:
            c = clear[lower]
            if state[j] == 1.0 and state[c] == 1.0:
                state[c if p[j] >= p[c] else j] = 0.0  # keep the more probable
        return state

    return rectify


def sorting_rectifier(vocabulary: Sequence[str]) -> Rectifier:
    atoms = _parse(vocabulary)
    places: dict[str, list[int]] = {}
    for j, (name, args) in enumerate(atoms):
        if name in ("in", "ontable", "holding"):
            places.setdefault(args[0], []).append(j)
    groups = [np.array(columns, dtype=np.int64) for columns in places.values()]

    def rectify(probabilities: np.ndarray) -> np.ndarray:
        p = np.asarray(probabilities, dtype=np.float64)
        state = (p >= THRESHOLD).astype(np.float64)
        for columns in groups:
            state[columns] = 0.0
            best = columns[np.argmax(p[columns])]
            if p[best] >= THRESHOLD:
                state[best] = 1.0
        return state

    return rectify


RECTIFIERS: dict[str, Callable[[Sequence[str]], Rectifier]] = {
    "blocksworld": stacking_rectifier,
    "sorting": sorting_rectifier,
}
