"""Inputs that used to crash (exit 35) or mislead, each with its documented exit code now.

Nesting deeper than the stages can recurse refused where it is written; byte-order marks
read.
"""

from __future__ import annotations

import codecs
from pathlib import Path

import pytest

from probplan import api
from probplan.cli import main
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
