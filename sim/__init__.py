"""The PyBullet simulation: Block Stacking and Object Sorting scenes, skills, demonstrations.

Headless (``p.DIRECT``), deterministic given a seed, one physics client per environment.
See docs/sim.md for the scenes, the state vector layout and the dataset format.
"""

from probplan_sim.dataset import Dataset, Demonstration
from probplan_sim.demo import record
from probplan_sim.env import Outcome, StateLayout
from probplan_sim.sorting import ObjectSortingEnv
from probplan_sim.stacking import BlockStackingEnv
from probplan_sim.symbolic import ActionError
from probplan_sim.tasks import (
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
