"""The lifted plan validator and ``probplan validate``."""

from __future__ import annotations

from pathlib import Path

import pytest

from probplan import api
from probplan.cli import main
from probplan.pddl.parser import parse_domain, parse_problem

DOMAINS = Path(__file__).parent.parent / "domains"
BENCHMARKS = Path(__file__).parent / "data" / "benchmarks"
BLOCKS = DOMAINS / "blocksworld" / "domain.pddl"
STACK3 = DOMAINS / "blocksworld" / "stack-3.pddl"
STACK3_PLAN = ["(unstack c a)", "(put-down c)", "(pick-up b)", "(stack b c)", "(pick-up a)", "(stack a b)"]


def test_a_valid_plan_with_its_length_as_cost():
    result = api.validate(*api.load(BLOCKS, STACK3), STACK3_PLAN)
    assert result.valid and result.cost == 6 and result.steps == 6


def test_an_unmet_precondition_names_the_step_the_action_and_the_atom():
    plan = ["(unstack c a)", "(pick-up b)"]
    result = api.validate(*api.load(BLOCKS, STACK3), plan)
    assert not result.valid and result.failed_step == 2
    assert result.reason == "step 2, (pick-up b): precondition (handempty) does not hold"


def test_a_plan_that_misses_the_goal_says_which_part():
    result = api.validate(*api.load(BLOCKS, STACK3), STACK3_PLAN[:4])
    assert not result.valid and "goal (on a b) does not hold" in result.reason


@pytest.mark.parametrize(
    "plan,message",
    [
        (["(fly a)"], "no action named 'fly'"),
        (["(pick-up a b)"], "'pick-up' takes 1 arguments, the plan gives 2"),
        (["(pick-up z)"], "argument ?x = 'z' is not an object of type block"),
    ],
)
def test_malformed_steps_are_invalid_with_a_reason(plan, message):
    result = api.validate(*api.load(BLOCKS, STACK3), plan)
    assert not result.valid and message in result.reason


def test_action_costs_are_summed_under_a_metric():
    domain = parse_domain("""(define (domain d) (:requirements :action-costs)
      (:predicates (at ?x)) (:functions (dist ?x ?y) (total-cost))
      (:action go :parameters (?x ?y) :precondition (at ?x)
        :effect (and (at ?y) (not (at ?x)) (increase (total-cost) (dist ?x ?y)))))""")
    problem = parse_problem("""(define (problem p) (:domain d) (:objects a b)
      (:init (at a) (= (dist a b) 7) (= (dist b a) 3) (= (total-cost) 0))
      (:goal (at a)) (:metric minimize (total-cost)))""")
    assert api.validate(domain, problem, ["(go a b)", "(go b a)"]).cost == 10
    missing = api.validate(domain, problem, ["(go a a)"])
    assert not missing.valid and "(dist a a) has no value" in missing.reason


def test_conditional_effects_quantifiers_and_derived_predicates():
    domain = parse_domain("""(define (domain d) (:requirements :adl :derived-predicates)
      (:types box) (:predicates (open ?b - box) (lit ?b - box) (all-lit))
      (:derived (all-lit) (forall (?b - box) (lit ?b)))
      (:action open-it :parameters (?b - box) :precondition (not (open ?b)) :effect (open ?b))
      (:action flip :parameters ()
        :effect (forall (?b - box) (when (open ?b) (lit ?b)))))""")
    problem = parse_problem("""(define (problem p) (:domain d) (:objects b1 b2 - box)
      (:init) (:goal (all-lit)))""")
    assert not api.validate(domain, problem, ["(open-it b1)", "(flip)"]).valid
    assert api.validate(domain, problem, ["(open-it b1)", "(open-it b2)", "(flip)"]).valid
    twice = api.validate(domain, problem, ["(open-it b1)", "(open-it b1)"])
    assert twice.reason == "step 2, (open-it b1): precondition (not (open b1)) does not hold"


def test_the_command_exits_0_for_a_valid_plan_and_1_with_the_reason(tmp_path, capsys):
    plan = tmp_path / "plan"
    plan.write_text("\n".join(STACK3_PLAN) + "\n; cost = 6 (unit cost)\n")
    assert main(["validate", str(BLOCKS), str(STACK3), str(plan)]) == 0
    plan.write_text("(stack a b)\n")
    assert main(["validate", str(BLOCKS), str(STACK3), str(plan)]) == 1
    assert "step 1, (stack a b): precondition (holding a) does not hold" in capsys.readouterr().out


def test_a_plan_file_with_a_syntax_error_is_an_input_error(tmp_path, capsys):
    plan = tmp_path / "plan"
    plan.write_text("(pick-up a\n")
    assert main(["validate", str(BLOCKS), str(STACK3), str(plan)]) == 31
    assert f"{plan}:1:" in capsys.readouterr().err


OPTICAL = Path(__file__).parent / "data" / "derived" / "optical-telegraphs"  # IPC 2004, not in shared/


def test_derived_predicates_under_nested_quantifiers_validate_in_seconds():
    """optical-telegraphs' derived predicates nest three or four existentials over a
    conjunction whose first atom reads none of them; binding the variables one at a time and
    testing that atom first took the 28-step plan from 9.5 s to 0.5 s (2026-12-17)."""
    import time

    plan = (OPTICAL / "p01.plan").read_text().splitlines()
    plan = [line for line in plan if line.startswith("(")]
    domain, problem = api.load(OPTICAL / "domain.pddl", OPTICAL / "p01.pddl")
    start = time.process_time()
    result = api.validate(domain, problem, plan)
    assert result.valid and result.steps == 28
    assert time.process_time() - start < 5
    truncated = api.validate(domain, problem, plan[:-1])
    assert not truncated.valid and "goal" in truncated.reason
