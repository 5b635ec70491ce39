"""Long joins: actions with 10–40 parameters and up to 45 precondition atoms ground, and right.

The grounder compiles each rule's join into nested loops, and CPython compiles at most 20
nested blocks in a function; IPC domains have actions with longer preconditions than that
(probplan/ground/reachability.py continues such a join in a helper function).  The expected
ground actions come from a backtracking search over the initial facts written here, and
each ground action's precondition is checked by the lifted validator.
"""

from __future__ import annotations

import random

import pytest

from probplan.cli import main
from probplan.ground import ground
from probplan.pddl.parser import load_domain, load_problem
from probplan.validate import LiftedWorld


def _chain_task(n: int, objects: int, seed: int, unmarked: int | None = None):
    """A walk of n objects along edges (e ?x_i ?x_i+1) of a cycle with branches to dead
    ends, every third one marked (p ?x) (all objects but ``unmarked`` are), every second
    step skipping one ahead (f ?x_i ?x_i+2), the first one (ready ?x0)."""
    rng = random.Random(seed)
    atoms = [("e", i, i + 1) for i in range(n - 1)]
    atoms += [("p", i) for i in range(0, n, 3)]
    atoms += [("f", i, i + 2) for i in range(0, n - 2, 2)]
    atoms.append(("ready", 0))
    successor = {o: (o + 1) % objects for o in range(objects)}  # a cycle: few walks
    edges = {(o, successor[o]) for o in range(objects)}
    edges |= {(rng.randrange(objects), objects + k) for k in range(3)}  # branches to dead ends
    facts = {("e", *edge) for edge in edges}
    facts |= {("p", o) for o in range(objects + 3) if o != unmarked}
    facts |= {("f", o, successor[successor[o]]) for o in range(objects)}
    facts |= {("ready", o) for o in range(objects)}
    return _files(n, atoms, objects + 3, facts)


def _order_task(n: int, objects: int) -> tuple[str, str, list[tuple[str, ...]]]:
    """n parameters pairwise ordered by (lt ?x_i ?x_j), i < j: n(n-1)/2 atoms."""
    atoms = [("lt", i, j) for i in range(n) for j in range(i + 1, n)]
    facts = {("lt", a, b) for a in range(objects) for b in range(a + 1, objects)}
    return _files(n, atoms, objects, facts)


def _files(n, atoms, objects, facts) -> tuple[str, str, list[tuple[str, ...]]]:
    def text(atom, name):
        return "(" + " ".join([atom[0], *(name(a) for a in atom[1:])]) + ")"

    params = " ".join(f"?x{i}" for i in range(n))
    precondition = " ".join(text(a, lambda i: f"?x{i}") for a in atoms)
    domain = f"""(define (domain long)
  (:predicates (e ?a ?b) (f ?a ?b) (p ?a) (lt ?a ?b) (ready ?a) (done))
  (:action go :parameters ({params})
    :precondition (and {precondition})
    :effect (and (done) (not (ready ?x0)))))"""
    names = " ".join(f"o{o}" for o in range(objects))
    init = " ".join(text(f, lambda o: f"o{o}") for f in sorted(facts))
    problem = f"(define (problem p) (:domain long) (:objects {names}) (:init {init}) (:goal (done)))"
    return domain, problem, _brute_force(n, atoms, objects, facts)


def _brute_force(n, atoms, objects, facts) -> list[tuple[str, ...]]:
    """Every binding of x0..x(n-1) whose atoms are all initial facts, by backtracking."""
    checks = [[a for a in atoms if max(a[1:]) == k] for k in range(n)]  # tested once bound
    found: list[tuple[str, ...]] = []

    def extend(binding: list[int]) -> None:
        if len(binding) == n:
            found.append(tuple(f"o{o}" for o in binding))
            return
        for value in range(objects):
            binding.append(value)
            if all((a[0], *(binding[i] for i in a[1:])) in facts for a in checks[len(binding) - 1]):
                extend(binding)
            binding.pop()

    extend([])
    return found


@pytest.mark.parametrize(
    ("n", "make"),
    [
        (10, lambda: _chain_task(10, 7, seed=1, unmarked=2)),
        (25, lambda: _chain_task(25, 9, seed=2, unmarked=4)),
        (40, lambda: _chain_task(40, 11, seed=3)),
        (100, lambda: _chain_task(100, 11, seed=4)),  # 9 s CPU before the join orders used a heap, 1.5 s
        (10, lambda: _order_task(10, 13)),  # 45 atoms over 10 parameters
    ],
)
def test_long_preconditions_ground_to_exactly_the_applicable_actions(tmp_path, n, make):
    domain_text, problem_text, expected = make()
    assert expected, "the generated task should have applicable actions"
    (tmp_path / "d.pddl").write_text(domain_text)
    (tmp_path / "p.pddl").write_text(problem_text)
    domain = load_domain(tmp_path / "d.pddl")
    problem = load_problem(tmp_path / "p.pddl", domain)
    task = ground(domain, problem, prune_irrelevant=False)
    names = sorted(a.name for a in task.actions)
    assert names == sorted("(go " + " ".join(args) + ")" for args in expected)
    world = LiftedWorld(domain, problem)
    state = world.initial(problem)
    for args in expected:
        assert world.step("go", args, state) is not None
    assert main(["ground", str(tmp_path / "d.pddl"), str(tmp_path / "p.pddl"), "--quiet"]) == 0
