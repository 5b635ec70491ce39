"""Tasks of the two domains: the NTP block-stacking task set, and generators of new tasks.

A stacking task is a set of ``on`` relations (the NTP ``on_top(src, target)`` end
constraints); cubes in no relation stay on the table.  New stacking tasks come from the
NTP distribution: a tower shape (the multiset of tower heights) drawn with the frequency it
has in the 2000 NTP tasks, then a uniformly random assignment of cubes to the towers.

A sorting task gives every item a category and maps the four categories one-to-one onto
the four containers; its goal puts every item into its category's container.
"""

from __future__ import annotations

import gzip
import json
import zlib
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from probplan.errors import InputError, SourceLocation

# The NTP task set, shipped with the package (MIT, see its LICENSE and README.md there)
NTP_TASK_FILE = Path(__file__).parent / "data" / "ntp" / "stack_2000.json.gz"

# Tower shapes of the 2000 NTP tasks (stack_2000.json) and how many tasks have each;
# benchmarks/sim.py recomputes this table from the file and checks it.
NTP_SHAPES: dict[tuple[int, ...], int] = {
    (4, 3): 460,
    (3, 2, 2): 274,
    (4, 2): 268,
    (4, 2, 2): 225,
    (3, 3, 2): 219,
    (3, 2): 138,
    (3, 3): 127,
    (4, 4): 121,
    (2, 2, 2): 67,
    (2, 2): 34,
    (4,): 34,
    (2, 2, 2, 2): 20,
    (3,): 9,
    (2,): 4,
}

CATEGORIES = ("cube", "cylinder", "prism", "pyramid")  # the sorting categories, as drawn


def block_names(count: int) -> tuple[str, ...]:
    return tuple(f"cube_{i}" for i in range(count))


@dataclass(frozen=True)
class StackingTask:
    name: str
    on: tuple[tuple[str, str], ...]  # (upper, lower) pairs

    def goal(self) -> frozenset[str]:
        return frozenset(f"(on {upper} {lower})" for upper, lower in self.on)

    def towers(self) -> list[list[str]]:
        """The goal towers, each from the bottom up (cubes in no relation are not listed)."""
        above = {lower: upper for upper, lower in self.on}
        uppers = set(above.values())
        towers = []
        for bottom in sorted(set(above) - uppers):
            tower = [bottom]
            while tower[-1] in above:
                tower.append(above[tower[-1]])
            towers.append(tower)
        return towers

    def shape(self) -> tuple[int, ...]:
        return tuple(sorted((len(t) for t in self.towers()), reverse=True))


def check_stacking_task(task: StackingTask, blocks: Sequence[str], where: str) -> None:
    """Every relation names two different known cubes and the relations form towers."""
    known = set(blocks)
    uppers = [u for u, _ in task.on]
    lowers = [lo for _, lo in task.on]
    for upper, lower in task.on:
        for cube in (upper, lower):
            if cube not in known:
                raise InputError(f"{where}: task {task.name} names unknown cube {cube!r}")
        if upper == lower:
            raise InputError(f"{where}: task {task.name} puts {upper} on itself")
    for cubes, role in ((uppers, "on two cubes"), (lowers, "under two cubes")):
        repeated = [c for c, n in Counter(cubes).items() if n > 1]
        if repeated:
            raise InputError(f"{where}: task {task.name} puts {repeated[0]} {role}")
    if sum(len(t) - 1 for t in task.towers()) != len(task.on):
        raise InputError(f"{where}: the on_top relations of task {task.name} form a cycle")


def load_ntp_tasks(path: str | Path | None = None) -> list[StackingTask]:
    """The tasks of an NTP task specification file, in file order: by default the shipped
    set (:data:`NTP_TASK_FILE`); a ``.gz`` file is read through gzip."""
    path = Path(path) if path is not None else NTP_TASK_FILE
    try:
        data = path.read_bytes()
        text = (gzip.decompress(data) if path.suffix == ".gz" else data).decode("utf-8")
    except OSError as error:
        reason = error.strerror or str(error)  # gzip's errors have no strerror
        raise InputError(f"cannot read NTP task file: {reason}", SourceLocation(str(path), 1, 1)) from None
    except (EOFError, zlib.error, UnicodeDecodeError) as error:
        raise InputError(f"cannot read NTP task file: {error}", SourceLocation(str(path), 1, 1)) from None
    try:
        spec = json.loads(text)
    except json.JSONDecodeError as error:
        raise InputError(
            f"not JSON: {error.msg}", SourceLocation(str(path), error.lineno, error.colno)
        ) from None
    entries = spec.get("tasks") if isinstance(spec, dict) else None
    if not isinstance(entries, list):
        raise InputError(f"{path}: expected an object with a 'tasks' list (an NTP task specification)")
    blocks = _scene_objects(spec, path)
    tasks = []
    for index, entry in enumerate(entries):
        where = f"{path}: tasks[{index}]"
        try:
            constraints = entry["end_constraints"]
            pairs = []
            for c in constraints:
                if c["type"] != "on_top":
                    raise InputError(f"{where}: unsupported end constraint type {c['type']!r}")
                pairs.append((str(c["src"]), str(c["target"])))
            name = str(entry.get("id", f"task_{index}"))
        except (KeyError, TypeError) as error:
            raise InputError(
                f"{where}: expected end_constraints of {{type, src, target}} ({error})"
            ) from None
        task = StackingTask(name, tuple(pairs))
        check_stacking_task(task, blocks, where)
        tasks.append(task)
    return tasks


def _scene_objects(spec: dict, path: Path) -> tuple[str, ...]:
    scene = spec.get("scene", {})
    names = scene.get("task_objects") if isinstance(scene, dict) else None
    if names is None:
        return block_names(8)
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise InputError(f"{path}: scene.task_objects must be a list of cube names")
    return tuple(names)


def shape_distribution(tasks: Iterable[StackingTask]) -> dict[tuple[int, ...], int]:
    return dict(Counter(task.shape() for task in tasks).most_common())


def generate_stacking_task(
    rng: np.random.Generator,
    blocks: Sequence[str] = block_names(8),
    shapes: dict[tuple[int, ...], int] = NTP_SHAPES,
    name: str = "generated",
) -> StackingTask:
    """A task from the NTP distribution, restricted to the shapes that fit ``len(blocks)`` cubes
    (with too few cubes for any shape, the task that leaves every cube on the table)."""
    fitting = [(shape, count) for shape, count in shapes.items() if sum(shape) <= len(blocks)]
    if not fitting:
        return StackingTask(name, ())
    weights = np.array([count for _, count in fitting], dtype=float)
    shape = fitting[rng.choice(len(fitting), p=weights / weights.sum())][0]
    order = [blocks[i] for i in rng.permutation(len(blocks))]
    on, start = [], 0
    for height in shape:
        tower = order[start : start + height]
        on += [(tower[k + 1], tower[k]) for k in range(height - 1)]
        start += height
    return StackingTask(name, tuple(on))


@dataclass(frozen=True)
class SortingTask:
    name: str
    categories: tuple[int, ...]  # category of item_i, an index into CATEGORIES
    mapping: tuple[int, ...]  # container index of each category

    @property
    def items(self) -> tuple[str, ...]:
        return tuple(f"item_{i}" for i in range(len(self.categories)))

    def target(self, item: int) -> int:
        return self.mapping[self.categories[item]]

    def goal(self) -> frozenset[str]:
        return frozenset(f"(in item_{i} container_{self.target(i)})" for i in range(len(self.categories)))


def generate_sorting_task(rng: np.random.Generator, items: int = 8, name: str = "generated") -> SortingTask:
    """Categories drawn so that every category appears (when there are at least four items),
    the rest uniformly; a random one-to-one mapping of categories to containers."""
    k = len(CATEGORIES)
    base = list(range(k))[: min(items, k)]
    categories = base + list(rng.integers(0, k, size=items - len(base)))
    order = rng.permutation(items)
    mapping = rng.permutation(k)
    return SortingTask(name, tuple(int(categories[i]) for i in order), tuple(int(m) for m in mapping))
