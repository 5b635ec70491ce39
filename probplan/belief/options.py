"""The belief planner's options and their defaults, importable without numpy.

``probplan solve`` builds its command line for every problem kind, so what it needs from
the belief planner (names, defaults) must not pull in the planner itself.  The reasons for
the defaults are in docs/belief.md.
"""

from __future__ import annotations

from dataclasses import dataclass

from probplan.search import DEFAULT_WEIGHT

METHODS = ("mpv", "robust", "cp", "sp")  # probplan/belief/methods.py; the first is the default
DEFAULT_METHOD = METHODS[0]
ALGORITHMS = ("astar", "wastar", "gbfs", "ucs", "bfs")
DEFAULT_ALGORITHM = "astar"
DISTANCE_NAMES = ("l1", "kl", "goal-probability")
DEFAULT_DISTANCE = "l1"


@dataclass(frozen=True)
class BeliefSearchOptions:
    algorithm: str = DEFAULT_ALGORITHM
    distance: str = DEFAULT_DISTANCE
    weight: float = DEFAULT_WEIGHT  # wastar: f = g + weight · h
    tolerance: float = 0.5  # goal test: each goal atom this close to its wanted value
    min_applicability: float = 0.5  # attempt only actions at least this applicable
    duplicate_bins: int = 2  # duplicate keys: equal-width bins per atom probability
    patience: int = 200  # soft problems: expansions without a better distance before stopping
    min_improvement: float = 1e-3  # what counts as a better distance
    require_goal: bool = False  # fail rather than return the plan to the closest belief
