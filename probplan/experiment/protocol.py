"""The experimental protocol of each domain: which tasks train, which test, how success is judged.

One-shot imitation (paper, section III-A): the meta-training tasks and the meta-testing
tasks are disjoint.  A *test instance* is an unseen task, one demonstration of it (in one
scene) and a new scene of the same task to perform it in.  The split is fixed by
``SPLIT_SEED``, so every method, training size and seed meets the same test instances;
the training tasks of seed k are the first ``size`` of a permutation drawn from k, so a
seed's training sets are nested as the size grows.

- **Block Stacking** (the NTP task set, 2000 tasks over 8 cubes): ``TEST_POOL`` tasks (half
  of a smaller task file) are held out for testing, the rest is the training pool.  Every
  scene starts with all cubes on the table (the NTP setup).  Success: every ``on_top`` end
  constraint holds in the NTP sense (the upper cube's centre within 5 cm of the lower's in
  x-y, and higher), and, stricter, every constraint holds as the direct ``(on a b)`` the
  geometry reads.
- **Object Sorting** (a task is a one-to-one category → container mapping, 24 in all):
  ``TEST_MAPPINGS`` mappings are held out, training sets are drawn from the other 15.
  The test scene starts with ``TEST_PREPLACED`` items already in containers, right or
  wrong, so the plan it needs differs from the demonstrated one (the paper's "alternative
  solutions" setting); training demonstrations start with 0 to ``TRAIN_PREPLACED`` of
  them, so that learners see picks from containers too.  Success: every item inside its
  category's container (the ``in`` atom the geometry reads).
"""

from __future__ import annotations

import itertools
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

SPLIT_SEED = 2019


@dataclass(frozen=True)
class Demonstrated:
    """A task with the scene its demonstration is recorded in."""

    task: Any  # probplan_sim.StackingTask or probplan_sim.SortingTask
    seed: int
    options: dict[str, Any]


@dataclass(frozen=True)
class TestInstance:
    index: int
    demo: Demonstrated  # the one demonstration of the unseen task
    scene_seed: int  # the scene the task is to be performed in
    scene_options: dict[str, Any]


@dataclass(frozen=True)
class Success:
    reached: bool  # the domain's success criterion (stacking: the NTP on_top criterion)
    strict: bool  # stacking: every end constraint as a direct (on a b); sorting: as reached


class Protocol(ABC):
    name: str  # "stacking" or "sorting"
    sizes: tuple[int, ...]  # the training sizes of the full sweep
    quick_sizes: tuple[int, ...]
    max_actions: int  # the budget of executed actions of an episode

    @abstractmethod
    def make_env(self) -> Any:
        """A fresh environment of the domain (the caller closes it)."""

    @abstractmethod
    def training_set(self, size: int, seed: int) -> list[Demonstrated]:
        """The demonstrations of the first ``size`` training tasks of ``seed``."""

    @abstractmethod
    def test_instances(self, count: int) -> list[TestInstance]:
        """The first ``count`` test instances (a prefix of one fixed sequence)."""

    @abstractmethod
    def success(self, env: Any, task: Any) -> Success:
        """The simulator's ground truth: has ``env``'s scene reached ``task``'s goal?"""


class StackingProtocol(Protocol):
    name = "stacking"
    sizes = (5, 10, 20, 50, 100, 200, 400)
    quick_sizes = (5, 20)
    max_actions = 40  # the longest NTP plan has 12 actions
    TEST_POOL = 500
    ON_TOP_RADIUS = 0.05  # the NTP on_top relation: within 5 cm in x-y, and higher

    def __init__(self, ntp_file: str | Path | None = None) -> None:
        """``ntp_file`` None: the NTP task set the package ships (probplan_sim.tasks.NTP_TASK_FILE)."""
        from probplan_sim.tasks import load_ntp_tasks

        tasks = load_ntp_tasks(ntp_file)
        order = np.random.default_rng(SPLIT_SEED).permutation(len(tasks))
        held_out = min(self.TEST_POOL, len(tasks) // 2)
        self.test_tasks = [tasks[i] for i in order[:held_out]]
        self.train_tasks = [tasks[i] for i in order[held_out:]]

    def make_env(self) -> Any:
        from probplan_sim.stacking import BlockStackingEnv

        return BlockStackingEnv(shadows=False)

    def training_set(self, size: int, seed: int) -> list[Demonstrated]:
        if size > len(self.train_tasks):
            raise ValueError(f"the training pool has {len(self.train_tasks)} tasks, not {size}")
        order = np.random.default_rng(seed).permutation(len(self.train_tasks))[:size]
        return [Demonstrated(self.train_tasks[i], _scene_seed("train", seed, int(i)), {}) for i in order]

    def test_instances(self, count: int) -> list[TestInstance]:
        if count > len(self.test_tasks):
            raise ValueError(f"the test pool has {len(self.test_tasks)} tasks, not {count}")
        return [
            TestInstance(k, Demonstrated(task, _scene_seed("demo", 0, k), {}), _scene_seed("test", 0, k), {})
            for k, task in enumerate(self.test_tasks[:count])
        ]

    def success(self, env: Any, task: Any) -> Success:
        state, layout = env.state(), env.layout
        symbols = env.symbols()

        def on_top(upper: str, lower: str) -> bool:
            a, b = state[layout.pose(upper)][:3], state[layout.pose(lower)][:3]
            return bool(np.linalg.norm(a[:2] - b[:2]) < self.ON_TOP_RADIUS and a[2] > b[2])

        return Success(
            reached=all(on_top(u, lo) for u, lo in task.on),
            strict=all(f"(on {u} {lo})" in symbols for u, lo in task.on),
        )


class SortingProtocol(Protocol):
    name = "sorting"
    sizes = (1, 2, 4, 6, 8, 10, 12, 15)
    quick_sizes = (1, 8)
    max_actions = 40  # 8 items: at most 16 actions, 24 when 4 sit in wrong containers
    ITEMS = 8
    TEST_MAPPINGS = 9
    TEST_PREPLACED = 4
    TRAIN_PREPLACED = 4

    def __init__(self) -> None:
        mappings = list(itertools.permutations(range(4)))
        order = np.random.default_rng(SPLIT_SEED).permutation(len(mappings))
        self.test_mappings = [mappings[i] for i in order[: self.TEST_MAPPINGS]]
        self.train_mappings = [mappings[i] for i in order[self.TEST_MAPPINGS :]]

    def make_env(self) -> Any:
        from probplan_sim.sorting import ObjectSortingEnv

        return ObjectSortingEnv(self.ITEMS, shadows=False)

    def _task(self, mapping: tuple[int, ...], rng: np.random.Generator, name: str) -> Any:
        """A task of ``mapping``: the items' categories drawn as the simulator draws them."""
        from probplan_sim.tasks import SortingTask, generate_sorting_task

        drawn = generate_sorting_task(rng, self.ITEMS, name)
        return SortingTask(name, drawn.categories, tuple(mapping))

    def training_set(self, size: int, seed: int) -> list[Demonstrated]:
        if size > len(self.train_mappings):
            raise ValueError(f"there are {len(self.train_mappings)} training mappings, not {size}")
        order = np.random.default_rng(seed).permutation(len(self.train_mappings))[:size]
        demos = []
        for i in order:
            rng = np.random.default_rng((SPLIT_SEED, seed, int(i)))
            task = self._task(
                self.train_mappings[i], rng, f"train-{''.join(map(str, self.train_mappings[i]))}"
            )
            preplaced = int(rng.integers(0, self.TRAIN_PREPLACED + 1))
            demos.append(Demonstrated(task, _scene_seed("train", seed, int(i)), {"preplaced": preplaced}))
        return demos

    def test_instances(self, count: int) -> list[TestInstance]:
        instances = []
        for k in range(count):
            mapping = self.test_mappings[k % len(self.test_mappings)]
            task = self._task(mapping, np.random.default_rng((SPLIT_SEED, k)), f"test-{k}")
            instances.append(
                TestInstance(
                    k,
                    Demonstrated(task, _scene_seed("demo", 0, k), {"preplaced": 0}),
                    _scene_seed("test", 0, k),
                    {"preplaced": self.TEST_PREPLACED},
                )
            )
        return instances

    def success(self, env: Any, task: Any) -> Success:
        reached = task.goal() <= env.symbols()
        return Success(reached, reached)


def _scene_seed(role: str, seed: int, index: int) -> int:
    """Distinct scene seeds for training demonstrations, test demonstrations and test scenes."""
    base = {"train": 1_000_000, "demo": 2_000_000, "test": 3_000_000}[role]
    return base + 10_000 * seed + index


PROTOCOLS = {"stacking": StackingProtocol, "sorting": SortingProtocol}
