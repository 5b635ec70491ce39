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
    # attempt only actions at least this applicable.  Not 0.5: a needed action's
    # applicability is a product of its preconditions (three atoms at 0.7: 0.34), and it
    # decays along a plan (the independent-atom projection: 0.9 to 0.4 over ten attempts on
    # noisy 8-block beliefs), so 0.5 cut plans at about eight attempts, short of the goal
    # and often with towers started on blocks that still had to move (benchmarks/belief_noise.py)
    min_applicability: float = 0.2
    duplicate_bins: int = 2  # duplicate keys: equal-width bins per atom probability
    # soft problems: expansions without a better distance before stopping.  On noisy 8-block
    # beliefs the closer beliefs of the plans that stack towers bottom-up came 225 and 276
    # expansions after the previous improvement (tests/test_belief_search.py), and 200 stopped
    # at a shorter plan starting a tower on a block that must still move; 1000 leaves margin
    patience: int = 1000
    min_improvement: float = 1e-3  # what counts as a better distance
    require_goal: bool = False  # fail rather than return the plan to the closest belief
