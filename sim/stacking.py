"""Block Stacking: 5 cm cubes on a table, the NTP scene, the blocksworld domain's skills.

The original NTP scene: the table top at z = 0.625 m and the cubes on a shuffled 4 x 4
grid with 10 cm spacing and +-3 cm jitter, all on the table (``towers=False``).  Two cubes
whose jittered footprints would overlap are jittered again (the NTP scene dropped the cubes
from z = 0.7 and let them land wherever; we rest them on the table so the scene is at rest
from the start).  With ``towers=True`` the cubes start in random towers instead (at most
``max_height`` high), so plans need ``unstack`` too.  More than 8 cubes widen the grid.
"""

from __future__ import annotations

import colorsys
import math
from typing import Any

import numpy as np

from probplan_sim.env import TABLE_TOP, TabletopEnv
from probplan_sim.geometry import stacking_atoms
from probplan_sim.shapes import Box, Rgba
from probplan_sim.tasks import StackingTask, block_names, check_stacking_task, generate_stacking_task
from probplan_sim.world import UPRIGHT, Camera

GRID_SPACING = 0.10
GRID_JITTER = 0.03
PALETTE: tuple[Rgba, ...] = (
    (0.90, 0.15, 0.15, 1.0),
    (0.15, 0.65, 0.20, 1.0),
    (0.15, 0.35, 0.90, 1.0),
    (0.95, 0.80, 0.10, 1.0),
    (0.60, 0.20, 0.75, 1.0),
    (0.95, 0.50, 0.10, 1.0),
    (0.10, 0.75, 0.80, 1.0),
    (0.95, 0.95, 0.95, 1.0),
)


def cube_colour(index: int) -> Rgba:
    if index < len(PALETTE):
        return PALETTE[index]
    r, g, b = colorsys.hsv_to_rgb((index * 0.618) % 1.0, 0.7, 0.9)
    return (r, g, b, 1.0)


class BlockStackingEnv(TabletopEnv):
    domain_name = "blocksworld"
    camera = Camera(eye=(0.0, -0.78, 1.22), target=(0.0, 0.02, 0.76), fov=45.0)

    def __init__(self, blocks: int = 8, *, cube_size: float = 0.05, max_height: int = 4, **options: Any):
        self.names = block_names(blocks)
        self.cube_size = cube_size
        self.max_height = max_height
        self.cube = Box((cube_size / 2,) * 3)
        cells = max(4, math.ceil(math.sqrt(2 * blocks)))
        offsets = (np.arange(cells) - (cells - 1) / 2) * GRID_SPACING
        self.grid = np.array([(x, y) for y in offsets for x in offsets])
        super().__init__(**options)

    @property
    def objects(self) -> dict[str, str]:
        return {name: "block" for name in self.names}

    @property
    def movable(self) -> tuple[str, ...]:
        return self.names

    def new_task(self, rng: np.random.Generator) -> StackingTask:
        return generate_stacking_task(rng, self.names)

    def goal(self) -> frozenset[str]:
        return self.task.goal()

    def symbols(self) -> frozenset[str]:
        poses = self.world.poses(tuple(self.bodies[n] for n in self.names))
        return stacking_atoms(self.names, poses, self.held, self.cube_size, TABLE_TOP)

    def _footprint(self, name: str) -> float:
        return self.cube.footprint_radius

    # --- scenes -------------------------------------------------------------------------

    def _build(self, task: StackingTask, *, towers: bool = False) -> None:
        check_stacking_task(task, self.names, "stacking task")
        half_table = max(0.5, float(np.abs(self.grid).max()) + 0.25)
        self.world.add_slab((2.0, 2.0, 0.01), 0.0, (0.82, 0.82, 0.84, 1.0))
        self.world.add_slab((half_table, half_table, 0.025), TABLE_TOP, (0.62, 0.47, 0.33, 1.0))
        stacks = self._random_towers() if towers else [[name] for name in self.names]
        cells = self.rng.permutation(len(self.grid))[: len(stacks)]
        spots = self._jittered(self.grid[cells])
        half = self.cube_size / 2
        for stack, (x, y) in zip(stacks, spots, strict=True):
            for level, name in enumerate(stack):
                z = TABLE_TOP + half + level * self.cube_size
                self.bodies[name] = self.world.add_body(
                    self.cube, cube_colour(self.names.index(name)), (x, y, z), mass=0.1
                )

    def _random_towers(self) -> list[list[str]]:
        """The cubes in a random order, cut into towers of random heights up to ``max_height``."""
        order = [self.names[i] for i in self.rng.permutation(len(self.names))]
        towers = []
        while order:
            height = int(self.rng.integers(1, self.max_height + 1))
            towers.append(order[:height])
            order = order[height:]
        return towers

    def _jittered(self, cells: np.ndarray) -> list[np.ndarray]:
        """Grid cells jittered, a cube's jitter drawn again while it would touch an earlier cube."""
        spots: list[np.ndarray] = []
        for cell in cells:
            for _ in range(20):
                spot = cell + self.rng.uniform(-GRID_JITTER, GRID_JITTER, 2)
                if all(np.abs(spot - other).max() >= self.cube_size + 0.01 for other in spots):
                    break
            else:
                spot = cell.copy()
            spots.append(spot)
        return spots

    # --- skills -------------------------------------------------------------------------

    def _skill(self, action: str, args: tuple[str, ...]) -> None:
        if action in ("pick-up", "unstack"):
            self._pick(args[0], self.cube_size / 2 + 0.01)
        elif action == "stack":
            self._stack_on(args[1])
        elif action == "put-down":
            spot = self._free_spot(self.grid, self.cube.footprint_radius, GRID_JITTER)
            self._release_at(np.array([*spot, TABLE_TOP + self.cube_size / 2]), UPRIGHT)
        else:
            raise AssertionError(f"blocksworld action without a skill: {action}")

    def _stack_on(self, lower: str) -> None:
        """Put the held cube one cube size above ``lower``'s centre, turned as ``lower`` is.

        Straight up in the world frame, not along ``lower``'s own z axis: a cube that fell
        over has its z axis pointing sideways, but its upper face is still one size up.
        """
        position, orientation = self.world.pose(self.bodies[lower])
        self._release_at(position + (0.0, 0.0, self.cube_size), orientation)
