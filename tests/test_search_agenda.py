"""The goal agenda (probplan.search.agenda): its orderings on hand-made tasks, and the
layered search against brute force on random ones (it must stay complete)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from probplan import api
from probplan.outcome import Limits, Status
from probplan.search import plan
from probplan.search.agenda import goal_agenda
from probplan.task import Action, Task
from probplan.testing import cheapest_cost, execute, tasks_with_groups

ROOT = Path(__file__).resolve().parents[1]
BLOCKS = ROOT / "domains" / "blocksworld"


def task_of(atoms: str, init: str, goal: str, actions: list[Action], groups=()) -> Task:
    names = atoms.split()
    index = {name: i for i, name in enumerate(names)}
    return Task(
        name="hand-made",
        domain_name="hand-made",
        atoms=tuple(f"({n})" for n in names),
        num_basic=len(names),
        init=frozenset(index[a] for a in init.split()),
        goal_pos=tuple(index[a] for a in goal.split()),
        goal_neg=(),
        actions=tuple(actions),
        mutex_groups=tuple(tuple(index[a] for a in group.split()) for group in groups),
    )


def act(name: str, pre=(), add=(), delete=()) -> Action:
    return Action(f"({name})", tuple(pre), (), tuple(add), tuple(delete))


def test_towers_are_built_bottom_up():
    task = api.load_task(BLOCKS / "domain.pddl", BLOCKS / "stack-8.pddl")
    layers = [[task.atoms[g] for g in layer] for layer in goal_agenda(task)]
    assert layers == [
        ["(on cube_1 cube_0)", "(on cube_5 cube_4)"],
        ["(on cube_2 cube_1)", "(on cube_6 cube_5)"],
        ["(on cube_3 cube_2)"],
    ]


def test_a_needed_fact_mutex_with_a_goal_orders_it_after():
    # reaching a needs x, which no state holds with b: a goes first
    task = task_of("x a b", "x", "a b", [act("get-a", [0], [1]), act("get-b", [], [2], [0])], ["x b"])
    assert goal_agenda(task) == ((1,), (2,))


def test_an_achiever_that_always_deletes_a_goal_orders_it_after():
    task = task_of("a b", "", "a b", [act("get-a", [], [0], [1]), act("get-b", [], [1])])
    assert goal_agenda(task) == ((0,), (1,))
    # a second achiever of a that keeps b: no ordering
    kind = task_of("a b", "", "a b", [act("get-a", [], [0], [1]), act("get-b", [], [1]), act("a2", [], [0])])
    assert goal_agenda(kind) == ((0, 1),)


def test_goals_ordered_both_ways_share_a_layer():
    task = task_of("a b c", "", "a b c", [
        act("get-a", [], [0], [1]), act("get-b", [], [1], [0]), act("get-c", [], [2], [0, 1])
    ])  # fmt: skip
    assert goal_agenda(task) == ((2,), (0, 1))


def test_a_layer_into_a_dead_end_falls_back_to_the_whole_goal():
    # the agenda takes a first (a before b: reaching a needs x, mutex with b); the quick way
    # to a spends the resource r that b needs, the slow one (prepare, then slow-a) keeps it
    atoms = "x a b r s"
    actions = [
        act("quick-a", [0, 3], [1], [3]),
        act("prepare", [], [4]),
        act("slow-a", [0, 4], [1]),
        act("get-b", [3], [2], [0]),
    ]
    task = task_of(atoms, "x r", "a b", actions, ["x b"])
    assert goal_agenda(task) == ((1,), (2,))
    result = plan(task, "gbfs", "hff", goal_agenda=True)
    assert result.status is Status.SOLVED
    assert result.statistics["agenda_fallback"] is True
    assert task.is_goal(execute(task, result.plan))
    assert [task.actions[i].name for i in result.plan] == ["(prepare)", "(slow-a)", "(get-b)"]


def test_the_64_block_towers_are_planned_layer_by_layer():
    task = api.load_task(BLOCKS / "domain.pddl", ROOT / "tests" / "data" / "blocks-64-towers.pddl")
    result = plan(task, goal_agenda=True, limits=Limits.from_seconds(120))
    assert result.status is Status.SOLVED
    assert result.statistics["agenda_layers"] > 10 and not result.statistics["agenda_fallback"]
    assert task.is_goal(execute(task, result.plan))


@st.composite
def tasks_with_wide_goals(draw: st.DrawFn) -> Task:
    """Random tasks with invariant groups and up to four positive goal atoms: orderings
    between goals need several (a fifth of these tasks have more than one layer, against
    one in twenty of tasks_with_groups' own goals)."""
    task = draw(tasks_with_groups(axioms=True, costs=True))
    goal = draw(st.lists(st.sampled_from(range(task.num_basic)), min_size=1, max_size=4, unique=True))
    negative = tuple(a for a in task.goal_neg if a not in goal)
    return replace(task, goal_pos=tuple(sorted(goal)), goal_neg=negative)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tasks_with_wide_goals())
def test_the_agenda_search_is_complete_and_its_plans_reach_the_goal(task):
    result = plan(task, "gbfs", "hff", goal_agenda=True)
    event(f"layers: {min(len(goal_agenda(task)), 3)}")
    event(f"fell back: {result.statistics.get('agenda_fallback')}")
    if cheapest_cost(task) is None:
        assert result.plan is None and result.status is Status.UNSOLVABLE
    else:
        assert result.status is Status.SOLVED
        assert task.is_goal(execute(task, result.plan))
        assert result.cost == sum(task.actions[i].cost for i in result.plan)


def test_the_command_line_plans_through_the_agenda_and_refuses_it_where_it_cannot_apply(capsys):
    from probplan.cli import main

    domain, problem = str(BLOCKS / "domain.pddl"), BLOCKS / "stack-8.pddl"
    assert main(["solve", domain, str(problem), "--goal-agenda", "--json", "--quiet"]) == 0
    record = json.loads(capsys.readouterr().out)
    validation = api.validate(*api.load(domain, problem), record["plan"])
    assert record["status"] == "solved" and validation.valid
    assert main(["solve", domain, str(problem), "--goal-agenda", "--engine", "fd"]) == 31
    assert "--goal-agenda applies to --engine probplan only" in capsys.readouterr().err
    belief = str(BLOCKS / "stack-8-noisy.json")
    assert main(["solve", domain, belief, "--method", "cp", "--goal-agenda"]) == 31
    assert "--goal-agenda is for classical search" in capsys.readouterr().err
    assert main(["solve", domain, belief, "--no-goal-agenda", "--json", "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "solved"


def test_a_layer_over_its_expansion_budget_hands_over_to_the_whole_goal(monkeypatch):
    from probplan.search import agenda

    task = api.load_task(BLOCKS / "domain.pddl", BLOCKS / "stack-8.pddl")
    assert plan(task, goal_agenda=True).statistics["agenda_fallback"] is False
    monkeypatch.setattr(agenda, "LAYER_MIN_EXPANSIONS", 3)  # the first layer needs more
    result = plan(task, goal_agenda=True)
    assert result.status is Status.SOLVED and result.statistics["agenda_fallback"] is True
    assert task.is_goal(execute(task, result.plan))
    limited = plan(task, goal_agenda=True, limits=Limits(max_expansions=5))
    assert limited.status is Status.UNSOLVED and limited.expanded <= 5
