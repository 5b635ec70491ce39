"""The belief methods end to end: calibrated unsure beliefs, honest answers, the Python API.

A *calibrated* belief is right but unsure: true atoms at p ∈ [0.6, 0.97], false ones at
p ∈ [0, 0.35], so thresholding gives exactly the true state and goal.  The default method
must then reach the true target when its plan is executed on the true state (attempt
semantics: an inapplicable action changes nothing).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from probplan import api
from probplan.belief.methods import executed
from probplan.cli import main
from probplan.engines.fd import find_downward
from probplan.errors import EXIT_INPUT_ERROR, EXIT_UNSOLVABLE, EXIT_UNSOLVED_INCOMPLETE, UnsupportedFeature

pytest.importorskip("highspy")

ROOT = Path(__file__).resolve().parents[1]
BLOCKS = ROOT / "domains" / "blocksworld"
SORTING = ROOT / "domains" / "sorting"


def _towers(rng: np.random.Generator, blocks: list[str]) -> list[list[str]]:
    order = list(rng.permutation(blocks))
    towers = []
    while order:
        height = int(rng.integers(1, len(order) + 1))
        towers.append(order[:height])
        order = order[height:]
    return towers


def _true_atoms(towers: list[list[str]]) -> set[str]:
    atoms = {"(handempty)"}
    for tower in towers:
        atoms |= {f"(ontable {tower[0]})", f"(clear {tower[-1]})"}
        atoms |= {f"(on {upper} {lower})" for lower, upper in zip(tower, tower[1:])}
    return atoms


def calibrated_problem(rng: np.random.Generator, count: int):
    blocks = [f"b{i}" for i in range(count)]
    every = ["(handempty)"] + [f"({p} {b})" for b in blocks for p in ("ontable", "clear", "holding")]
    every += [f"(on {x} {y})" for x in blocks for y in blocks if x != y]
    start, target = _true_atoms(_towers(rng, blocks)), _true_atoms(_towers(rng, blocks))

    def noisy(truth: set[str]) -> dict[str, float]:
        return {a: float(rng.uniform(0.6, 0.97) if a in truth else rng.uniform(0.0, 0.35)) for a in every}

    problem = api.belief_problem(
        BLOCKS / "domain.pddl", dict.fromkeys(blocks, "block"), noisy(start), noisy(target)
    )
    return problem, start, target


def _needs_fd() -> None:
    try:
        find_downward()
    except UnsupportedFeature:
        pytest.skip("Fast Downward is not installed (the [fd] extra)")


def reaches(problem, plan, start: set[str], target: set[str]) -> bool:
    task = problem.task
    index = task.atom_index
    state = executed(task, plan, sum(1 << index[a] for a in start))
    return {task.atoms[i] for i in range(task.num_basic) if state >> i & 1} == target


@pytest.mark.parametrize("seed", range(6))
def test_the_default_reaches_the_true_target_of_calibrated_beliefs(seed):
    problem, start, target = calibrated_problem(np.random.default_rng(seed), 6)
    answer = api.plan_belief(problem, samples=8)
    assert answer.method == "mpv" and answer.status == "solved"
    assert reaches(problem, answer.actions, start, target)
    assert 0.0 <= answer.success_probability <= 1.0
    assert len(answer.beliefs) == len(answer.steps) + 1
    assert [str(step) for step in answer.steps] == [problem.task.actions[a].name for a in answer.actions]


@pytest.mark.parametrize("method", ["mpv", "robust"])
def test_fast_downwards_search_plans_the_decoded_pairs(method):
    _needs_fd()
    problem, start, target = calibrated_problem(np.random.default_rng(11), 6)
    answer = api.plan_belief(problem, method, samples=8, classical_engine="fd")
    assert answer.status == "solved" and reaches(problem, answer.actions, start, target)


@pytest.mark.parametrize("method", ["mpv", "sp"])
def test_the_command_line_plans_a_belief_with_fast_downward(capsys, method):
    _needs_fd()
    figure = BLOCKS / "figure3a-missing-on-h-g.json"
    code, ours, _ = solve(capsys, BLOCKS, figure, "--method", method)
    code_fd, theirs, _ = solve(capsys, BLOCKS, figure, "--method", method, "--engine", "fd")
    assert code == code_fd and theirs["status"] == ours["status"] and theirs["belief"]["method"] == method
    if method == "mpv":  # the same decoded pair, reached by either search
        assert theirs["belief"]["reading"] == ours["belief"]["reading"] and "(stack h g)" in theirs["plan"]


def test_cp_is_no_classical_search_for_fast_downward(capsys):
    code = main(["solve", str(BLOCKS / "domain.pddl"), str(BLOCKS / "stack-3.json"), "--method", "cp",
                 "--engine", "fd"])  # fmt: skip
    assert code == EXIT_INPUT_ERROR and "--engine fd is a classical search" in capsys.readouterr().err


def test_an_unknown_classical_engine_is_refused():
    problem, _, _ = calibrated_problem(np.random.default_rng(0), 3)
    with pytest.raises(ValueError, match="classical engine"):
        api.plan_belief(problem, classical_engine="lama")


def test_sp_fails_where_the_decoded_goal_does_not():
    """Figure 3(b) as a belief: SP's thresholded goal is invalid, mpv and robust plan."""
    problem = api.belief_problem(
        BLOCKS / "domain.pddl",
        {"a": "block", "b": "block", "e": "block"},
        {"(ontable a)": 0.9, "(ontable b)": 0.9, "(ontable e)": 0.9, "(clear a)": 0.9, "(clear b)": 0.9,
         "(clear e)": 0.9, "(handempty)": 0.9},
        {"(on e a)": 0.9, "(clear a)": 0.74, "(clear e)": 0.8},
    )  # fmt: skip
    sp = api.plan_belief(problem, "sp")
    assert sp.status == "unsolvable" and "holds (clear a) and (on e a), but no valid state" in sp.reason
    for method in ("mpv", "robust"):
        answer = api.plan_belief(problem, method, samples=8)
        assert [str(s) for s in answer.steps] == ["(pick-up e)", "(stack e a)"]
        assert answer.reading is not None and answer.success_probability > 0.5


def solve(capsys, domain: Path, problem: Path, *options: str) -> tuple[int, dict, str]:
    code = main(["solve", str(domain / "domain.pddl"), str(problem), "--json", "--samples", "8", *options])
    out = capsys.readouterr()
    return code, json.loads(out.out), out.err


def test_cli_methods_report_status_reason_and_success(capsys):
    code, mpv, _ = solve(capsys, BLOCKS, BLOCKS / "figure3a-missing-on-h-g.json")
    assert code == 0 and mpv["status"] == "solved" and "(stack h g)" in mpv["plan"]
    belief = mpv["belief"]
    assert belief["method"] == "mpv" and 0 <= belief["success_probability"] <= 1
    assert "(on h g)" in belief["reading"]["goal_changed"]
    code, cp, _ = solve(capsys, BLOCKS, BLOCKS / "figure3a-missing-on-h-g.json", "--method", "cp")
    assert code == 0 and cp["status"] == "closest" and cp["belief"]["violated"]
    code, sp, _ = solve(capsys, BLOCKS, BLOCKS / "figure3b-on-e-a-and-clear-a.json", "--method", "sp")
    assert code == EXIT_UNSOLVABLE and "(on e a)" in sp["belief"]["reason"]
    code, _, err = solve(capsys, SORTING, SORTING / "sort-4-two-containers.json", "--method", "robust")
    assert code == 0


def test_plain_output_names_the_violated_goal_atoms(capsys):
    code = main(
        ["solve", str(BLOCKS / "domain.pddl"), str(BLOCKS / "figure3a-missing-on-h-g.json"), "--method", "cp"]
    )
    err = capsys.readouterr().err
    assert code == 0 and "; closest:" in err and "goal atoms off their wanted value: (on h g)" in err


def test_cp_says_why_it_has_no_plan(tmp_path, capsys):
    """The README's example belief: no action reaches --min-applicability 0.5 at the start
    (the most applicable, (pick-up c)... has 0.3·1·1 or less)."""
    problem = tmp_path / "readme.json"
    problem.write_text(
        json.dumps(
            {"problem": "stack-3", "domain": "blocksworld",
             "objects": {"a": "block", "b": "block", "c": "block"},
             "init": {"(clear a)": 0.6, "(clear b)": 0.3, "(on a b)": 0.7, "(handempty)": 1.0},
             "goal": {"(on b c)": 0.95, "(clear b)": 0.9, "(on a b)": 0.05}}
        )
    )  # fmt: skip
    code, cp, _ = solve(capsys, BLOCKS, problem, "--method", "cp", "--min-applicability", "0.5")
    assert code == EXIT_UNSOLVED_INCOMPLETE
    assert "most applicable" in cp["belief"]["reason"] and "--min-applicability" in cp["belief"]["reason"]


def test_discretize_belongs_to_sp(capsys):
    code = main(["solve", str(BLOCKS / "domain.pddl"), str(BLOCKS / "stack-3.json"), "--discretize", "0.5",
                 "--method", "mpv"])  # fmt: skip
    assert code == EXIT_INPUT_ERROR and "--discretize" in capsys.readouterr().err


def test_decode_belief_and_attempt_plan():
    problem = api.belief_problem(
        BLOCKS / "domain.pddl",
        {"a": "block", "b": "block"},
        {"(ontable a)": 0.8, "(ontable b)": 0.9, "(clear a)": 0.7, "(clear b)": 0.3, "(handempty)": 0.95},
        {"(on a b)": 0.9},
    )
    reading = api.decode_belief(problem)
    assert "(clear b)" in reading.state_atoms(problem.task)  # exactly one of b's top group
    beliefs = api.attempt_plan(problem, ["(pick-up a)", "(stack a b)"])
    on_a_b = problem.task.atom_index["(on a b)"]
    assert len(beliefs) == 3 and beliefs[0][on_a_b] == 0.0 < beliefs[-1][on_a_b]
