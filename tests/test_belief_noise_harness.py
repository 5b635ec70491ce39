"""The noise benchmark's harness (benchmarks/belief_noise.py): noise shared by the methods,
attempt semantics, the confusions, the statistics.  Object Sorting only (no task file)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parent.parent / "benchmarks" / "belief_noise.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("belief_noise", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules["belief_noise"] = module
    spec.loader.exec_module(module)
    yield module
    del sys.modules["belief_noise"]


@pytest.fixture(scope="module")
def sorting(bench):
    return bench.Scene.of("sorting"), bench.problems("sorting", 3)


def test_every_method_sees_the_same_noise(bench, sorting):
    scene, problems = sorting
    seen: dict[str, list[np.ndarray]] = {"a": [], "b": []}

    def recorder(label):
        def plan(scene, observed, goal, truth, true_goal):
            seen[label] += [observed, goal]
            return bench.Answer((), "done")

        return plan

    cell = bench.CELLS["sigma-2"]
    for label in seen:
        bench.run_episode(scene, problems[0], cell, label, recorder(label))
    assert all(np.array_equal(x, y) for x, y in zip(seen["a"], seen["b"], strict=True))
    other = bench.noisy_goal(scene, problems[1], cell)
    assert not np.array_equal(seen["a"][1], other)


def test_the_oracle_solves_and_stops_with_an_empty_plan(bench, sorting):
    scene, problems = sorting
    episode = bench.run_episode(scene, problems[0], bench.CELLS["sigma-1"], "oracle", bench.oracle)
    assert episode.success and episode.open_loop and episode.stop == "done"
    assert episode.iterations == 2 and episode.rejected == 0 and episode.lengths.endswith("/0")


def test_a_rejected_action_stops_the_plan_and_changes_nothing(bench, sorting):
    scene, problems = sorting
    problem = problems[0]
    state = scene.state(problem.start)
    on_table = next(a for a in sorted(problem.start) if a.startswith("(ontable"))
    item = on_table.strip("()").split()[1]
    names = [
        "(put-on-table item_0)" if item != "item_0" else "(put-on-table item_1)",
        f"(pick-from-table {item})",
    ]
    after, attempted, failed = scene.execute(state, [scene.action_index[n] for n in names])
    assert failed and attempted == 1 and after == state  # nothing is held: put-on-table is rejected
    after, attempted, failed = scene.execute(state, [scene.action_index[names[1]]])
    assert not failed and attempted == 1 and after != state


@pytest.mark.parametrize("confusion", ["fig3a", "fig3b"])
def test_the_confusions_are_in_the_goal(bench, sorting, confusion):
    scene, problems = sorting
    column = scene.column
    for problem in problems:
        goal = bench.noisy_goal(scene, problem, bench.CELLS[confusion])
        cell = bench.CELLS[confusion]
        clean = bench.noisy(
            scene.truth(problem.goal), cell, bench.noise_rng("sorting", cell, problem.index, 0)
        )
        changed = [a for a, j in column.items() if goal[j] != clean[j]]
        assert len(changed) == 1
        value = goal[column[changed[0]]]
        if confusion == "fig3a":
            assert changed[0] in problem.success and 0.35 <= value <= 0.49
        else:
            assert changed[0].startswith("(in") and changed[0] not in problem.goal and 0.6 <= value <= 0.9


def test_paired_difference_counts_only_discordant_pairs(bench):
    assert bench.paired_difference([True] * 10, [True] * 10) == (0.0, 0.0, 0.0)
    d, low, high = bench.paired_difference([True] * 6 + [False] * 4, [True] * 2 + [False] * 8)
    assert d == pytest.approx(0.4) and low < 0.4 < high and high - low < 0.7


def test_the_summary_lists_every_cell_and_method(bench, sorting, tmp_path):
    scene, problems = sorting
    episodes = [
        bench.run_episode(scene, p, bench.CELLS[c], m, bench.BUILT_IN[m])
        for p in problems[:2]
        for c in ("sigma-0.5", "fig3a")
        for m in ("oracle", "sp")
    ]
    report = bench.summary(episodes, None, "command")
    assert "| sorting | sigma-0.5 | 100.0 |" in report and "## sorting, fig3a" in report
    assert "| oracle | 2 | 100.0 [34.2, 100.0] | — |" in report
