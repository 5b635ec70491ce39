"""Atoms from poses, on poses built by hand: towers, tilts, near misses, containers."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from probplan_sim.geometry import (
    box_corners,
    lowest_points,
    rotation_matrices,
    sorting_atoms,
    stacking_atoms,
)

SIZE = 0.05
TABLE = 0.625
UP = (0.0, 0.0, 0.0, 1.0)


def quaternion(axis: tuple[float, float, float], angle: float) -> tuple[float, float, float, float]:
    x, y, z = np.asarray(axis) / np.linalg.norm(axis)
    s = math.sin(angle / 2)
    return (x * s, y * s, z * s, math.cos(angle / 2))


@st.composite
def blocks_states(draw):
    """A random blocks-world state: towers (bottom first) and maybe a held block."""
    n = draw(st.integers(1, 9))
    names = [f"b{i}" for i in range(n)]
    order = draw(st.permutations(names))
    held = draw(st.sampled_from([None, *order]))
    rest = [b for b in order if b != held]
    towers, i = [], 0
    while i < len(rest):
        h = draw(st.integers(1, 4))
        towers.append(rest[i : i + h])
        i += h
    return names, towers, held


def poses_of(names, towers, held, jitter=0.0, rng=None):
    poses = np.zeros((len(names), 7))
    for t, tower in enumerate(towers):
        for level, name in enumerate(tower):
            dx, dy = rng.uniform(-jitter, jitter, 2) if rng is not None else (0.0, 0.0)
            poses[names.index(name)] = (0.1 * t + dx, dy, TABLE + SIZE / 2 + level * SIZE, *UP)
    if held is not None:
        poses[names.index(held)] = (0.0, -0.3, TABLE + 0.3, *UP)
    return poses


def expected_atoms(towers, held):
    atoms = {"(handempty)"} if held is None else {f"(holding {held})"}
    for tower in towers:
        atoms.add(f"(ontable {tower[0]})")
        atoms.add(f"(clear {tower[-1]})")
        atoms.update(f"(on {a} {b})" for b, a in zip(tower, tower[1:], strict=False))
    return atoms


@settings(max_examples=150, deadline=None)
@given(blocks_states(), st.integers(0, 2**32 - 1))
def test_stacking_atoms_of_built_towers_are_the_towers(state, seed):
    names, towers, held = state
    poses = poses_of(names, towers, held, jitter=0.004, rng=np.random.default_rng(seed))
    assert stacking_atoms(names, poses, held, SIZE, TABLE) == expected_atoms(towers, held)


def test_a_cube_beside_another_or_two_levels_up_is_not_on_it():
    names = ["a", "b"]
    beside = np.array([(0.0, 0.0, TABLE + SIZE / 2, *UP), (0.06, 0.0, TABLE + SIZE / 2, *UP)])
    assert "(on a b)" not in stacking_atoms(names, beside, None, SIZE, TABLE)
    floating = np.array([(0.0, 0.0, TABLE + SIZE / 2, *UP), (0.0, 0.0, TABLE + 2.5 * SIZE, *UP)])
    atoms = stacking_atoms(names, floating, None, SIZE, TABLE)
    assert "(on b a)" not in atoms and "(ontable b)" not in atoms and "(clear a)" in atoms


def test_a_tilted_cube_resting_on_an_edge_still_touches_the_table():
    tilt = quaternion((1.0, 0.0, 0.0), math.pi / 4)
    lowest_offset = SIZE / 2 * math.sqrt(2)  # the centre is this high above the supporting edge
    poses = np.array([(0.0, 0.0, TABLE + lowest_offset, *tilt)])
    assert "(ontable a)" in stacking_atoms(["a"], poses, None, SIZE, TABLE)
    poses[0, 2] += 0.02
    assert "(ontable a)" not in stacking_atoms(["a"], poses, None, SIZE, TABLE)


def test_a_fallen_cube_on_the_floor_is_on_nothing():
    poses = np.array([(0.0, 0.0, SIZE / 2, *UP)])
    assert stacking_atoms(["a"], poses, None, SIZE, TABLE) == {"(clear a)", "(handempty)"}


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.1))
def test_rotation_matrices_are_rotations(q):
    quat = np.asarray(q) / np.linalg.norm(q)
    r = rotation_matrices(quat[None, :])[0]
    assert np.allclose(r @ r.T, np.eye(3), atol=1e-9)
    assert math.isclose(np.linalg.det(r), 1.0, abs_tol=1e-9)


def test_lowest_point_of_a_box_turned_upside_down_is_unchanged():
    corners = box_corners((0.02, 0.03, 0.04))
    flipped = np.array([(0.0, 0.0, 1.0, *quaternion((0.0, 1.0, 0.0), math.pi))])
    assert np.isclose(lowest_points(flipped, [corners])[0], 1.0 - 0.04)


def sorting(items_xyz, held=None, container_yaw=0.0):
    containers = ["c0", "c1"]
    container_poses = np.array(
        [(0.0, 0.2, TABLE, *quaternion((0, 0, 1), container_yaw)), (0.3, 0.2, TABLE, *UP)]
    )
    items = [f"i{k}" for k in range(len(items_xyz))]
    poses = np.array([(*xyz, *UP) for xyz in items_xyz])
    points = [box_corners((0.02, 0.02, 0.02))] * len(items)
    return sorting_atoms(items, poses, points, containers, container_poses, 0.075, 0.01, 0.045, held, TABLE)


def test_items_in_containers_on_the_table_and_held():
    atoms = sorting(
        [
            (0.05, 0.25, TABLE + 0.03),
            (0.3, 0.2, TABLE + 0.03),
            (0.0, -0.2, TABLE + 0.02),
            (0.0, -0.3, 1.0),
        ],
        held="i3",
    )
    assert atoms == {"(in i0 c0)", "(in i1 c1)", "(ontable i2)", "(holding i3)"}


def test_an_item_on_a_rim_or_outside_the_walls_is_in_nothing():
    atoms = sorting([(0.0, 0.2, TABLE + 0.07), (0.0, 0.2 + 0.09, TABLE + 0.02)])
    assert atoms == {"(handempty)", "(ontable i1)"}


def test_container_frame_is_respected():
    # (0.07, 0.07) off the centre is inside an unrotated container, outside one turned by 45 degrees
    item = [(0.07, 0.27, TABLE + 0.03)]
    assert "(in i0 c0)" in sorting(item)
    assert "(in i0 c0)" not in sorting(item, container_yaw=math.pi / 4)
