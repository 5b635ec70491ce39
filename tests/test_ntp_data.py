"""The NTP task set ships with the package: the default of every command and benchmark."""

from __future__ import annotations

import gzip
import subprocess
from pathlib import Path

import pytest

from probplan.errors import InputError
from probplan_sim.tasks import NTP_SHAPES, NTP_TASK_FILE, load_ntp_tasks, shape_distribution

ROOT = Path(__file__).parent.parent


def test_the_shipped_set_is_the_whole_ntp_set_with_its_licence():
    tasks = load_ntp_tasks()
    assert len(tasks) == 2000 and shape_distribution(tasks) == NTP_SHAPES
    licence = (NTP_TASK_FILE.parent / "LICENSE").read_text()
    assert "MIT License" in licence and "Stanford Vision and Learning Group" in licence


def test_a_damaged_task_file_is_an_input_error_at_the_file(tmp_path):
    damaged = tmp_path / "stack.json.gz"
    damaged.write_bytes(gzip.compress(b'{"tasks": []}')[:-6])
    with pytest.raises(InputError) as caught:
        load_ntp_tasks(damaged)
    assert caught.value.location.file == str(damaged)  # type: ignore[union-attr]


def test_nothing_reads_the_machines_shared_folder():
    """The package and the tests run on a fresh clone, with nothing beside it."""
    found = subprocess.run(
        [
            "git",
            "grep",
            "-n",
            "-e",
            "/work/shared",
            "-e",
            "../shared",
            "--",
            "probplan",
            "sim",
            "grounding",
            "tests",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
    ).stdout.splitlines()
    assert [line for line in found if not line.startswith("tests/test_ntp_data.py")] == []


def test_demo_takes_a_task_of_the_shipped_set_with_a_bare_ntp(tmp_path):
    from probplan.cli import main
    from probplan_sim.dataset import Dataset

    assert main(["demo", "stacking", "--ntp", "--task", "17", "--out", str(tmp_path)]) == 0
    assert Dataset.load(tmp_path / "demo.npz").demos[0].task["name"] == "stack_17"
