"""Demonstrations: planned, executed, recorded, saved and loaded; the ``probplan demo`` command."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from probplan.cli import main
from probplan_sim.dataset import FORMAT, Dataset
from probplan_sim.demo import record
from probplan_sim.sorting import ObjectSortingEnv
from probplan_sim.stacking import BlockStackingEnv
from probplan_sim.tasks import load_ntp_tasks

SAMPLE = Path(__file__).parent / "data" / "ntp" / "stack_sample.json"


@pytest.fixture(scope="module")
def stacking():
    with BlockStackingEnv(image_size=(48, 36)) as env:
        yield env


@pytest.fixture(scope="module")
def sorting():
    with ObjectSortingEnv(image_size=(48, 36)) as env:
        yield env


def check_demo_is_consistent(env, demo):
    """Each recorded state's truth is what the domain predicts from the one before."""
    vocabulary = env.domain.vocabulary()
    assert demo.reached_goal
    assert len(demo.states) == len(demo.truth) == len(demo.actions) + 1
    assert demo.states.shape[1] == env.layout.size
    assert set(demo.task["goal"]) <= demo.atoms(len(demo.actions), vocabulary)
    for t, action in enumerate(demo.actions):
        before, after = demo.atoms(t, vocabulary), demo.atoms(t + 1, vocabulary)
        assert env.domain.successor(action, before) == after, (t, action)


def test_every_sampled_ntp_task_is_demonstrated(stacking):
    for seed, task in enumerate(load_ntp_tasks(SAMPLE)):
        demo = record(stacking, task, seed=seed)
        check_demo_is_consistent(stacking, demo)
        assert demo.replans == 0
        # all cubes start on the table: every goal relation needs exactly a pick-up and a stack
        assert len(demo.actions) == 2 * len(task.on)  # the default search is optimal


def test_demonstration_from_random_towers_unstacks(stacking):
    demo = record(stacking, seed=4, towers=True)
    check_demo_is_consistent(stacking, demo)
    assert demo.options == {"towers": True}


def test_sorting_demonstrations_take_items_out_of_wrong_containers(sorting):
    seen_wrong = False
    for seed in range(4):
        demo = record(sorting, seed=seed, preplaced=5)
        check_demo_is_consistent(sorting, demo)
        seen_wrong |= any(a.startswith("(pick-from-container") for a in demo.actions)
        first = demo.atoms(0, sorting.domain.vocabulary())
        assert sum(a.startswith("(in ") for a in first) == 5
    assert seen_wrong


def test_recording_is_deterministic(stacking):
    first = record(stacking, seed=8, images=True)
    second = record(stacking, seed=8, images=True)
    assert first.actions == second.actions
    assert np.array_equal(first.states, second.states)
    assert np.array_equal(first.images, second.images)
    assert first.images.shape == (len(first.actions) + 1, 36, 48, 3)


def test_dataset_round_trip(tmp_path, stacking):
    demos = (record(stacking, seed=1, images=True), record(stacking, seed=2, images=True))
    dataset = Dataset("blocksworld", stacking.layout.labels(), stacking.domain.vocabulary(), demos)
    path = dataset.save(tmp_path / "set.npz")
    loaded = Dataset.load(path)
    assert loaded.labels == dataset.labels and loaded.vocabulary == dataset.vocabulary
    for original, back in zip(demos, loaded.demos, strict=True):
        assert back.actions == original.actions and back.task == json.loads(json.dumps(original.task))
        assert np.array_equal(back.states, original.states)
        assert np.array_equal(back.truth, original.truth)
        assert np.array_equal(back.images, original.images)
        assert back.seed == original.seed and back.reached_goal
    # the documented raw layout, without this package
    with np.load(path) as raw:
        starts = raw["starts"]
        assert starts.tolist() == [
            0,
            len(demos[0].states),
            len(demos[0].states) + len(demos[1].states),
        ]
        assert raw["actions"][0] == "" and raw["actions"][1] == demos[0].actions[0]
        assert json.loads(str(raw["meta"]))["format"] == FORMAT
        assert raw["truth"].dtype == bool and raw["states"].dtype == np.float64


def test_a_file_of_another_format_is_rejected(tmp_path):
    path = tmp_path / "other.npz"
    np.savez(path, meta=np.array(json.dumps({"format": "something-else"})))
    with pytest.raises(ValueError, match="not a probplan-sim-demos/1 file"):
        Dataset.load(path)


def run_cli(args, capsys):
    code = main(["demo", *args])
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


@pytest.mark.parametrize("domain", ["stacking", "sorting"])
def test_demo_command_writes_the_demo_its_frames_and_a_gif(domain, tmp_path, capsys):
    out_dir = tmp_path / "demo"
    code, out, _ = run_cli(
        [domain, "--seed", "0", "--out", str(out_dir), "--images", "--size", "64x48"], capsys
    )
    assert code == 0, out
    assert "goal reached" in out
    dataset = Dataset.load(out_dir / "demo.npz")
    (demo,) = dataset.demos
    frames = sorted((out_dir / "frames").glob("step_*.png"))
    assert len(frames) == len(demo.actions) + 1
    assert Image.open(frames[0]).size == (64, 48)
    gif = Image.open(out_dir / "demo.gif")
    assert gif.n_frames == len(frames)
    plan_lines = (out_dir / "plan.txt").read_text().splitlines()
    assert plan_lines[:-1] == list(demo.actions)
    assert plan_lines[-1] == f"; cost = {len(demo.actions)} (unit cost)"


def test_demo_command_takes_an_ntp_task(tmp_path, capsys):
    code, out, _ = run_cli(["stacking", "--ntp", str(SAMPLE), "--task", "3", "--out", str(tmp_path)], capsys)
    assert code == 0
    (demo,) = Dataset.load(tmp_path / "demo.npz").demos
    assert demo.task["name"] == "stack_3"
    assert "stack_3" in out


@pytest.mark.parametrize(
    "args, message",
    [
        (["stacking", "--size", "64"], "--size: expected WIDTHxHEIGHT"),
        (
            ["stacking", "--ntp", "missing.json"],
            "missing.json:1:1: error: cannot read NTP task file",
        ),
        (["stacking", "--ntp", str(SAMPLE), "--task", "99"], "--task must be between 0 and 16"),
        (["stacking", "--task", "2"], "give --ntp too"),
        (["sorting", "--towers"], "options of stacking"),
        (["sorting", "--preplaced", "9"], "--preplaced must be between 0 and --items (8)"),
        (["stacking", "--preplaced", "2"], "option of sorting"),
        (["stacking", "--blocks", "0"], "--blocks must be at least 1"),
        (["stacking", "--noise", "-1"], "--noise must not be negative"),
        (["sorting", "--count", "0"], "--count must be at least 1"),
    ],
)
def test_demo_command_input_errors(args, message, tmp_path, capsys):
    code, _, err = run_cli([*args, "--out", str(tmp_path / "x")], capsys)
    assert code == 31
    assert message in err
    assert not (tmp_path / "x").exists()


def test_ntp_task_with_more_cubes_than_the_scene_is_an_input_error(tmp_path, capsys):
    args = [
        "stacking",
        "--ntp",
        str(SAMPLE),
        "--task",
        "0",
        "--blocks",
        "4",
        "--out",
        str(tmp_path),
    ]
    code, _, err = run_cli(args, capsys)
    assert code == 31
    assert "names unknown cube" in err


def test_unknown_domain_is_an_input_error(tmp_path, capsys):
    code, _, _ = run_cli(["juggling", "--out", str(tmp_path)], capsys)
    assert code == 31


def test_demo_command_records_a_dataset_of_consecutive_ntp_tasks(tmp_path, capsys):
    args = ["stacking", "--ntp", str(SAMPLE), "--task", "15", "--count", "3", "--images"]
    code, out, _ = run_cli([*args, "--size", "32x24", "--out", str(tmp_path)], capsys)
    assert code == 0
    dataset = Dataset.load(tmp_path / "demo.npz")
    assert [d.task["name"] for d in dataset.demos] == ["stack_526", "stack_562", "stack_0"]
    assert [d.seed for d in dataset.demos] == [0, 1, 2]
    for k, demo in enumerate(dataset.demos):
        folder = tmp_path / f"demo_{k:03d}"
        assert len(list((folder / "frames").glob("*.png"))) == len(demo.actions) + 1
        assert (folder / "demo.gif").exists() and (folder / "plan.txt").exists()
    assert out.count("goal reached") == 3
