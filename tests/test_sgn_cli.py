"""``probplan sgn train|predict``: a model file, a JSON problem the belief planner accepts, errors."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import torch
from test_sgn_data import small_dataset

from probplan.cli import main
from probplan.errors import EXIT_INPUT_ERROR
from probplan.jsonproblem import parse_json_problem
from probplan.pddl.parser import load_domain

torch.set_num_threads(1)

DOMAINS = Path(__file__).resolve().parent.parent / "domains"
TINY = ["--hidden", "16", "--embedding", "8", "--epochs", "4", "--min-steps", "0", "--quiet"]


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    """Demonstrations of both domains on disk, and a model trained on the stacking ones."""
    root = tmp_path_factory.mktemp("sgn")
    for domain in ("stacking", "sorting"):
        (root / domain).mkdir()
        small_dataset(domain).save(root / domain / "demo.npz")
    code = main(["sgn", "train", "--domain", "stacking", "--demos", str(root / "stacking"),
                 "--out", str(root / "model.pt"), *TINY])  # fmt: skip
    assert code == 0
    return root


def test_train_reports_what_it_did_and_writes_the_model(workspace, capsys):
    out = workspace / "flat.pt"
    code = main(["sgn", "train", "--domain", "sorting", "--demos", str(workspace / "sorting" / "demo.npz"),
                 "--out", str(out), "--network", "flat", "--tasks", "2", "--checkpoint",
                 str(workspace / "flat.ckpt"), *TINY])  # fmt: skip
    assert code == 0
    assert out.is_file() and (workspace / "flat.ckpt").is_file()
    text = capsys.readouterr().out
    assert "trained a flat SGN on 2 demonstrations" in text and str(out) in text


def test_predict_writes_a_problem_the_belief_planner_accepts(workspace, capsys):
    demos = str(workspace / "stacking" / "demo.npz")
    problem_file = workspace / "problem.json"
    code = main(["sgn", "predict", str(workspace / "model.pt"), demos, "--demo", "1", "--goal-from",
                 demos, "--goal-demo", "2", "--goal", "whole", "--out", str(problem_file)])  # fmt: skip
    assert code == 0
    text = problem_file.read_text()
    data = json.loads(text)
    assert set(data) == {"problem", "domain", "objects", "init", "goal"}
    assert data["domain"] == "blocksworld" and data["objects"]["cube_0"] == "block"
    assert all(0.0 < p <= 1.0 for p in data["init"].values())
    assert len(data["goal"]) == len(small_dataset("stacking").vocabulary)
    domain_file = DOMAINS / "blocksworld" / "domain.pddl"
    parse_json_problem(text, str(problem_file), load_domain(domain_file))
    capsys.readouterr()
    code = main(["solve", str(domain_file), str(problem_file), "--json"])
    report = json.loads(capsys.readouterr().out)  # a barely trained model: a plan is not promised
    assert (code, report["status"]) in ((0, "solved"), (12, "unsolved"))
    assert report["belief"]["initial_distance"] > 0


def test_predict_reads_npy_and_json_states_and_filters_goal_predicates(workspace, capsys):
    state = small_dataset("stacking").demos[0].states[0]
    np.save(workspace / "state.npy", state)
    (workspace / "state.json").write_text(json.dumps(state.tolist()))
    outputs = []
    for name in ("state.npy", "state.json"):
        code = main(["sgn", "predict", str(workspace / "model.pt"), str(workspace / name),
                     "--goal-from", str(workspace / "stacking"), "--goal-predicates", "on"])  # fmt: skip
        assert code == 0
        outputs.append(json.loads(capsys.readouterr().out))
    assert outputs[0] == outputs[1]
    assert outputs[0]["goal"] and all(atom.startswith("(on ") for atom in outputs[0]["goal"])


def run_error(argv: list[str], capsys) -> str:
    assert main(argv) == EXIT_INPUT_ERROR
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    return captured.err


def test_missing_and_mismatched_models_and_data_are_input_errors(workspace, capsys):
    model = str(workspace / "model.pt")
    stacking, sorting = str(workspace / "stacking"), str(workspace / "sorting" / "demo.npz")
    (workspace / "junk.npz").write_bytes(b"junk")
    (workspace / "short.json").write_text("[0.1, 0.2]")
    (workspace / "words.json").write_text('{"state": 1}')
    demo = stacking + "/demo.npz"
    cases = [
        (["sgn", "predict", str(workspace / "none.pt"), sorting], "no such model file"),
        (["sgn", "predict", sorting, sorting], "not a model file"),
        (["sgn", "predict", model, sorting], "does not fit the model: the model is for domain 'blocksworld'"),
        (["sgn", "predict", model, str(workspace / "short.json")], "states of 32 numbers"),
        (["sgn", "predict", model, str(workspace / "words.json")], "a JSON list of numbers"),
        (["sgn", "predict", model, str(workspace / "junk.npz")], "not a dataset of `probplan demo`"),
        (["sgn", "predict", model, demo, "--demo", "9"], "--demo 9: .* has 4 demonstrations"),
        (["sgn", "predict", model, demo, "--step", "99"], "--step 99"),
        (["sgn", "predict", model, demo, "--goal-predicates", "on"], "give a demonstration"),
        (["sgn", "predict", model, demo, "--goal-from", stacking, "--goal-predicates", "in"],
         "in not among the domain's"),
        (["sgn", "train", "--domain", "sorting", "--demos", stacking, "--out", model],
         "stacking demonstrations"),
        (["sgn", "train", "--domain", "stacking", "--demos", stacking, "--out", model, "--tasks", "9"],
         "only 4 demonstrations"),
        (["sgn", "train", "--domain", "stacking", "--demos", str(workspace / "nowhere"), "--out", model],
         "no such dataset"),
        (["sgn", "train", "--domain", "stacking", "--demos", stacking, "--out", "/nonexistent/m.pt"],
         "does not exist"),
        (["sgn", "train", "--domain", "stacking", "--demos", stacking, "--out", model, "--validation", "2"],
         "validation must be a fraction"),
    ]  # fmt: skip
    for argv, message in cases:
        err = run_error(argv, capsys)
        assert re.search(message, err), (argv, err)


def test_a_directory_of_datasets_that_do_not_fit_together_is_an_input_error(workspace, capsys):
    mixed = workspace / "mixed"
    mixed.mkdir()
    small_dataset("stacking").save(mixed / "a.npz")
    small_dataset("sorting").save(mixed / "b.npz")
    err = run_error(["sgn", "train", "--domain", "stacking", "--demos", str(mixed), "--out",
                     str(workspace / "m.pt")], capsys)  # fmt: skip
    assert "differ in their domain" in err
