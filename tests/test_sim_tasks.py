"""Task sets: the NTP file reader, its errors, and the generators of new tasks."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from probplan.errors import InputError
from probplan_sim.tasks import (
    NTP_SHAPES,
    StackingTask,
    block_names,
    check_stacking_task,
    generate_sorting_task,
    generate_stacking_task,
    load_ntp_tasks,
    shape_distribution,
)

SAMPLE = Path(__file__).parent / "data" / "ntp" / "stack_sample.json"


def test_ntp_sample_loads_with_its_constraints_in_file_order():
    tasks = load_ntp_tasks(SAMPLE)
    assert len(tasks) == 17
    assert tasks[0].name == "stack_0"
    assert tasks[0].goal() == {
        "(on cube_2 cube_6)",
        "(on cube_7 cube_1)",
        "(on cube_3 cube_7)",
        "(on cube_4 cube_5)",
    }
    assert tasks[0].towers() == [
        ["cube_1", "cube_7", "cube_3"],
        ["cube_5", "cube_4"],
        ["cube_6", "cube_2"],
    ]
    assert set(shape_distribution(tasks)) == set(NTP_SHAPES)


def write(tmp_path, text):
    path = tmp_path / "tasks.json"
    path.write_text(text)
    return path


def test_malformed_json_is_reported_with_line_and_column(tmp_path):
    path = write(tmp_path, '{"tasks": [\n  {"end_constraints": [}\n]}')
    with pytest.raises(InputError) as error:
        load_ntp_tasks(path)
    assert str(error.value).startswith(f"{path}:2:")
    assert "not JSON" in str(error.value)


def test_missing_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="cannot read NTP task file"):
        load_ntp_tasks(tmp_path / "nothing.json")


def one_constraint(fields):
    return '{"tasks": [{"end_constraints": [{' + fields + "}]}]}"


@pytest.mark.parametrize(
    "tasks, message",
    [
        ('{"x": 1}', "expected an object with a 'tasks' list"),
        ('{"tasks": [{"goals": []}]}', r"tasks\[0\]: expected end_constraints"),
        (
            one_constraint('"type": "near", "src": "cube_0", "target": "cube_1"'),
            "unsupported end constraint type 'near'",
        ),
        (
            one_constraint('"type": "on_top", "src": "cube_0", "target": "cube_9"'),
            "unknown cube 'cube_9'",
        ),
    ],
)
def test_bad_task_files_name_the_task_and_the_problem(tmp_path, tasks, message):
    with pytest.raises(InputError, match=message):
        load_ntp_tasks(write(tmp_path, tasks))


@pytest.mark.parametrize(
    "on, message",
    [
        ((("cube_0", "cube_0"),), "on itself"),
        ((("cube_0", "cube_1"), ("cube_0", "cube_2")), "cube_0 on two cubes"),
        ((("cube_0", "cube_2"), ("cube_1", "cube_2")), "cube_2 under two cubes"),
        ((("cube_0", "cube_1"), ("cube_1", "cube_0")), "cycle"),
    ],
)
def test_impossible_relations_are_rejected(on, message):
    with pytest.raises(InputError, match=message):
        check_stacking_task(StackingTask("t", on), block_names(8), "here")


def test_generated_tasks_follow_the_ntp_shape_frequencies():
    rng = np.random.default_rng(0)
    draws = 6000
    tasks = [generate_stacking_task(rng) for _ in range(draws)]
    for task in tasks[:200]:
        check_stacking_task(task, block_names(8), "generated")
    counts = Counter(task.shape() for task in tasks)
    total = sum(NTP_SHAPES.values())
    for shape, count in NTP_SHAPES.items():
        expected = draws * count / total
        # four standard deviations of a binomial count
        assert abs(counts[shape] - expected) <= 4 * np.sqrt(expected) + 1, shape
    assert set(counts) <= set(NTP_SHAPES)


def test_generated_tasks_use_every_cube_alike():
    rng = np.random.default_rng(1)
    uses = Counter(c for _ in range(3000) for pair in generate_stacking_task(rng).on for c in pair)
    counts = np.array([uses[c] for c in block_names(8)])
    assert counts.min() > 0.9 * counts.mean()


def test_generation_is_deterministic_and_fits_fewer_cubes():
    first = [generate_stacking_task(np.random.default_rng(5)) for _ in range(3)]
    assert first[0] == first[1] == first[2]
    rng = np.random.default_rng(2)
    for _ in range(100):
        task = generate_stacking_task(rng, block_names(5))
        check_stacking_task(task, block_names(5), "generated")
        assert sum(task.shape()) <= 5


def test_sorting_tasks_use_every_category_and_map_categories_one_to_one():
    rng = np.random.default_rng(3)
    for _ in range(50):
        task = generate_sorting_task(rng, items=8)
        assert sorted(set(task.categories)) == [0, 1, 2, 3]
        assert sorted(task.mapping) == [0, 1, 2, 3]
        assert task.goal() == {f"(in item_{i} container_{task.target(i)})" for i in range(8)}
    assert generate_sorting_task(np.random.default_rng(9)) == generate_sorting_task(np.random.default_rng(9))


def test_ntp_shape_table_is_a_distribution_over_eight_cubes():
    assert all(sum(shape) <= 8 and max(shape) <= 4 for shape in NTP_SHAPES)
    assert sum(NTP_SHAPES.values()) == 2000


def test_too_few_cubes_for_any_tower_leave_them_on_the_table():
    assert generate_stacking_task(np.random.default_rng(0), block_names(1)).on == ()
