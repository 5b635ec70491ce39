"""Ground-truth atoms from object poses: what is on what, in what, on the table, held.

These functions read only poses, shape sizes and which body the gripper holds, never a
log of executed actions: a tower that toppled loses its ``on`` atoms, a cube that slid
off the table stops being ``ontable``.  They are pure numpy, so they are tested on poses
built by hand as well as on poses the physics produced.

Block Stacking refines the NTP relation ``on_top(a, b)`` (a within 5 cm of b in x-y and
higher) to direct support, which is what the PDDL ``on`` means: a rests on b when its
centre is within one cube size of b's in x-y and between half and one and a half cube
sizes above it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

TOUCH_TOLERANCE = 0.01  # how far above a surface a body's lowest point may be and still rest on it


def rotation_matrices(quaternions: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotation matrices of (n, 4) unit quaternions in x, y, z, w order."""
    x, y, z, w = (quaternions[:, i] for i in range(4))
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=1),
        ],
        axis=1,
    )


def lowest_points(poses: np.ndarray, support_points: Sequence[np.ndarray]) -> np.ndarray:
    """The height of each body's lowest support point, given its pose rows (x, y, z, quaternion)."""
    rotations = rotation_matrices(poses[:, 3:7])
    return np.array(
        [poses[i, 2] + float(np.min(points @ rotations[i][2])) for i, points in enumerate(support_points)]
    )


def stacking_atoms(
    names: Sequence[str],
    poses: np.ndarray,
    held: str | None,
    cube_size: float,
    table_top: float,
) -> frozenset[str]:
    """The blocksworld atoms (on, ontable, clear, holding, handempty) true in these poses."""
    n = len(names)
    free = np.array([name != held for name in names])
    positions = poses[:, :3]
    horizontal = np.linalg.norm(positions[:, None, :2] - positions[None, :, :2], axis=2)
    rise = positions[:, None, 2] - positions[None, :, 2]  # rise[a, b] = z_a - z_b
    resting = (horizontal < cube_size) & (rise > 0.5 * cube_size) & (rise < 1.5 * cube_size)
    resting &= free[:, None] & free[None, :]
    np.fill_diagonal(resting, False)
    h = cube_size / 2
    bottoms = lowest_points(poses, [box_corners((h, h, h))] * n)
    atoms: set[str] = set()
    for a in range(n):
        for b in np.flatnonzero(resting[a]):
            atoms.add(f"(on {names[a]} {names[b]})")
        if free[a] and abs(bottoms[a] - table_top) <= TOUCH_TOLERANCE:
            atoms.add(f"(ontable {names[a]})")
        if free[a] and not resting[:, a].any():
            atoms.add(f"(clear {names[a]})")
    atoms.add("(handempty)" if held is None else f"(holding {held})")
    return frozenset(atoms)


def box_corners(half_extents: Sequence[float]) -> np.ndarray:
    hx, hy, hz = half_extents
    return np.array([(sx * hx, sy * hy, sz * hz) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])


def sorting_atoms(
    items: Sequence[str],
    item_poses: np.ndarray,
    item_support_points: Sequence[np.ndarray],
    containers: Sequence[str],
    container_poses: np.ndarray,
    inner_half: float,
    floor_top: float,
    rim: float,
    held: str | None,
    table_top: float,
) -> frozenset[str]:
    """The sorting atoms (in, ontable, holding, handempty) true in these poses.

    An item is in a container when its centre lies inside the container's walls, above its
    floor and below its rim (in the container's frame); it is on the table when it is in no
    container and its lowest point touches the table top.
    """
    atoms: set[str] = set()
    rotations = rotation_matrices(container_poses[:, 3:7])
    bottoms = lowest_points(item_poses, item_support_points)
    for i, item in enumerate(items):
        if item == held:
            continue
        inside = False
        for c, container in enumerate(containers):
            local = rotations[c].T @ (item_poses[i, :3] - container_poses[c, :3])
            if abs(local[0]) < inner_half and abs(local[1]) < inner_half and floor_top < local[2] < rim:
                atoms.add(f"(in {item} {container})")
                inside = True
        if not inside and abs(bottoms[i] - table_top) <= TOUCH_TOLERANCE:
            atoms.add(f"(ontable {item})")
    atoms.add("(handempty)" if held is None else f"(holding {held})")
    return frozenset(atoms)
