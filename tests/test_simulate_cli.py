"""`probplan simulate DOMAIN PROBLEM.json PLAN [--json]`, exactly as the contract says.

After each step: the applicability of the action and the belief — every fluent atom of the
task with p > 0, written as in the JSON problem format.  The numbers are checked against
the paper's formulas worked by hand on a small problem.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from probplan.cli import main
from probplan.errors import EXIT_INPUT_ERROR

BLOCKS = Path(__file__).resolve().parent.parent / "domains" / "blocksworld"
DOMAIN = str(BLOCKS / "domain.pddl")

PROBLEM = {
    "objects": {"a": "block", "b": "block"},
    "init": {"(on a b)": 0.7, "(clear a)": 0.6, "(ontable b)": 1.0, "(handempty)": 0.9},
    "goal": {"(ontable a)": 1.0},
}


@pytest.fixture
def problem(tmp_path) -> Path:
    path = tmp_path / "p.json"
    path.write_text(json.dumps(PROBLEM))
    return path


def write_plan(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "plan.txt"
    path.write_text(text)
    return path


def simulate(capsys, problem: Path, plan: Path, *options: str) -> tuple[int, str, str]:
    code = main(["simulate", DOMAIN, str(problem), str(plan), *options])
    out, err = capsys.readouterr()
    return code, out, err


def test_json_trace_follows_the_attempt_formulas(capsys, tmp_path, problem):
    plan = write_plan(tmp_path, "(unstack a b)\n(put-down a)\n; cost = 2 (unit cost)\n")
    code, out, _ = simulate(capsys, problem, plan, "--json")
    assert code == 0
    trace = json.loads(out)
    assert trace["initial"] == PROBLEM["init"] | {}  # every atom with p > 0, nothing else
    unstack, put_down = trace["steps"]
    app = 0.7 * 0.6 * 0.9
    assert unstack["action"] == "(unstack a b)"
    assert unstack["applicability"] == pytest.approx(app, abs=1e-12)
    assert unstack["belief"] == pytest.approx(
        {
            "(on a b)": 0.7 - app,
            "(clear a)": 0.6 - app,
            "(handempty)": 0.9 - app,
            "(holding a)": app,
            "(clear b)": app,
            "(ontable b)": 1.0,
        },
        abs=1e-12,
    )
    held = app
    assert put_down["applicability"] == pytest.approx(held, abs=1e-12)
    assert put_down["belief"]["(ontable a)"] == pytest.approx(held, abs=1e-12)
    assert put_down["belief"]["(clear a)"] == pytest.approx(held + (1 - held) * (0.6 - app), abs=1e-12)
    assert put_down["belief"]["(handempty)"] == pytest.approx(held + (1 - held) * (0.9 - app), abs=1e-12)
    assert "(holding a)" not in put_down["belief"]  # p = held - held = 0: not listed


def test_plain_trace_prints_each_step_and_its_belief(capsys, tmp_path, problem):
    plan = write_plan(tmp_path, "(UNSTACK A B)\n")
    code, out, _ = simulate(capsys, problem, plan)
    lines = out.splitlines()
    assert code == 0
    assert lines[0] == "; initial belief"
    step = lines.index("; step 1: (unstack a b) applicability 0.378")
    initial = dict(line.rsplit(" ", 1) for line in lines[1:step])
    assert {atom: float(p) for atom, p in initial.items()} == PROBLEM["init"]
    after = dict(line.rsplit(" ", 1) for line in lines[step + 1 :])
    assert float(after["(holding a)"]) == pytest.approx(0.378)
    assert float(after["(clear b)"]) == pytest.approx(0.378)


def test_a_step_whose_precondition_is_false_has_applicability_zero(capsys, tmp_path, problem):
    plan = write_plan(tmp_path, "(unstack b a)\n")  # P(on b a) = 0
    code, out, _ = simulate(capsys, problem, plan, "--json")
    trace = json.loads(out)
    assert code == 0
    assert trace["steps"] == [{"action": "(unstack b a)", "applicability": 0.0, "belief": trace["initial"]}]


def test_a_step_grounding_dropped_can_never_apply(capsys, tmp_path):
    domain = tmp_path / "domain.pddl"
    domain.write_text(
        """(define (domain birds) (:predicates (wings ?x) (flying ?x) (awake ?x))
  (:action jump :parameters (?x) :precondition (wings ?x) :effect (flying ?x))
  (:action wake :parameters (?x) :precondition () :effect (awake ?x)))"""
    )
    problem = tmp_path / "p.json"
    problem.write_text('{"objects": ["tux"], "init": {"(flying tux)": 0.2}, "goal": {"(awake tux)": 1}}')
    plan = write_plan(tmp_path, "(jump tux)\n(wake tux)\n")
    code = main(["simulate", str(domain), str(problem), str(plan), "--json"])
    trace = json.loads(capsys.readouterr().out)
    steps = trace["steps"]
    assert code == 0
    assert steps[0] == {"action": "(jump tux)", "applicability": 0.0, "belief": trace["initial"]}
    assert steps[1]["applicability"] == 1.0
    assert steps[1]["belief"] == trace["initial"] | {"(awake tux)": 1.0}


def test_an_empty_plan_gives_the_initial_belief_only(capsys, tmp_path, problem):
    code, out, _ = simulate(capsys, problem, write_plan(tmp_path, "; nothing\n"), "--json")
    assert code == 0 and json.loads(out) == {"initial": PROBLEM["init"], "steps": []}


@pytest.mark.parametrize(
    ("text", "message", "line", "column"),
    [
        ("(unstack a b)\n(fly a)\n", "unknown action 'fly'", 2, 1),
        ("(stack a)\n", "'stack' takes 2 argument(s), found 1", 1, 1),
        ("(pick-up z)\n", "unknown object 'z'", 1, 1),
        ("(pick-up a\n", "", 1, None),
    ],
)
def test_bad_plan_steps_are_input_errors_at_their_line(
    capsys, tmp_path, problem, text, message, line, column
):
    code, out, err = simulate(capsys, problem, write_plan(tmp_path, text))
    assert code == EXIT_INPUT_ERROR and out == ""
    location = f"{tmp_path / 'plan.txt'}:{line}:" + ("" if column is None else f"{column}:")
    assert location in err and message in err and "Traceback" not in err


def test_a_wrongly_typed_object_is_an_input_error(capsys, tmp_path):
    sorting = BLOCKS.parent / "sorting"
    problem = sorting / "sort-4.json"
    plan = write_plan(tmp_path, "(put-in item_0 item_1)\n")
    code = main(["simulate", str(sorting / "domain.pddl"), str(problem), str(plan)])
    err = capsys.readouterr().err
    assert code == EXIT_INPUT_ERROR and "does not fit parameter ?c, which wants container" in err


def test_missing_files_and_bad_problems_are_input_errors(capsys, tmp_path, problem):
    plan = write_plan(tmp_path, "(unstack a b)\n")
    assert main(["simulate", DOMAIN, str(problem), str(tmp_path / "none.txt")]) == EXIT_INPUT_ERROR
    bad = tmp_path / "bad.json"
    bad.write_text('{"objects": {}, "init": {}}')
    assert main(["simulate", DOMAIN, str(bad), str(plan)]) == EXIT_INPUT_ERROR
    assert "missing section 'goal'" in capsys.readouterr().err


def test_simulating_the_solvers_plan_reproduces_its_report(capsys, tmp_path):
    problem = BLOCKS / "figure3a-missing-on-h-g.json"
    plan = tmp_path / "plan.txt"
    assert main(["solve", DOMAIN, str(problem), "--json", "--plan-file", str(plan)]) == 0
    report = json.loads(capsys.readouterr().out)["belief"]
    code, out, _ = simulate(capsys, problem, plan, "--json")
    steps = json.loads(out)["steps"]
    assert code == 0
    assert [s["applicability"] for s in steps] == pytest.approx(report["applicability"], abs=1e-12)
    assert steps[-1]["belief"]["(on h g)"] == pytest.approx(report["violated"]["(on h g)"], abs=1e-12)
