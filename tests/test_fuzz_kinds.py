"""A few inputs of every kind of benchmarks/fuzz.py on every test run: the kinds keep
working (each makes inputs the command line accepts or refuses within the contract), and
the fuzzer itself counts and reports what it ran.  The long runs are the script's
(benchmarks/results/fuzz-100k.txt); this share stays a few seconds."""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parent.parent / "benchmarks" / "fuzz.py"


@pytest.fixture
def fuzz(monkeypatch):
    with monkeypatch.context() as patch:  # benchmarks/ on the path for this import only
        patch.syspath_prepend(str(SCRIPT.parent))
        return importlib.import_module("fuzz")


@pytest.mark.parametrize("kind", ["pddl", "json", "plan", "nest", "huge", "encoding", "truncate"])
def test_every_kind_stays_in_the_contract(fuzz, kind, tmp_path) -> None:
    runs, breaks, internal = fuzz.fuzz([kind], seed=1, count=6, seconds=None, out=tmp_path)
    assert runs == {kind: 6}
    assert (breaks, internal) == (0, 0)


def test_a_break_is_counted_and_its_inputs_kept(fuzz, tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(fuzz, "run", lambda argv: (35, "", "internal error: a bug"))
    runs, breaks, internal = fuzz.fuzz(["json"], seed=1, count=2, seconds=None, out=tmp_path)
    assert (runs, breaks, internal) == ({"json": 2}, 2, 2)
    assert (tmp_path / "failure-2" / "problem.json").exists()
