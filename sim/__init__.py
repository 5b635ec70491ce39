"""The PyBullet simulation: Block Stacking and Object Sorting scenes, skills, demonstrations.

Headless (``p.DIRECT``), deterministic given a seed, one physics client per environment.
See docs/sim.md for the scenes, the state vector layout and the dataset format.
"""

from sim.dataset import Dataset, Demonstration
from sim.demo import record
from sim.env import Outcome, StateLayout
from sim.sorting import ObjectSortingEnv
from sim.stacking import BlockStackingEnv
from sim.symbolic import ActionError
from sim.tasks import (
    SortingTask,
    StackingTask,
    generate_sorting_task,
    generate_stacking_task,
    load_ntp_tasks,
)

__all__ = [
    "ActionError",
    "BlockStackingEnv",
    "Dataset",
    "Demonstration",
    "ObjectSortingEnv",
    "Outcome",
    "SortingTask",
    "StackingTask",
    "StateLayout",
    "generate_sorting_task",
    "generate_stacking_task",
    "load_ntp_tasks",
    "record",
]
