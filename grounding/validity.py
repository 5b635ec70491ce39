"""Which discretised SGN states are impossible in the domain: the paper's "invalid states".

A thresholded SGN output can hold ``(on a b)`` and ``(clear b)`` together, which no state of
the blocks world does (paper, section IV-C).  Deciding validity exactly is a satisfiability
problem; the domain-independent check here uses the mutex invariants the grounder already
synthesises from the domain's actions (probplan/ground/invariants.py): groups of atoms of which at
most one can be true in any reachable state, such as ``{clear(y), on(*, y), holding(y)}``.
A state with two true atoms of one group is invalid.  For the blocks world the groups are
exactly the paper's three manual rules (nothing on a block that is clear, a block on one
thing only, one block on top of another at most), for sorting its rule (an item in one
place only).  It catches "at most one" violations; a state missing an atom that some group
needs (a block on nothing and not held) is not flagged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from probplan_grounding.signature import Signature


@dataclass(frozen=True)
class MutexCheck:
    membership: np.ndarray  # bool (atoms, groups): atom j belongs to mutex group g
    groups: tuple[tuple[str, ...], ...]  # the atoms of each group, for messages

    @classmethod
    def of(cls, signature: Signature, reachable: frozenset[str]) -> MutexCheck:
        """The groups of the domain's invariants that hold in ``reachable`` (a real state)."""
        from probplan.ground import normalize as nz
        from probplan.ground.invariants import find_invariants, mutex_keys
        from probplan_sim.symbolic import load_domain, problem, split_atom

        domain = load_domain(signature.domain)
        normal = nz.normalize(domain, problem("mutex", domain.name, signature.typed_objects, reachable, ()))
        keys = mutex_keys(find_invariants(normal, [split_atom(a) for a in reachable]))
        instances: dict[tuple[int, tuple[str, ...]], list[int]] = {}
        for column, atom in enumerate(signature.vocabulary):
            predicate, args = split_atom(atom)
            for invariant, order in keys.get(predicate, ()):
                instances.setdefault((invariant, tuple(args[i] for i in order)), []).append(column)
        groups = [columns for columns in instances.values() if len(columns) > 1]
        membership = np.zeros((len(signature.vocabulary), len(groups)), dtype=bool)
        for g, columns in enumerate(groups):
            membership[columns, g] = True
        names = tuple(tuple(signature.vocabulary[c] for c in columns) for columns in groups)
        return cls(membership, names)

    def invalid(self, truth: np.ndarray) -> np.ndarray:
        """bool per state (rows of ``truth``, bool (states, atoms)): some group has two true atoms."""
        counts = truth.astype(np.int64) @ self.membership.astype(np.int64)
        return (counts > 1).any(axis=-1)
