"""Inputs that used to crash (exit 35) or mislead, each with its documented exit code now.

The plan file checked before the search; a JSON object for every exit with ``--json``;
nesting deeper than the stages can recurse refused where it is written, in PDDL and JSON;
byte-order marks read; the statistics of a grounded JSON problem; simulate and --discretize
refusing a PDDL problem by name, and a PDDL problem in a .json file named as such;
validate's plan-file locations, suggestions and every unmet goal; ``probplan demo --help``
without pybullet's banner.
"""

from __future__ import annotations

import codecs
import json
import subprocess
import sys
from pathlib import Path

import pytest

from probplan import api
from probplan.cli import main
from probplan.jsonproblem import MAX_JSON_DEPTH
from probplan.pddl.parser import MAX_NESTING, parse_domain, parse_problem

BLOCKS = Path(__file__).resolve().parent.parent / "domains" / "blocksworld"
DOMAIN = str(BLOCKS / "domain.pddl")
STACK3 = str(BLOCKS / "stack-3.pddl")
STACK3_JSON = str(BLOCKS / "stack-3.json")
PLAN = "(unstack c a)\n(put-down c)\n(pick-up b)\n(stack b c)\n(pick-up a)\n(stack a b)\n"


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# --- the plan file -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("where", "reason"),
    [("missing/dir/x.plan", "there is no directory"), (".", "it is a directory")],
)
def test_an_unwritable_plan_file_is_an_input_error_before_the_search(capsys, tmp_path, where, reason):
    path = str(tmp_path / where)
    code, out, err = run(capsys, "solve", DOMAIN, STACK3, "--plan-file", path)
    assert code == 31 and out == ""
    assert f"cannot write the plan file '{path}': {reason}" in err
    assert "expanded" not in err  # no search ran


def test_a_plan_file_that_fails_after_the_search_leaves_the_plan_on_stdout(capsys):
    code, out, err = run(capsys, "solve", DOMAIN, STACK3, "--plan-file", "/dev/full", "--quiet")
    assert code == 31
    assert out == PLAN + "; cost = 6 (unit cost)\n"
    assert "cannot write the plan file '/dev/full'" in err and "the plan is on stdout" in err
    code, out, _ = run(capsys, "solve", DOMAIN, STACK3, "--plan-file", "/dev/full", "--json")
    result = json.loads(out)
    assert code == 31 and result["status"] == "input-error" and len(result["plan"]) == 6
    assert "cannot write the plan file" in result["error"]


# --- one JSON object for every exit ----------------------------------------------------------


def _json_failure(capsys, *argv: str) -> tuple[int, dict]:
    code, out, err = run(capsys, *argv, "--json")
    assert out.count("\n") == 1, out  # one object, one line
    assert err  # the message is on stderr for a person too
    return code, json.loads(out)


def test_json_reports_an_input_error_with_its_location(capsys, tmp_path):
    bad = tmp_path / "bad.pddl"
    bad.write_text(
        "(define (problem p) (:domain blocksworld) (:objects a - block)\n"
        " (:init (clean a)) (:goal (clear a)))"
    )
    for command in ("solve", "ground"):
        code, result = _json_failure(capsys, command, DOMAIN, str(bad))
        assert code == 31 and result["status"] == "input-error"
        assert "undefined predicate 'clean'" in result["error"]
        assert result["location"] == {"file": str(bad), "line": 2, "column": 10}
    code, result = _json_failure(capsys, "solve", DOMAIN, str(bad))
    assert (result["plan"], result["cost"], result["expanded"]) == (None, None, 0)  # solve's contract


def test_json_reports_unsupported_features_missing_files_and_bad_command_lines(capsys, tmp_path):
    durative = tmp_path / "d.pddl"
    durative.write_text("(define (domain d) (:durative-action a :parameters ()))")
    code, result = _json_failure(capsys, "ground", str(durative), STACK3)
    assert code == 34 and result["status"] == "unsupported" and result["location"]["line"] == 1
    code, result = _json_failure(capsys, "validate", DOMAIN, STACK3, str(tmp_path / "none.plan"))
    assert code == 31 and "no such file" in result["error"] and result["location"] is None
    code, result = _json_failure(capsys, "solve", DOMAIN)
    assert code == 31 and "arguments are required: problem" in result["error"]
    code, result = _json_failure(capsys, "simulate", DOMAIN, STACK3_JSON, str(tmp_path / "none.plan"))
    assert code == 31 and result["status"] == "input-error"


def test_json_reports_an_internal_error(capsys, monkeypatch):
    import probplan.commands.ground as ground_command

    def broken(args):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(ground_command, "run", broken)
    code, result = _json_failure(capsys, "ground", DOMAIN, STACK3)
    assert code == 35 and result["status"] == "internal-error" and "ZeroDivisionError" in result["error"]


# --- nesting ---------------------------------------------------------------------------------

NESTED_DOMAIN = """(define (domain d) (:requirements :adl :derived-predicates)
  (:types one - obj obj) (:constants k - one)
  (:predicates (p ?x - obj) (q ?x - obj) (r) (g))
  (:derived (g) {derived})
  (:action act :parameters (?a - obj) :precondition {pre} :effect {eff}))"""
NESTED_PROBLEM = (
    "(define (problem n) (:domain d) (:objects o - obj) (:init (p o) (q o) (p k) (q k)) (:goal {goal}))"
)
CONDITIONS = {  # one level each, around the condition so far
    "and": "(and (q ?a) {})",
    "or": "(or {} (r))",
    "not": "(not {})",
    "imply": "(imply {} (r))",
    "exists": "(exists (?v{i} - one) {})",
    "forall": "(forall (?v{i} - one) {})",
}
EFFECTS = {"and": "(and (r) {})", "forall": "(forall (?e{i} - one) {})", "when": "(when (q ?a) {})"}


def _nest(wrappers: list[str], levels: int, inner: str) -> str:
    for i in range(levels):
        inner = wrappers[i % len(wrappers)].replace("{i}", str(i)).format(inner)
    return inner


def _nested_task(where: str, levels: int) -> tuple[str, str]:
    parts = {"pre": "(p ?a)", "eff": "(r)", "goal": "(r)", "derived": "(r)"}
    if where == "eff":
        parts["eff"] = _nest(list(EFFECTS.values()), levels, "(r)")
    else:
        condition = _nest(list(CONDITIONS.values()), levels, "(p ?a)")
        parts[where] = condition if where == "pre" else condition.replace("?a", "k")
    goal = parts.pop("goal")
    return NESTED_DOMAIN.format(**parts), NESTED_PROBLEM.format(goal=goal)


def _deep_call(frames: int, function):
    """``function()`` called from ``frames`` more frames down: a caller's own stack."""
    return function() if frames == 0 else _deep_call(frames - 1, function)


@pytest.mark.parametrize("where", ["pre", "goal", "derived", "eff"])
def test_every_stage_takes_the_deepest_nesting_allowed(where):
    """Parse, check, format, ground, validate and compare trees at MAX_NESTING levels of
    every connective, quantifier and effect, with 300 frames of a caller's below."""
    from probplan.pddl.check import check_domain, check_problem
    from probplan.pddl.formatter import format_domain, format_problem

    domain_text, problem_text = _nested_task(where, MAX_NESTING)

    def stages():
        domain, problem = parse_domain(domain_text), parse_problem(problem_text)
        check_domain(domain)
        check_problem(domain, problem)
        assert parse_domain(format_domain(domain)) == domain
        assert parse_problem(format_problem(problem)) == problem
        api.ground(domain, problem)
        return api.validate(domain, problem, ["(act o)"])

    assert _deep_call(300, stages).steps in (0, 1)


def test_nesting_beyond_the_limit_is_unsupported_where_it_happens(capsys, tmp_path):
    goal = "(and " * 600 + "(on a b)" + ")" * 600  # 600: a RecursionError (exit 35) before
    problem = tmp_path / "deep.pddl"
    head = "(define (problem deep) (:domain blocksworld) (:objects a b - block)"
    problem.write_text(f"{head}\n(:init (clear a))\n(:goal {goal}))")
    code, out, err = run(capsys, "solve", DOMAIN, str(problem))
    column = 8 + 5 * (600 - MAX_NESTING - 1) + 1  # the 101st 'and' from the inside
    assert code == 34 and out == ""
    assert f"{problem}:3:{column}: unsupported: conditions and effects nested more than {MAX_NESTING}" in err
    at_limit = "(and " * MAX_NESTING + "(on a b)" + ")" * MAX_NESTING
    problem.write_text(f"{head} (:init) (:goal {at_limit}))")
    assert run(capsys, "ground", DOMAIN, str(problem))[0] == 0


def test_deeply_nested_json_is_an_input_error_at_the_bracket(capsys, tmp_path):
    problem = json.loads(Path(STACK3_JSON).read_text())
    # 5000 levels: json.loads raises RecursionError (exit 35 before)
    text = json.dumps(problem)[:-1] + ', "extra": ' + "[" * 5000 + "]" * 5000 + "}"
    path = tmp_path / "deep.json"
    path.write_text(text)
    for command in ("ground", "solve"):
        code, out, err = run(capsys, command, DOMAIN, str(path))
        assert code == 31 and "JSON nested more than" in err
        column = text.index("[") + 1 + MAX_JSON_DEPTH - 1  # the array is level 2 (the problem 1)
        assert f"{path}:1:{column}:" in err  # at the first bracket past the limit
    path.write_text(json.dumps(problem | {"init": {"(clear a)": [[[[1]]]]}}))
    code, _, err = run(capsys, "ground", DOMAIN, str(path))
    assert code == 31 and "expected a probability" in err  # shallow: the checker's message


# --- byte-order marks ------------------------------------------------------------------------


def test_byte_order_marks_are_read_in_every_input(capsys, tmp_path):
    bom = codecs.BOM_UTF8
    files = {}
    for name, source in [("domain.pddl", DOMAIN), ("stack-3.pddl", STACK3), ("stack-3.json", STACK3_JSON)]:
        files[name] = tmp_path / name
        files[name].write_bytes(bom + Path(source).read_bytes())
    (tmp_path / "plan.txt").write_bytes(bom + PLAN.encode())
    (tmp_path / "utf16.pddl").write_bytes(Path(STACK3).read_text().encode("utf-16"))  # with its BOM
    domain = str(files["domain.pddl"])
    assert run(capsys, "ground", domain, str(files["stack-3.pddl"]))[0] == 0
    assert run(capsys, "ground", domain, str(tmp_path / "utf16.pddl"))[0] == 0
    assert run(capsys, "ground", domain, str(files["stack-3.json"]))[0] == 0
    assert run(capsys, "validate", domain, str(files["stack-3.pddl"]), str(tmp_path / "plan.txt"))[0] == 0


def test_columns_after_a_byte_order_mark_are_the_editors(capsys, tmp_path):
    problem = tmp_path / "p.pddl"
    problem.write_bytes(
        codecs.BOM_UTF8 + b"(define (problem p) (:domain blocksworld) (:init (clean a)) (:goal (clear a)))"
    )
    code, _, err = run(capsys, "ground", DOMAIN, str(problem))
    assert code == 31 and f"{problem}:1:51: error: undefined predicate 'clean'" in err
    assert parse_problem("\ufeff(define (problem p) (:domain d) (:goal (and)))").name == "p"  # text too


# --- JSON problems through ground; simulate and --discretize on PDDL problems -----------------


def test_ground_reports_the_statistics_of_a_json_problem(capsys):
    code, out, _ = run(capsys, "ground", DOMAIN, STACK3_JSON, "--json")
    from_json = json.loads(out)
    code_pddl, out, _ = run(capsys, "ground", DOMAIN, STACK3, "--json")
    from_pddl = json.loads(out)  # stack-3.json is stack-3.pddl with probabilities 0 and 1
    assert code == code_pddl == 0
    for key in ("reachable_facts", "actions_before_relevance", "actions", "atoms"):
        assert from_json[key] == from_pddl[key] > 0, key


def test_simulate_names_a_pddl_problem_as_the_wrong_kind(capsys, tmp_path):
    plan = tmp_path / "plan.txt"
    plan.write_text(PLAN)
    code, _, err = run(capsys, "simulate", DOMAIN, STACK3, str(plan))
    assert code == 31 and "simulate attempts a plan on a belief" in err and f"'{STACK3}'" in err
    assert "invalid JSON" not in err


def test_belief_options_on_a_pddl_problem_are_input_errors(capsys):
    code, out, err = run(capsys, "solve", DOMAIN, STACK3, "--discretize", "0.5")
    assert code == 31 and out == ""
    assert "--discretize applies to probabilistic (.json) problems only" in err and STACK3 in err
    code, _, err = run(capsys, "solve", DOMAIN, STACK3, "--goal-tolerance", "0.2", "--require-goal")
    assert code == 31 and "--goal-tolerance and --require-goal apply to" in err
    assert run(capsys, "solve", DOMAIN, STACK3, "--quiet")[0] == 0  # the defaults are no option


def test_a_pddl_problem_given_as_json_is_named_as_such(capsys, tmp_path):
    path = tmp_path / "p.json"
    path.write_text(Path(STACK3).read_text())
    code, _, err = run(capsys, "ground", DOMAIN, str(path))
    assert code == 31 and "this looks like a PDDL problem" in err


# --- validate ----------------------------------------------------------------------------------


def test_validate_locates_an_unknown_action_in_the_plan_file_and_suggests_names(capsys, tmp_path):
    plan = tmp_path / "plan.txt"
    plan.write_text("(unstack c a)\n  (pickup b)\n")
    code, out, _ = run(capsys, "validate", DOMAIN, STACK3, str(plan))
    assert code == 1
    reason = "step 2, (pickup b): no action named 'pickup' (did you mean 'pick-up'?)"
    assert out == f"{plan}:2:3: plan invalid: {reason}\n"
    code, out, _ = run(capsys, "validate", DOMAIN, STACK3, str(plan), "--json")
    result = json.loads(out)
    assert result["location"] == {"file": str(plan), "line": 2, "column": 3} and result["failed_step"] == 2
    plan.write_text("(fly a)\n(pick-up aa)\n")
    _, out, _ = run(capsys, "validate", DOMAIN, STACK3, str(plan))
    assert "(the domain's actions: pick-up, put-down, stack, unstack)" in out  # nothing close
    plan.write_text("(pick-up aa)\n")
    _, out, _ = run(capsys, "validate", DOMAIN, STACK3, str(plan))
    assert "'aa' is not an object of type block (did you mean 'a'?)" in out


def test_validate_lists_every_unmet_goal(capsys, tmp_path):
    plan = tmp_path / "plan.txt"
    plan.write_text("(unstack c a)\n")
    code, out, _ = run(capsys, "validate", DOMAIN, STACK3, str(plan), "--json")
    result = json.loads(out)
    assert code == 1 and result["unmet_goals"] == ["(on a b)", "(on b c)"]
    assert result["reason"] == "after the last step: 2 goal conditions do not hold: (on a b), (on b c)"
    domain, problem = api.load(DOMAIN, STACK3)
    one_left = api.validate(domain, problem, PLAN.splitlines()[:4])
    assert one_left.unmet_goals == ("(on a b)",) and one_left.reason.endswith("goal (on a b) does not hold")


def test_validate_takes_quantifiers_with_more_variables_than_python_has_frames():
    variables = " ".join(f"?v{i}" for i in range(1500))
    domain = parse_domain(f"""(define (domain wide) (:requirements :adl) (:types one)
      (:predicates (p ?x - one) (done))
      (:action finish :parameters () :precondition (exists ({variables} - one) (and (p ?v0) (p ?v1499)))
        :effect (done)))""")
    problem = parse_problem(
        "(define (problem w) (:domain wide) (:objects k - one) (:init (p k)) (:goal (done)))"
    )
    assert api.validate(domain, problem, ["(finish)"]).valid


# --- demo --------------------------------------------------------------------------------------


def test_demo_help_prints_its_usage_only():
    pytest.importorskip("pybullet")
    result = subprocess.run(
        [sys.executable, "-m", "probplan.cli", "demo", "--help"], capture_output=True, text=True
    )
    assert result.returncode == 0 and result.stdout.startswith("usage: probplan demo")
    assert result.stderr == ""  # pybullet prints its build date on stderr when imported
