"""The decoder against brute force: the most probable valid (state, goal) pair, by enumeration.

The brute force is written from the definition in probplan/belief/decode.py's docstring,
not from the decoder's rows: every assignment of the state's atoms and of the goal's scope
is enumerated, the invariant groups checked (at most one; exactly one where the rule says),
the counts of count-preserving groups matched between state and goal, and the most probable
pair kept.  Tasks: both project domains (JSON beliefs) and small IPC problems with random
beliefs over their atoms.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from probplan import api
from probplan.belief.decode import TIE_BREAK, Decoder, broken_groups, exactly_one
from probplan.belief.goal import GoalDistribution
from probplan.jsonproblem import ground_json_problem, parse_json_problem
from probplan.pddl.parser import load_domain

pytest.importorskip("highspy")

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data" / "benchmarks"


def _json_task(domain_name: str, objects: dict[str, str], atoms: list[str]):
    import json

    domain = load_domain(str(ROOT / "domains" / domain_name / "domain.pddl"))
    text = json.dumps({"objects": objects, "init": {a: 0.5 for a in atoms}, "goal": {atoms[0]: 0.5}})
    return ground_json_problem(domain, parse_json_problem(text, "<test>", domain)).task


def _blocks3():
    blocks = ["a", "b", "c"]
    atoms = ["(handempty)"] + [f"({p} {x})" for x in blocks for p in ("ontable", "clear", "holding")]
    atoms += [f"(on {x} {y})" for x in blocks for y in blocks if x != y]
    return _json_task("blocksworld", dict.fromkeys(blocks, "block"), atoms)


def _sorting():
    objects = {"i0": "item", "i1": "item", "c0": "container", "c1": "container"}
    atoms = ["(handempty)"] + [f"({p} {i})" for i in ("i0", "i1") for p in ("ontable", "holding")]
    atoms += [f"(in {i} {c})" for i in ("i0", "i1") for c in ("c0", "c1")]
    return _json_task("sorting", objects, atoms)


def _ipc(domain_dir: str, problem: str):
    domain, parsed = api.load(DATA / domain_dir / "domain.pddl", DATA / domain_dir / problem)
    return api.ground(domain, parsed)


TASKS = {
    "blocks3": _blocks3,
    "sorting": _sorting,
    "gripper": lambda: _ipc("gripper", "prob01.pddl"),
    "rovers": lambda: _ipc("rovers", "p01.pddl"),
    "satellite": lambda: _ipc("satellite", "p01-pfile1.pddl"),
    "visitall": lambda: _ipc("visitall-opt11-strips", "problem02-full.pddl"),
}
_cache: dict = {}


def task_named(name: str):
    if name not in _cache:
        _cache[name] = TASKS[name]()
    return _cache[name]


def _assignments(n: int) -> np.ndarray:
    return np.array(list(itertools.product((False, True), repeat=n)), dtype=bool).reshape(-1, n)


def brute_force(task, initial: np.ndarray, goal: GoalDistribution) -> float:
    """log P of the most probable valid pair, by enumeration."""
    n = task.num_basic
    one = exactly_one(task, initial)
    listed = set(goal.index[goal.index >= 0].tolist())
    scope = sorted(listed | {a for g in task.invariants if listed & set(g.atoms) for a in g.atoms})
    states = _assignments(n)
    state_ok = np.ones(len(states), dtype=bool)
    for g, exact in zip(task.invariants, one, strict=True):
        count = states[:, list(g.atoms)].sum(axis=1)
        state_ok &= (count == 1) if exact else (count <= 1)
    goals = _assignments(len(scope))
    goal_ok = np.ones(len(goals), dtype=bool)
    position = {a: j for j, a in enumerate(scope)}
    coupled = []
    for g, exact in zip(task.invariants, one, strict=True):
        inside = [position[a] for a in g.atoms if a in position]
        if not inside:
            continue
        count = goals[:, inside].sum(axis=1)
        if len(inside) < len(g.atoms):
            goal_ok &= count <= 1
            continue
        goal_ok &= (count == 1) if exact else (count <= 1)
        if g.count_preserving:
            coupled.append((g, inside))
    # atoms no valid action adds (deletes) are true (false) in the goal only if they are now
    groups_of = {a: {k for k, g in enumerate(task.invariants) if a in g.atoms} for a in range(n)}
    added, deleted = set(), set()
    for action in task.actions:
        pre = sorted(set(action.pre_pos))
        if any(groups_of[x] & groups_of[y] for x, y in itertools.combinations(pre, 2)):
            continue  # never applicable in a valid state
        added.update(action.add, *(e.add for e in action.conditional))
        deleted.update(action.delete, *(e.delete for e in action.conditional))
    monotone = [(a, position[a]) for a in scope if a not in added or a not in deleted]
    p = np.clip(initial, 1e-9, 1 - 1e-9)
    state_logp = np.where(states, np.log(p), np.log1p(-p)).sum(axis=1)
    # goal: listed atoms by their targets, unlisted scope atoms free but for a tie-break
    # towards the belief (relative to false, which is how the decoder's objective counts them)
    weights = np.zeros((len(scope), 2))
    target = {int(i): float(t) for i, t in zip(goal.index, goal.target, strict=True) if i >= 0}
    for a, j in position.items():
        q = np.clip(target.get(a, initial[a]), 1e-9, 1 - 1e-9)
        if a in target:
            weights[j] = (np.log1p(-q), np.log(q))
        else:
            weights[j] = (0.0, TIE_BREAK * (np.log(q) - np.log1p(-q)))
    goal_logp = np.where(goals, weights[:, 1], weights[:, 0]).sum(axis=1)
    best_state: dict[tuple, float] = {}
    for k in np.flatnonzero(state_ok):
        key = tuple(int(states[k, list(g.atoms)].sum()) for g, _ in coupled)
        key += tuple(bool(states[k, a]) for a, _ in monotone)
        best_state[key] = max(best_state.get(key, -np.inf), state_logp[k])
    best = -np.inf
    for k in np.flatnonzero(goal_ok):
        counts = tuple(int(goals[k, inside].sum()) for _, inside in coupled)
        for key, value in best_state.items():
            if key[: len(counts)] != counts:
                continue
            now = key[len(counts) :]
            if all(
                (a in added or goals[k, j] <= x) and (a in deleted or goals[k, j] >= x)
                for (a, j), x in zip(monotone, now, strict=True)
            ):
                best = max(best, value + goal_logp[k])
    return best


def _distribution(task, atoms: list[int], targets: list[float]) -> GoalDistribution:
    return GoalDistribution(
        atoms=tuple(task.atoms[a] for a in atoms),
        index=np.array(atoms, dtype=np.int64),
        constant=np.zeros(len(atoms)),
        target=np.array(targets, dtype=np.float64),
    )


probability = st.one_of(st.sampled_from([0.0, 1.0, 0.5]), st.floats(0.0, 1.0))


@st.composite
def problems(draw):
    name = draw(st.sampled_from(sorted(TASKS)))
    task = task_named(name)
    n = task.num_basic
    initial = np.array(draw(st.lists(probability, min_size=n, max_size=n)))
    goal_atoms = draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=min(n, 6), unique=True))
    targets = draw(st.lists(probability, min_size=len(goal_atoms), max_size=len(goal_atoms)))
    return task, initial, _distribution(task, goal_atoms, targets)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problems())
def test_best_reading_equals_brute_force(problem):
    task, initial, goal = problem
    decoder = Decoder(task, initial, goal)
    reading = decoder.best()
    one = exactly_one(task, initial)
    for g, exact in zip(task.invariants, one, strict=True):
        count = int(reading.state[list(g.atoms)].sum())
        assert count == 1 if exact else count <= 1, [task.atoms[a] for a in g.atoms]
    assert not broken_groups(task, reading.state)
    expected = brute_force(task, initial, goal)
    # the decoder's objective includes unlisted scope atoms' weights; compare like with like
    assert reading.log_probability == pytest.approx(expected, abs=1e-6)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problems())
def test_readings_come_in_order_and_differ(problem):
    task, initial, goal = problem
    decoder = Decoder(task, initial, goal)
    readings = list(itertools.islice(decoder.readings(), 4))
    values = [r.log_probability for r in readings]
    # in order, up to the integer program's tolerance
    assert all(later <= earlier + 1e-6 for earlier, later in itertools.pairwise(values))
    assert values[0] == pytest.approx(brute_force(task, initial, goal), abs=1e-6)
    keys = {(r.state.tobytes(), r.goal.tobytes()) for r in readings}
    assert len(keys) == len(readings)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problems())
def test_an_excluded_goal_is_never_read_again(problem):
    task, initial, goal = problem
    decoder = Decoder(task, initial, goal)
    readings = decoder.readings()
    first = next(readings)
    decoder.exclude_goal(first)
    listed = goal.index >= 0
    for later in itertools.islice(readings, 3):
        assert (later.goal[listed] != first.goal[listed]).any()
        assert later.log_probability <= first.log_probability + 1e-6


def test_crisp_valid_belief_decodes_to_itself():
    task = task_named("gripper")
    initial = np.zeros(task.num_basic)
    initial[list(task.init)] = 1.0
    goal = _distribution(task, list(task.goal_pos), [1.0] * len(task.goal_pos))
    reading = Decoder(task, initial, goal).best()
    assert set(np.flatnonzero(reading.state)) == set(task.init)
    assert reading.goal.all()


def test_figure_3_readings():
    """3(a): the goal gains (on h g), which the SGN read at 0.42; 3(b): of (on e a) 0.9 and
    (clear a) 0.74 the goal keeps (on e a) only."""
    domain = load_domain(str(ROOT / "domains/blocksworld/domain.pddl"))
    for name, present, absent in (
        ("figure3a-missing-on-h-g.json", "(on h g)", "(clear g)"),
        ("figure3b-on-e-a-and-clear-a.json", "(on e a)", "(clear a)"),
    ):
        from probplan.jsonproblem import load_json_problem

        belief = ground_json_problem(domain, load_json_problem(ROOT / "domains/blocksworld" / name, domain))
        reading = Decoder(belief.task, belief.initial, belief.goal).best()
        true_goal = {belief.goal.atoms[j] for j in np.flatnonzero(reading.goal)}
        assert present in true_goal and absent not in true_goal


def test_exactly_one_rule():
    """A count-preserving law is exactly one when most of its groups show an atom at p ≥ 0.5;
    a group whose atoms are all at p = 0 stays at most one."""
    task = task_named("blocks3")
    initial = np.zeros(task.num_basic)
    assert not exactly_one(task, initial).any()
    index = task.atom_index
    for atom in ("(handempty)", "(ontable a)", "(ontable b)", "(ontable c)", "(clear a)", "(clear b)"):
        initial[index[atom]] = 0.9
    initial[index["(clear c)"]] = 0.3  # c's top group: nothing at 0.5, but its law is shown
    one = exactly_one(task, initial)
    assert one.all()
    initial[index["(clear c)"]] = 0.0
    for g, exact in zip(task.invariants, exactly_one(task, initial), strict=True):
        if all(initial[a] == 0.0 for a in g.atoms):
            assert not exact


def test_count_preservation_of_invariants(tmp_path):
    """{handempty, holding(*)} keeps its count under every action; {ontable(x), holding(x)}
    does not once an action destroys the held object."""
    (tmp_path / "domain.pddl").write_text(
        """(define (domain drop) (:predicates (holding ?x) (handempty) (ontable ?x))
          (:action pick :parameters (?x) :precondition (and (ontable ?x) (handempty))
            :effect (and (holding ?x) (not (ontable ?x)) (not (handempty))))
          (:action put :parameters (?x) :precondition (holding ?x)
            :effect (and (ontable ?x) (handempty) (not (holding ?x))))
          (:action destroy :parameters (?x) :precondition (holding ?x)
            :effect (and (handempty) (not (holding ?x)))))"""
    )
    (tmp_path / "p.pddl").write_text(
        "(define (problem p) (:domain drop) (:objects a b) (:init (ontable a) (ontable b) (handempty))"
        " (:goal (handempty)))"
    )
    domain, problem = api.load(tmp_path / "domain.pddl", tmp_path / "p.pddl")
    task = api.ground(domain, problem, prune_irrelevant=False)
    laws = {tuple(sorted(task.atoms[a] for a in g.atoms)): g.count_preserving for g in task.invariants}
    assert laws[("(handempty)", "(holding a)", "(holding b)")] is True
    assert laws[("(holding a)", "(ontable a)")] is False


def _blocks_belief(init: dict[str, float], goal: dict[str, float]):
    objects = {"a": "block", "b": "block", "c": "block"}
    return api.belief_problem(ROOT / "domains/blocksworld/domain.pddl", objects, init, goal)


def test_exactly_one_laws_that_cannot_hold_together_fall_back_to_at_most_one():
    """A partial belief (found by random edits) whose reachable atoms cannot fill every
    exactly-one group at once: every group is then read as at most one."""
    problem = _blocks_belief(
        {"(clear b)": 0.1, "(on b c)": 0.6, "(on b a)": 0.1, "(on a b)": 0.9},
        {"(on b a)": 0.3, "(ontable b)": 0.7, "(on a b)": 0.7, "(ontable c)": 1.0, "(on b c)": 0.7},
    )
    decoder = Decoder(problem.task, problem.initial, problem.goal)
    assert exactly_one(problem.task, problem.initial).any()
    reading = decoder.best()
    assert not decoder.exactly_one.any() and not broken_groups(problem.task, reading.state)
    assert api.plan_belief(problem, samples=4).status in ("solved", "unsolved")


def test_a_belief_with_nothing_uncertain_in_the_task_decodes_to_the_empty_reading():
    problem = _blocks_belief({"(on b c)": 1.0, "(holding a)": 0.0}, {"(handempty)": 1.0, "(holding b)": 0.7})
    assert problem.task.num_basic == 0
    reading = api.decode_belief(problem)
    assert len(reading.state) == 0 and list(reading.goal) == [True, True]  # their wanted values
