"""NTG, the paper's main baseline: the conjugate task graph of a demonstration, its
completion (the training target and the learned model), the execution engine, one cell."""

from __future__ import annotations

import csv
import json
import random
from functools import cache
from pathlib import Path

import numpy as np
import pytest
import torch

from probplan.cli import main
from probplan_grounding.labels import SymbolicStates
from probplan_grounding.ntg import NeuralTaskGraph, NTGConfig
from probplan_grounding.policy import STOP
from probplan_grounding.reordering import reordered_states
from probplan_grounding.signature import Signature
from probplan_grounding.task_graph import END, START, TaskGraph, ValidOrders, node_of
from probplan_sim.dataset import Dataset
from probplan_sim.env import TABLE_TOP, StateLayout
from probplan_sim.tasks import SortingTask

TWO_ITEMS = (
    "(pick-from-table item_0)",
    "(put-in item_0 container_2)",
    "(pick-from-table item_1)",
    "(put-in item_1 container_0)",
)
TWO_ITEM_TASK = SortingTask("two", (0, 1), (2, 0, 1, 3))
SMALL = NTGConfig(hidden=32, embedding=16, steps=600, demos_per_batch=3)


@pytest.fixture(autouse=True)
def one_thread():
    torch.set_num_threads(1)


@cache
def two_item_task() -> Dataset:
    """Eight scenes of one two-item sorting task (item 0 → container 2, item 1 → container 0),
    every item on the table, recorded by the expert planner."""
    from probplan_sim import ObjectSortingEnv, record

    with ObjectSortingEnv(2, shadows=False) as env:
        return Dataset.of(env, [record(env, TWO_ITEM_TASK, seed=seed, preplaced=0) for seed in range(8)])


def test_the_graph_of_a_demonstration_is_its_path():
    graph = TaskGraph.of_demonstration(TWO_ITEMS)
    assert graph.nodes == (
        START,
        "(pick item_0)",
        "(put-in item_0 container_2)",
        "(pick item_1)",
        "(put-in item_1 container_0)",
        END,
    )
    assert graph.path == (0, 1, 2, 3, 4, 5)
    assert graph.edges == {(0, 1), (1, 2), (2, 3), (3, 4), (4, 5)}
    assert graph.steps == (0, 1, 2, 3, 4, 4)
    assert graph.successors(2) == (3,)


def test_a_pick_node_names_the_object_not_where_it_is_picked_from():
    assert node_of("(pick-from-container item_3 container_1)") == node_of("(pick-from-table item_3)")
    assert node_of("(unstack cube_1 cube_2)") == node_of("(pick-up cube_1)") == "(pick cube_1)"
    assert node_of("(stack cube_1 cube_2)") == "(stack cube_1 cube_2)"


def test_completion_can_only_add_edges_between_nodes_of_the_graph():
    graph = TaskGraph.of_demonstration(TWO_ITEMS)
    assert graph.with_edges([(2, 1)]).edges == graph.edges | {(2, 1)}
    for bad in [(1, 1), (3, 0), (5, 2), (2, 6), (-1, 2)]:
        with pytest.raises(ValueError, match="do not join two nodes"):
            graph.with_edges([bad])


def valid_orders_of_the_first_demonstration():
    """The first two-item demonstration, its path graph and the valid orders of its task."""
    dataset = two_item_task()
    demo = dataset.demos[0]
    labelling = SymbolicStates.of(Signature.of(dataset))
    task, index = labelling.task, labelling.task.atom_index
    graph = TaskGraph.of_demonstration(demo.actions)
    start = task.derive(index[a] for a in demo.atoms(0, labelling.vocabulary))
    goal = frozenset(index[a] for a in demo.task["goal"])
    return demo, graph, ValidOrders(graph, task, start, goal)


def test_the_complete_graph_and_the_next_actions_are_every_valid_order_and_nothing_else():
    demo, graph, orders = valid_orders_of_the_first_demonstration()
    named = {(graph.nodes[i], graph.nodes[j]) for i, j in orders.edges()}
    pick0, put0, pick1, put1 = (
        "(pick item_0)",
        "(put-in item_0 container_2)",
        "(pick item_1)",
        "(put-in item_1 container_0)",
    )
    assert named == {
        (START, pick0),
        (START, pick1),
        (pick0, put0),
        (pick1, put1),
        (put0, pick1),
        (put1, pick0),
        (put0, END),
        (put1, END),
    }
    first, second = "(pick-from-table item_0)", "(pick-from-table item_1)"
    assert demo.actions[0::2] == (first, second)  # the expert took item 0 first
    assert orders.next_actions(demo.actions) == [
        {first, second},  # either item may come first
        {demo.actions[1]},
        {second},
        {demo.actions[3]},
        set(),  # only STOP
    ]


@pytest.fixture(scope="module")
def trained() -> NeuralTaskGraph:
    dataset = two_item_task()
    labelling = SymbolicStates.of(Signature.of(dataset))
    training = Dataset(dataset.domain, dataset.labels, dataset.vocabulary, dataset.demos[:7])
    return NeuralTaskGraph.fit(training, [a.name for a in labelling.task.actions], SMALL)


def test_the_interpreter_reads_the_demonstrated_path_of_an_unseen_scene(trained):
    demo = two_item_task().demos[7]
    shown = TaskGraph.of_demonstration(demo.actions)
    for complete in (True, False):
        prepared = trained.prepare(demo, complete=complete)
        assert (prepared.graph.nodes, prepared.graph.path) == (shown.nodes, shown.path)
        assert prepared.graph.edges >= shown.edges
        assert all(prepared.graph.allowed(i, j) for i, j in prepared.graph.edges)


def test_a_trained_engine_follows_a_path_graph_to_the_goal_in_unseen_scenes(trained):
    """The demonstrated path, not completed: the engine executes it in scenes it has not seen.
    (Completed, it may open the other order, after which the training scenes, all done in
    one order, never showed the state it reaches: a weakness docs/experiments.md reports.)"""
    from probplan_sim import ObjectSortingEnv

    prepared = trained.prepare(two_item_task().demos[7], complete=False)
    with ObjectSortingEnv(2, shadows=False) as env:
        for seed in (100, 101):
            state = env.reset(TWO_ITEM_TASK, seed=seed, preplaced=0)
            done = []
            while len(done) < 8 and (action := trained.next_action(prepared, state)) != STOP:
                outcome = env.execute(action)
                assert outcome.succeeded, f"{action} rejected after {done}"
                done.append(action)
                state = outcome.state
            assert TWO_ITEM_TASK.goal() <= env.symbols() and len(done) == 4


@cache
def wrong_item_scenes() -> Dataset:
    """Four scenes of the two-item task with one item in a wrong container, recorded by the
    expert, who takes that item out first (seeds 1 and 2: item 0; 3 and 7: item 1)."""
    from probplan_sim import ObjectSortingEnv, record

    with ObjectSortingEnv(2, shadows=False) as env:
        return Dataset.of(env, [record(env, TWO_ITEM_TASK, seed=seed, preplaced=1) for seed in (1, 2, 3, 7)])


@pytest.fixture(scope="module")
def trained_with_wrong_items() -> NeuralTaskGraph:
    table, wrong = two_item_task(), wrong_item_scenes()
    labelling = SymbolicStates.of(Signature.of(table))
    training = Dataset(table.domain, table.labels, table.vocabulary, table.demos[:4] + wrong.demos)
    return NeuralTaskGraph.fit(training, [a.name for a in labelling.task.actions], SMALL)


def test_the_engine_takes_an_item_out_of_a_wrong_container_after_placing_another(trained_with_wrong_items):
    """The demonstration (every item on the table) does item 0 first; the test scenes have
    item 1 in a wrong container and item 0 on the table, so following the demonstration
    leaves item 1 wrong once item 0 is placed — a state no training demonstration shows
    (the expert fixes a wrong item first), only the other valid orders NTG also trains along
    (grounding/reordering.py).  Trained on the expert's orders alone (``reorderings=0``),
    the engine stopped at once in both scenes.  On the demonstrated path (completed, the
    engine still stops once every item is in some container: docs/experiments.md, "NTG").
    Rejected actions are masked as in the experiments' loop."""
    from probplan_sim import ObjectSortingEnv

    ntg = trained_with_wrong_items
    prepared = ntg.prepare(two_item_task().demos[7], complete=False)
    with ObjectSortingEnv(2, shadows=False) as env:
        for seed in (10, 11):
            state = env.reset(TWO_ITEM_TASK, seed=seed, preplaced=1)
            assert env.symbols() >= {"(ontable item_0)"} and not env.symbols() & TWO_ITEM_TASK.goal()
            done, rejected = [], []
            while len(done) < 12 and (action := ntg.next_action(prepared, state, rejected)) != STOP:
                outcome = env.execute(action)
                done.append(action)
                rejected = [] if outcome.succeeded else [*rejected, action]
                state = outcome.state
            assert TWO_ITEM_TASK.goal() <= env.symbols(), f"seed {seed}: {done}"
            assert any(a.startswith("(pick-from-container item_1") for a in done)


def test_another_order_observed_reads_as_the_states_the_domain_predicts_along_it():
    """The observations reordering composes from the demonstration's states are what the
    scene's own geometry reads as the symbolic states of the new order (Algorithm 1's
    labels of it); an order the demonstration cannot give poses for is refused."""
    from probplan_sim.geometry import sorting_atoms
    from probplan_sim.sorting import BIN, CONTAINERS, ITEM_SHAPES
    from probplan_sim.tasks import CATEGORIES

    dataset = wrong_item_scenes()
    demo = dataset.demos[2]  # item 1 starts in container 3: the expert takes it out first
    assert demo.actions[0] == "(pick-from-container item_1 container_3)"
    order = (*demo.actions[2:], *demo.actions[:2])  # item 0 first instead
    signature = Signature.of(dataset)
    layout, labelling = StateLayout(signature.objects), SymbolicStates.of(signature)
    states = reordered_states(layout, demo.states, demo.actions, order)
    labels = labelling(demo.atoms(0, labelling.vocabulary), order)
    items = TWO_ITEM_TASK.items
    shapes = [ITEM_SHAPES[CATEGORIES[c]].support_points for c in TWO_ITEM_TASK.categories]
    assert len(states) == len(order) + 1 and not np.array_equal(states[1:], demo.states[1:])
    for state, row in zip(states, labels, strict=True):
        predicted = set(np.asarray(labelling.vocabulary)[row].tolist())
        held = next((a[9:-1] for a in predicted if a.startswith("(holding")), None)
        read = sorting_atoms(
            items,
            np.array([state[layout.pose(i)] for i in items]),
            shapes,
            CONTAINERS,
            np.array([state[layout.pose(c)] for c in CONTAINERS]),
            BIN.inner / 2,
            BIN.floor_top,
            BIN.rim,
            held,
            TABLE_TOP,
        )
        assert read == predicted
    picked_elsewhere = ("(pick-from-table item_1)", *order[1:])
    assert reordered_states(layout, demo.states, demo.actions, picked_elsewhere) is None


def test_a_drawn_order_is_a_valid_order_and_both_orders_are_drawn():
    demo, _, orders = valid_orders_of_the_first_demonstration()
    rng = random.Random(0)
    drawn = {orders.sample(rng) for _ in range(20)}
    assert drawn == {demo.actions, (*demo.actions[2:], *demo.actions[:2])}
    for order in drawn:
        valid = orders.next_actions(order)
        assert all(a in n for a, n in zip(order, valid, strict=False)) and valid[-1] == set()
    assert orders.sample(rng) in drawn


def test_a_rejected_action_is_not_chosen_again(trained):
    demo = two_item_task().demos[7]
    prepared = trained.prepare(demo)
    assert trained.next_action(prepared, demo.states[0], excluded=[demo.actions[0]]) != demo.actions[0]


def test_a_saved_model_loads_back_with_the_same_choices(trained, tmp_path):
    demo = two_item_task().demos[7]
    loaded = NeuralTaskGraph.load(trained.save(tmp_path / "ntg.pt"), two_item_task())
    prepared, again = trained.prepare(demo), loaded.prepare(demo)
    assert prepared.graph == again.graph
    assert [trained.next_action(prepared, s) for s in demo.states] == [
        loaded.next_action(again, s) for s in demo.states
    ]


def test_ntg_runs_a_cell_of_the_experiment_and_reports_its_training_time(tmp_path: Path):
    out = tmp_path / "sorting"
    command = [
        "experiment",
        "sorting",
        "--out",
        str(out),
        "--sizes",
        "1",
        "--seeds",
        "1",
        "--test-tasks",
        "1",
    ]
    assert main([*command, "--jobs", "1", "--ntg-steps", "3", "--methods", "ntg", "ntg-nocomplete"]) == 0
    with (out / "episodes-sorting.csv").open(newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert sorted(r["method"] for r in rows) == ["ntg", "ntg-nocomplete"]
    timing = json.loads((out / "timings" / "sorting" / "size001-seed0-ntg-training.json").read_text())
    assert timing["what"] == "ntg-training" and timing["cpu_seconds"] > 0
    assert not (out / "models" / "sorting" / "size001-seed0-sgn.pt").exists()  # NTG reads no SGN
    assert "ntg-training" in (out / "summary-sorting.md").read_text()
