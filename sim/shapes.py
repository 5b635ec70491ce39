"""The rigid shapes of the two scenes, described once and built in any physics client.

A shape knows what the geometry code needs without asking the physics engine: its
half height (to rest it on a surface), its footprint radius (to keep objects apart on the
table) and a few support points in its own frame (the lowest one, after rotation, tells
whether the object touches the table).  ``build`` turns it into PyBullet collision and
visual shapes; bodies of one shape share one collision shape.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pybullet as p

from probplan_sim.geometry import box_corners

Rgba = tuple[float, float, float, float]


@dataclass(frozen=True)
class Box:
    half_extents: tuple[float, float, float]

    @property
    def half_height(self) -> float:
        return self.half_extents[2]

    @property
    def footprint_radius(self) -> float:
        return math.hypot(self.half_extents[0], self.half_extents[1])

    centre_of_mass = (0.0, 0.0, 0.0)

    @cached_property
    def support_points(self) -> np.ndarray:
        return box_corners(self.half_extents)

    def build(self, client: int, rgba: Rgba) -> tuple[int, int]:
        he = list(self.half_extents)
        collision = p.createCollisionShape(p.GEOM_BOX, halfExtents=he, physicsClientId=client)
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=he, rgbaColor=rgba, physicsClientId=client)
        return collision, visual


@dataclass(frozen=True)
class Cylinder:
    """An upright cylinder (axis along the body's z)."""

    radius: float
    height: float

    @property
    def half_height(self) -> float:
        return self.height / 2

    @property
    def footprint_radius(self) -> float:
        return self.radius

    centre_of_mass = (0.0, 0.0, 0.0)

    @cached_property
    def support_points(self) -> np.ndarray:
        angles = np.linspace(0.0, 2 * math.pi, 16, endpoint=False)
        ring = np.stack([self.radius * np.cos(angles), self.radius * np.sin(angles)], axis=1)
        return np.concatenate(
            [np.column_stack([ring, np.full(16, z)]) for z in (-self.half_height, self.half_height)]
        )

    def build(self, client: int, rgba: Rgba) -> tuple[int, int]:
        collision = p.createCollisionShape(
            p.GEOM_CYLINDER, radius=self.radius, height=self.height, physicsClientId=client
        )
        visual = p.createVisualShape(
            p.GEOM_CYLINDER,
            radius=self.radius,
            length=self.height,
            rgbaColor=rgba,
            physicsClientId=client,
        )
        return collision, visual


@dataclass(frozen=True)
class ConvexMesh:
    """A convex solid given by its corners and its triangular faces (counter-clockwise seen
    from outside), centred so that its bounding box is symmetric in z."""

    vertices: tuple[tuple[float, float, float], ...]
    faces: tuple[tuple[int, int, int], ...]

    @classmethod
    def prism(cls, sides: int, circumradius: float, height: float) -> ConvexMesh:
        """A right prism over a regular polygon (3 sides: a triangular prism)."""
        h = height / 2
        ring = [
            (
                circumradius * math.cos(2 * math.pi * k / sides + math.pi / 2),
                circumradius * math.sin(2 * math.pi * k / sides + math.pi / 2),
            )
            for k in range(sides)
        ]
        vertices = tuple((x, y, -h) for x, y in ring) + tuple((x, y, h) for x, y in ring)
        faces: list[tuple[int, int, int]] = []
        for k in range(1, sides - 1):
            faces.append((0, k + 1, k))  # bottom, seen from below
            faces.append((sides, sides + k, sides + k + 1))  # top
        for k in range(sides):
            j = (k + 1) % sides
            faces += [(k, j, sides + j), (k, sides + j, sides + k)]
        return cls(vertices, tuple(faces))

    @classmethod
    def pyramid(cls, base: float, height: float) -> ConvexMesh:
        """A square pyramid standing on its base."""
        b, h = base / 2, height / 2
        vertices = ((-b, -b, -h), (b, -b, -h), (b, b, -h), (-b, b, -h), (0.0, 0.0, h))
        faces = ((0, 2, 1), (0, 3, 2), (0, 1, 4), (1, 2, 4), (2, 3, 4), (3, 0, 4))
        return cls(vertices, faces)

    @property
    def half_height(self) -> float:
        return max(v[2] for v in self.vertices)

    @cached_property
    def centre_of_mass(self) -> tuple[float, float, float]:
        """The solid's centroid (a pyramid's is a quarter up, not half): where Bullet must
        put the mass, or the body rocks on its base for ever."""
        corners = np.array(self.vertices)
        volume, moment = 0.0, np.zeros(3)
        for face in self.faces:
            a, b, c = corners[list(face)]
            v = float(np.dot(a, np.cross(b, c))) / 6.0  # signed volume of (origin, a, b, c)
            volume += v
            moment += v * (a + b + c) / 4.0
        x, y, z = moment / volume
        return (float(x), float(y), float(z))

    @property
    def footprint_radius(self) -> float:
        return max(math.hypot(v[0], v[1]) for v in self.vertices)

    @cached_property
    def support_points(self) -> np.ndarray:
        return np.array(self.vertices)

    def build(self, client: int, rgba: Rgba) -> tuple[int, int]:
        vertices = [list(v) for v in self.vertices]
        collision = p.createCollisionShape(p.GEOM_MESH, vertices=vertices, physicsClientId=client)
        # Flat shading needs one vertex per face corner, each with its face's normal.
        corners, normals = [], []
        for face in self.faces:
            a, b, c = (np.array(self.vertices[i]) for i in face)
            normal = np.cross(b - a, c - a)
            normal /= np.linalg.norm(normal)
            corners += [list(a), list(b), list(c)]
            normals += [list(normal)] * 3
        visual = p.createVisualShape(
            p.GEOM_MESH,
            vertices=corners,
            indices=list(range(len(corners))),
            normals=normals,
            rgbaColor=rgba,
            physicsClientId=client,
        )
        return collision, visual


@dataclass(frozen=True)
class Bin:
    """An open box: a floor and four walls, its frame at the centre of the floor's underside."""

    inner: float  # side of the square inside
    wall_height: float  # from the floor's top to the rim
    wall: float = 0.01  # thickness of the walls and the floor

    @property
    def floor_top(self) -> float:
        return self.wall

    @property
    def rim(self) -> float:
        return self.wall + self.wall_height

    @property
    def outer(self) -> float:
        return self.inner + 2 * self.wall

    centre_of_mass = (0.0, 0.0, 0.0)  # static: the mass never matters

    def build(self, client: int, rgba: Rgba) -> tuple[int, int]:
        half_outer, t = self.outer / 2, self.wall / 2
        wall_z = self.wall + self.wall_height / 2
        boxes = [
            ([half_outer, half_outer, t], [0.0, 0.0, t]),  # floor
            ([t, half_outer, self.wall_height / 2], [half_outer - t, 0.0, wall_z]),
            ([t, half_outer, self.wall_height / 2], [-(half_outer - t), 0.0, wall_z]),
            ([half_outer - 2 * t, t, self.wall_height / 2], [0.0, half_outer - t, wall_z]),
            ([half_outer - 2 * t, t, self.wall_height / 2], [0.0, -(half_outer - t), wall_z]),
        ]
        extents = [e for e, _ in boxes]
        offsets = [o for _, o in boxes]
        collision = p.createCollisionShapeArray(
            [p.GEOM_BOX] * len(boxes),
            halfExtents=extents,
            collisionFramePositions=offsets,
            physicsClientId=client,
        )
        visual = p.createVisualShapeArray(
            [p.GEOM_BOX] * len(boxes),
            halfExtents=extents,
            visualFramePositions=offsets,
            rgbaColors=[list(rgba)] * len(boxes),
            physicsClientId=client,
        )
        return collision, visual


Shape = Box | Cylinder | ConvexMesh
