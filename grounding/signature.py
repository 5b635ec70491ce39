"""What a Symbol Grounding Network is built for: a domain, a state layout, objects, atoms.

The network's input is the simulator's continuous state vector (docs/sim.md: seven pose
numbers per object, then the gripper); its output is one probability per atom of the
dataset's *vocabulary* — every ground atom of the domain's predicates over the objects,
types respected, including never-true ones such as ``(on cube_0 cube_0)``.  The modular
network needs, per predicate, which vocabulary columns it predicts and which objects fill
each argument; :class:`Signature` computes that once, from the dataset alone, so a saved
model carries everything it needs to read a state and to write a JSON problem.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from probplan.errors import InputError
from probplan.pddl import syntax as ast

if TYPE_CHECKING:
    from probplan_sim.dataset import Dataset

GRIPPER = "gripper"  # the layout's label prefix of the gripper's entries, not an object
POSE_FIELDS = ("x", "y", "z", "qx", "qy", "qz", "qw")  # an object's entries (docs/sim.md)
GRIPPER_FIELDS = ("x", "y", "z", "closed")


@dataclass(frozen=True)
class PredicateAtoms:
    """The atoms of one predicate: where they sit in the vocabulary, which objects fill them."""

    name: str
    arity: int
    columns: np.ndarray  # int64 (atoms,): vocabulary index of each atom
    arguments: np.ndarray  # int64 (atoms, arity): object index of each argument


@dataclass(frozen=True)
class Signature:
    domain: str  # the PDDL domain's name, e.g. "blocksworld"
    labels: tuple[str, ...]  # a name per state entry, "cube_0.x" ... "gripper.closed"
    objects: tuple[str, ...]  # the objects in state-layout order
    types: tuple[str, ...]  # the PDDL type of each object
    vocabulary: tuple[str, ...]  # the atoms, an output column each

    @classmethod
    def of(cls, dataset: Dataset) -> Signature:
        from probplan_sim.symbolic import load_domain

        objects = layout_objects(dataset.labels)
        domain = load_domain(dataset.domain)
        return cls(
            domain=domain.name,
            labels=tuple(dataset.labels),
            objects=objects,
            types=object_types(domain, objects, dataset.vocabulary),
            vocabulary=tuple(dataset.vocabulary),
        )

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Signature:
        return cls(
            domain=str(data["domain"]),
            **{key: tuple(str(v) for v in data[key]) for key in ("labels", "objects", "types", "vocabulary")},
        )

    def to_json(self) -> dict[str, Any]:
        return {"domain": self.domain} | {
            key: list(getattr(self, key)) for key in ("labels", "objects", "types", "vocabulary")
        }

    @property
    def state_size(self) -> int:
        return len(self.labels)

    @property
    def typed_objects(self) -> dict[str, str]:
        """Object name → type: the JSON problem's ``objects`` section."""
        return dict(zip(self.objects, self.types, strict=True))

    @cached_property
    def pose_columns(self) -> np.ndarray:
        """int64 (objects, 7): the state entries of each object's position and orientation."""
        return self._columns([f"{o}.{f}" for f in POSE_FIELDS] for o in self.objects)

    @cached_property
    def gripper_columns(self) -> np.ndarray:
        """int64 (4,): the gripper's position and whether it holds something."""
        return self._columns([[f"{GRIPPER}.{f}" for f in GRIPPER_FIELDS]])[0]

    @cached_property
    def type_codes(self) -> np.ndarray:
        """int64 (objects,): each object's type as an index into the sorted types."""
        kinds = sorted(set(self.types))
        return np.array([kinds.index(t) for t in self.types], dtype=np.int64)

    def _columns(self, rows: Iterable[Sequence[str]]) -> np.ndarray:
        where = {label: k for k, label in enumerate(self.labels)}
        table = [list(row) for row in rows]
        missing = sorted({label for row in table for label in row} - where.keys())
        if missing:
            raise InputError(f"the state layout lacks the entries {', '.join(missing[:4])}")
        return np.array([[where[label] for label in row] for row in table], dtype=np.int64)

    @cached_property
    def predicates(self) -> tuple[PredicateAtoms, ...]:
        """The vocabulary grouped by predicate, predicates sorted by name."""
        from probplan_sim.symbolic import split_atom

        index = {name: i for i, name in enumerate(self.objects)}
        grouped: dict[str, list[tuple[int, tuple[int, ...]]]] = {}
        for column, atom in enumerate(self.vocabulary):
            predicate, args = split_atom(atom)
            grouped.setdefault(predicate, []).append((column, tuple(index[a] for a in args)))
        result = []
        for name in sorted(grouped):
            rows = grouped[name]
            arity = len(rows[0][1])
            result.append(
                PredicateAtoms(
                    name=name,
                    arity=arity,
                    columns=np.array([c for c, _ in rows], dtype=np.int64),
                    arguments=np.array([a for _, a in rows], dtype=np.int64).reshape(len(rows), arity),
                )
            )
        return tuple(result)

    def predicate_of_column(self) -> np.ndarray:
        """int64 (atoms,): the index in :attr:`predicates` of each vocabulary atom's predicate."""
        out = np.empty(len(self.vocabulary), dtype=np.int64)
        for k, predicate in enumerate(self.predicates):
            out[predicate.columns] = k
        return out

    def mismatch(self, other: Signature) -> str | None:
        """Why data of ``other`` cannot go through a model of this signature, or None."""
        if other.domain != self.domain:
            return f"the model is for domain {self.domain!r}, the data for {other.domain!r}"
        for what, mine, theirs in (
            ("state layout", self.labels, other.labels),
            ("atom vocabulary", self.vocabulary, other.vocabulary),
        ):
            if mine != theirs:
                return f"the {what} differs: {_first_difference(mine, theirs)}"
        return None


def layout_objects(labels: Sequence[str]) -> tuple[str, ...]:
    """The objects of a state layout, in order: the prefixes of ``object.field`` labels."""
    objects: list[str] = []
    for label in labels:
        name, dot, _ = label.partition(".")
        if not dot:
            raise InputError(f"state label {label!r} is not of the form OBJECT.FIELD")
        if name != GRIPPER and (not objects or objects[-1] != name):
            if name in objects:
                raise InputError(f"the state entries of object {name!r} are not contiguous")
            objects.append(name)
    return tuple(objects)


def object_types(domain: ast.Domain, objects: Sequence[str], vocabulary: Sequence[str]) -> tuple[str, ...]:
    """Each object's type: the most specific parameter type it fills in the vocabulary.

    The vocabulary holds every atom that the types allow, so an object fills exactly the
    parameters whose type is one of its type's ancestors; the most specific of those is
    its type (an object in no atom is just an ``object``).
    """
    from probplan.jsonproblem import fits
    from probplan_sim.symbolic import split_atom

    signatures = {p.name: p.params for p in domain.predicates}
    fills: dict[str, set[str]] = {name: set() for name in objects}
    for atom in vocabulary:
        predicate, args = split_atom(atom)
        params = signatures.get(predicate)
        if params is None:
            raise InputError(f"the atom {atom} uses predicate {predicate!r}, unknown to domain {domain.name}")
        if len(params) != len(args):
            raise InputError(f"the atom {atom} has {len(args)} arguments; {predicate} takes {len(params)}")
        for param, arg in zip(params, args, strict=True):
            if arg not in fills:
                raise InputError(f"the atom {atom} names {arg!r}, which the state does not describe")
            fills[arg].update(param.types)
    types = []
    for name in objects:
        candidates = fills[name] - {ast.OBJECT_TYPE}
        specific = [t for t in candidates if all(fits(domain, (t,), (u,)) for u in candidates)]
        if len(specific) > 1:
            raise InputError(f"cannot tell the type of {name!r}: it fills {', '.join(sorted(candidates))}")
        types.append(specific[0] if specific else ast.OBJECT_TYPE)
    return tuple(types)


def _first_difference(mine: Sequence[str], theirs: Sequence[str]) -> str:
    for k, (a, b) in enumerate(zip(mine, theirs, strict=False)):
        if a != b:
            return f"entry {k} is {a!r} in the model, {b!r} in the data"
    return f"the model has {len(mine)} entries, the data {len(theirs)}"
