"""Plan files: the IPC form, timestamped lines, comments, and errors at line and column."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from probplan.errors import EXIT_INPUT_ERROR, InputError, SourceLocation
from probplan.pddl.plan import PlanStep, format_plan, parse_plan


def test_ipc_plan_with_cost_line_comments_and_blank_lines() -> None:
    text = "; a plan\n(pick-up A)\n\n  (STACK a b)   ; then stack\n; cost = 2 (unit cost)\n"
    steps = parse_plan(text, "p.plan")
    assert steps == (PlanStep("pick-up", ("a",)), PlanStep("stack", ("a", "b")))
    assert steps[1].location == SourceLocation("p.plan", 4, 3)
    assert str(steps[1]) == "(stack a b)"


def test_timestamped_plan_with_durations() -> None:
    text = "0: (unstack c a) [1]\n1.000: ( put-down c )\n2:(noop)[1.5]\n"
    assert parse_plan(text) == (
        PlanStep("unstack", ("c", "a")),
        PlanStep("put-down", ("c",)),
        PlanStep("noop", ()),
    )


def test_empty_plan() -> None:
    assert parse_plan("; cost = 0 (unit cost)\n") == ()


@pytest.mark.parametrize(
    "line,column,expected",
    [
        ("pick-up a", 1, "expected '(' to start a plan step, found 'pick-up'"),
        ("(pick-up a", 11, "expected ')' to close the plan step"),
        ("()", 2, "expected an action name after '('"),
        ("(pick-up a) (put-down a)", 13, "expected the end of the line after the step"),
        ("(pick-up ?x)", 10, "expected an object name or ')', found '?x)'"),
        ("0: pick-up", 4, "expected '(' to start a plan step"),
        ("(pick-up a) [1", 13, "expected the end of the line"),
    ],
)
def test_a_bad_line_is_reported_at_its_column(line: str, column: int, expected: str) -> None:
    with pytest.raises(InputError) as caught:
        parse_plan(f"(noop)\n{line}\n", "p.plan")
    error = caught.value
    assert error.exit_code == EXIT_INPUT_ERROR
    assert error.location == SourceLocation("p.plan", 2, column)
    assert expected in error.message
    assert str(error).splitlines()[0].startswith(f"p.plan:2:{column}: error: ")
    assert str(error).splitlines()[-1].strip() == "^"


NAMES = st.from_regex(r"[a-z][a-z0-9_-]{0,6}", fullmatch=True)


@given(st.lists(st.builds(PlanStep, NAMES, st.lists(NAMES, max_size=3).map(tuple)), max_size=8))
def test_format_and_parse_round_trip(steps: list[PlanStep]) -> None:
    assert parse_plan(format_plan(steps)) == tuple(steps)
