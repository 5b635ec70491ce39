"""JSON problems: what a good one becomes, and every way a bad one is reported.

Each bad input must raise an InputError (exit 31) whose message names the key and what is
wrong, at the line and column of the offending key or value.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from probplan.cli import main
from probplan.errors import EXIT_INPUT_ERROR, InputError
from probplan.jsonproblem import (
    belief_problem,
    ground_json_problem,
    load_json_problem,
    parse_json_problem,
)
from probplan.pddl import syntax as ast
from probplan.pddl.parser import load_domain, parse_domain

DOMAINS = Path(__file__).resolve().parent.parent / "domains"
BLOCKS = load_domain(DOMAINS / "blocksworld" / "domain.pddl")
SORTING = load_domain(DOMAINS / "sorting" / "domain.pddl")

GOOD = """{
  "problem": "stack-3",
  "domain": "blocksworld",
  "objects": {"a": "block", "b": "block", "c": "block"},
  "init": {"(clear a)": 0.6, "(clear b)": 0.3, "(on a b)": 0.7, "(handempty)": 1},
  "goal": {"(on b c)": 0.95, "(clear b)": 0.9, "(on a b)": 0.05}
}"""

# a domain with a constant, a type hierarchy, an untyped variant and a derived predicate
HIERARCHY = parse_domain(
    """(define (domain shapes)
  (:requirements :typing :derived-predicates)
  (:types thing block cup - thing)
  (:constants table - thing)
  (:predicates (on ?x - block ?y - thing) (near ?x - thing ?y - thing) (free ?x - thing))
  (:derived (free ?x - thing) (not (near ?x ?x)))
  (:action touch :parameters (?x - block) :precondition (on ?x table) :effect (near ?x ?x)))""",
    "shapes.pddl",
)
UNTYPED = parse_domain(
    """(define (domain plain) (:predicates (p ?x) (q))
  (:action a :parameters (?x) :precondition (p ?x) :effect (q)))""",
    "plain.pddl",
)


def test_a_good_problem_is_read_in_order_with_its_probabilities():
    problem = parse_json_problem(GOOD, "stack-3.json", BLOCKS)
    assert problem.name == "stack-3" and problem.domain_name == "blocksworld"
    assert [o.name for o in problem.objects] == ["a", "b", "c"]
    assert [(a.text, a.probability) for a in problem.init] == [
        ("(clear a)", 0.6),
        ("(clear b)", 0.3),
        ("(on a b)", 0.7),
        ("(handempty)", 1.0),
    ]
    assert not problem.is_crisp
    assert [str(a) for a in problem.uncertain()] == ["(clear a)", "(clear b)", "(on a b)"]


def test_classical_problem_holds_the_possibly_true_atoms_and_the_wanted_goal():
    problem = parse_json_problem(GOOD, "stack-3.json", BLOCKS)
    classical = problem.classical()
    assert [str(a) for a in classical.init] == ["(clear a)", "(clear b)", "(on a b)", "(handempty)"]
    goal = classical.goal.args
    assert [str(g) for g in goal[:2]] == ["(on b c)", "(clear b)"]
    assert isinstance(goal[2], ast.Not) and str(goal[2].arg) == "(on a b)"


def test_discretized_problem_thresholds_init_and_goal_into_states():
    problem = parse_json_problem(GOOD, "stack-3.json", BLOCKS)
    sp = problem.classical(threshold=0.65)
    assert [str(a) for a in sp.init] == ["(on a b)", "(handempty)"]
    assert [str(g) for g in sp.goal.args] == ["(on b c)", "(clear b)"]
    sp = problem.classical(threshold=0.92)
    assert [str(g) for g in sp.goal.args] == ["(on b c)"]


def test_grounded_belief_follows_the_json_probabilities():
    problem = parse_json_problem(GOOD, "stack-3.json", BLOCKS)
    belief = ground_json_problem(BLOCKS, problem)
    task = belief.task
    init = {a.text: a.probability for a in problem.init}
    for i, text in enumerate(task.atoms):
        assert belief.initial[i] == init.get(text, 0.0)
    # uncertain atoms stay in the task even though grounding could otherwise drop them
    assert {"(clear a)", "(clear b)", "(on a b)"} <= set(task.atoms)
    assert list(belief.goal.target) == [0.95, 0.9, 0.05]
    # nothing is ever on the table, so nothing can be picked up: (on b c) is unreachable
    assert "(on b c)" not in task.atoms
    assert belief.goal.index[0] == -1 and belief.goal.constant[0] == 0.0
    assert [task.atoms[i] for i in belief.goal.index[1:]] == ["(clear b)", "(on a b)"]


def test_goal_atoms_outside_the_task_keep_their_initial_truth():
    text = """{"objects": {"a": "block"},
      "init": {"(clear a)": 1, "(ontable a)": 1, "(handempty)": 1},
      "goal": {"(on a a)": 0.2, "(ontable a)": 0.9}}"""
    problem = parse_json_problem(text, "p.json", BLOCKS)
    task = ground_json_problem(BLOCKS, problem).task
    # pretend the grounder dropped every goal atom: the belief must still score them
    stripped = type(task)(task.name, task.domain_name, (), 0, frozenset(), (), (), (), has_costs=False)
    goal = belief_problem(stripped, problem).goal
    assert list(goal.index) == [-1, -1]
    assert list(goal.constant) == [0.0, 1.0]
    assert goal.distance(np.zeros(0), "l1") == pytest.approx(0.2 + 0.1)


def test_untyped_domains_take_a_list_of_objects():
    text = '{"objects": ["o1", "o2"], "init": {"(p o1)": 0.5}, "goal": {"(q)": 1}}'
    problem = parse_json_problem(text, "plain.json", UNTYPED)
    assert [(o.name, o.types) for o in problem.objects] == [("o1", ("object",)), ("o2", ("object",))]


def test_constants_are_objects_and_subtypes_fit():
    text = '{"objects": {"b1": "block"}, "init": {"(on b1 table)": 0.9}, "goal": {"(near b1 b1)": 1}}'
    problem = parse_json_problem(text, "shapes.json", HIERARCHY)
    assert str(problem.init[0].atom) == "(on b1 table)"


def test_names_are_case_insensitive():
    text = '{"objects": {"A": "Block"}, "init": {"( CLEAR  A )": 1}, "goal": {"(clear a)": 1}}'
    problem = parse_json_problem(text, "p.json", BLOCKS)
    assert problem.objects[0].name == "a" and problem.init[0].text == "(clear a)"


# --- bad inputs: (text, domain, expected message fragment, line, column) ----------------


def _replace(old: str, new: str) -> str:
    assert old in GOOD
    return GOOD.replace(old, new, 1)


BAD = {
    "syntax": (GOOD[:-2], BLOCKS, "invalid JSON", 6, 65),
    "trailing comma": (_replace('"(on a b)": 0.05}', '"(on a b)": 0.05,}'), BLOCKS, "invalid JSON", 6, 65),
    "not an object": ("[1, 2]", BLOCKS, "found a list", 1, 1),
    "unknown section": (_replace('"goal"', '"gaol"'), BLOCKS, "unknown section 'gaol'", 6, 3),
    "missing goal": (
        '{"objects": {}, "init": {}}',
        BLOCKS,
        "missing section 'goal'",
        1,
        1,
    ),
    "missing objects": ('{"init": {}, "goal": {}}', BLOCKS, "missing section 'objects'", 1, 1),
    "missing init": ('{"objects": {}, "goal": {}}', BLOCKS, "missing section 'init'", 1, 1),
    "duplicate section": (
        _replace('"goal"', '"init": {},\n  "goal"'),
        BLOCKS,
        "duplicate key 'init'",
        6,
        3,
    ),
    "domain mismatch": (_replace('"blocksworld"', '"blocks"'), BLOCKS, "domain 'blocks'", 3, 13),
    "domain not a string": (_replace('"blocksworld"', "7"), BLOCKS, "domain: expected a string", 3, 13),
    "problem not a string": (_replace('"stack-3"', "null"), BLOCKS, "found null", 2, 14),
    "objects a number": (
        _replace('{"a": "block", "b": "block", "c": "block"}', "3"),
        BLOCKS,
        "objects: expected {name: type}",
        4,
        14,
    ),
    "objects listed for a typed domain": (
        _replace('{"a": "block", "b": "block", "c": "block"}', '["a", "b", "c"]'),
        BLOCKS,
        "the domain is typed",
        4,
        14,
    ),
    "type not a string": (
        _replace('"c": "block"', '"c": 1'),
        BLOCKS,
        "objects: 'c': expected a string",
        4,
        48,
    ),
    "unknown type": (_replace('"c": "block"', '"c": "cube"'), BLOCKS, "unknown type 'cube'", 4, 48),
    "bad object name": (_replace('"c": "block"', '"c d": "block"'), BLOCKS, "not a PDDL name", 4, 43),
    "object declared twice": (
        _replace('"c": "block"', '"c": "block", "C": "block"'),
        BLOCKS,
        "declared twice",
        4,
        57,
    ),
    "duplicate object key": (
        _replace('"c": "block"', '"c": "block", "c": "block"'),
        BLOCKS,
        "objects: duplicate key 'c'",
        4,
        57,
    ),
    "init not an object": (
        _replace('{"(clear a)": 0.6, "(clear b)": 0.3, "(on a b)": 0.7, "(handempty)": 1}', "[]"),
        BLOCKS,
        "init: expected an object",
        5,
        11,
    ),
    "not an atom": (_replace('"(clear a)"', '"clear a"'), BLOCKS, "expected a ground atom", 5, 12),
    "nested atom": (_replace('"(clear a)"', '"(clear (a))"'), BLOCKS, "expected a ground atom", 5, 12),
    "unknown predicate": (_replace('"(clear a)"', '"(clean a)"'), BLOCKS, "unknown predicate 'clean'", 5, 12),
    "wrong arity": (
        _replace('"(on a b)": 0.7', '"(on a)": 0.7'),
        BLOCKS,
        "takes 2 argument(s), found 1",
        5,
        48,
    ),
    "unknown object": (_replace('"(on b c)"', '"(on b d)"'), BLOCKS, "unknown object 'd'", 6, 12),
    # a misspelt name: the closest one is suggested
    "misspelt section": (_replace('"goal"', '"gaol"'), BLOCKS, "'gaol' (did you mean 'goal'?)", 6, 3),
    "misspelt type": (
        _replace('"c": "block"', '"c": "blok"'),
        BLOCKS,
        "'blok' (did you mean 'block'?)",
        4,
        48,
    ),
    "misspelt predicate": (
        _replace('"(clear a)"', '"(claer a)"'),
        BLOCKS,
        "'claer' (did you mean 'clear'?)",
        5,
        12,
    ),
    "misspelt object": (_replace('"(on b c)"', '"(on bb c)"'), BLOCKS, "'bb' (did you mean 'b'?)", 6, 12),
    "probability a string": (_replace("0.6", '"0.6"'), BLOCKS, "found a string", 5, 25),
    "probability true": (_replace("0.6", "true"), BLOCKS, "found true", 5, 25),
    "probability a list": (_replace("0.6", "[0.6]"), BLOCKS, "found a list", 5, 25),
    "probability NaN": (_replace("0.6", "NaN"), BLOCKS, "NaN is not a probability", 5, 25),
    "probability infinite": (_replace("0.6", "Infinity"), BLOCKS, "outside [0, 1]", 5, 25),
    # json.loads raised ValueError (exit 35): CPython reads integers of at most 4300 digits
    "probability of 5001 digits": (_replace("0.6", "1" + "0" * 5000), BLOCKS, "too long to read", 5, 25),
    "probability above one": (
        _replace("0.95", "1.5"),
        BLOCKS,
        "'(on b c)': probability 1.5 is outside",
        6,
        24,
    ),
    "probability negative": (_replace("0.3", "-0.1"), BLOCKS, "probability -0.1 is outside", 5, 43),
    "goal not an object": (
        _replace('{"(on b c)": 0.95, "(clear b)": 0.9, "(on a b)": 0.05}', '"on b c"'),
        BLOCKS,
        "goal: expected an object",
        6,
        11,
    ),
    "atom repeated in other spelling": (
        _replace('"(clear b)": 0.3', '"(clear b)": 0.3, "(CLEAR B)": 0.4'),
        BLOCKS,
        "repeats the atom (clear b)",
        5,
        48,
    ),
    "duplicate atom key": (
        _replace('"(clear b)": 0.9', '"(clear b)": 0.9, "(clear b)": 0.8'),
        BLOCKS,
        "goal: duplicate key '(clear b)'",
        6,
        48,
    ),
}

BAD_ELSEWHERE = {
    "wrong type in a typed domain": (
        '{"objects": {"item_0": "item", "item_1": "item"},\n "init": {"(in item_0 item_1)": 0.5},'
        ' "goal": {}}',
        SORTING,
        "does not fit parameter ?c of 'in', which wants container",
        2,
        11,
    ),
    "a supertype where a subtype is wanted": (
        '{"objects": {"t1": "thing"}, "init": {"(on t1 table)": 0.5}, "goal": {}}',
        HIERARCHY,
        "object 't1' of type thing does not fit",
        1,
        39,
    ),
    "constant redeclared with another type": (
        '{"objects": {"table": "block"}, "init": {}, "goal": {}}',
        HIERARCHY,
        "constant of the domain of type thing",
        1,
        14,
    ),
    "derived predicate in init": (
        '{"objects": {}, "init": {"(free table)": 1}, "goal": {}}',
        HIERARCHY,
        "'free' is a derived predicate",
        1,
        26,
    ),
    "typed object in an untyped domain": (
        '{"objects": {"o1": "thing"}, "init": {}, "goal": {}}',
        UNTYPED,
        "unknown type 'thing'",
        1,
        20,
    ),
    "object list of numbers": (
        '{"objects": ["o1", 2], "init": {}, "goal": {}}',
        UNTYPED,
        "objects: expected a string, found a number",
        1,
        20,
    ),
}


@pytest.mark.parametrize("case", sorted(BAD) + sorted(BAD_ELSEWHERE))
def test_bad_input_is_an_input_error_at_the_key(case):
    text, domain, fragment, line, column = BAD.get(case) or BAD_ELSEWHERE[case]
    with pytest.raises(InputError) as caught:
        parse_json_problem(text, "bad.json", domain)
    error = caught.value
    assert error.exit_code == EXIT_INPUT_ERROR
    assert fragment in error.message, error.message
    assert (error.location.file, error.location.line, error.location.column) == (
        "bad.json",
        line,
        column,
    ), str(error)
    assert str(error).startswith(f"bad.json:{line}:{column}: error: ")


def test_a_missing_file_is_an_input_error():
    with pytest.raises(InputError, match="no such file"):
        load_json_problem("/nonexistent/p.json", BLOCKS)


def test_the_command_line_reports_bad_json_without_a_traceback(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text(_replace("0.6", "1.6"))
    code = main(["solve", str(DOMAINS / "blocksworld" / "domain.pddl"), str(bad)])
    err = capsys.readouterr().err
    assert code == EXIT_INPUT_ERROR
    assert f"{bad}:5:25: error: init: '(clear a)': probability 1.6 is outside [0, 1]" in err
    assert "Traceback" not in err


def test_every_json_problem_in_domains_loads():
    files = sorted(DOMAINS.glob("*/*.json"))
    assert files
    for path in files:
        domain = load_domain(path.parent / "domain.pddl")
        problem = load_json_problem(path, domain)
        assert problem.goal, path
        json.loads(path.read_text())
