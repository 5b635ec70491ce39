"""``probplan solve`` on PDDL problems: the CLI contract of docs/cli.md.

Plan text and ``--json`` output, ``--plan-file``, exit codes 0 / 11 / 22 / 23 / 31 / 34,
the limits holding for the whole process, and the same plan whatever the hash seed.
Every plan is checked by the lifted validator (probplan.validate), which shares no code
with grounding or search.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from probplan import api
from probplan.cli import main

DATA = Path(__file__).parent / "data" / "benchmarks"
DOMAINS = Path(__file__).parent.parent / "domains"
PROBPLAN = [sys.executable, "-m", "probplan.cli"]

ONEWAY = """(define (domain oneway)
  (:requirements :strips)
  (:predicates (at ?x) (road ?x ?y) (fuel) (visited ?x))
  (:action drive :parameters (?x ?y)
    :precondition (and (at ?x) (road ?x ?y) (fuel))
    :effect (and (not (at ?x)) (at ?y) (not (fuel)) (visited ?y))))
"""
# relaxed-solvable (so no heuristic sees it) but not solvable: one tank, two trips
TWO_TRIPS = """(define (problem two-trips) (:domain oneway)
  (:objects a b c)
  (:init (at a) (road a b) (road a c) (fuel))
  (:goal (and (visited b) (visited c))))
"""


def solve(*args: str, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([*PROBPLAN, "solve", *map(str, args)], capture_output=True, text=True, **kwargs)


def assert_valid(domain: Path, problem: Path, plan: list[str]) -> None:
    validation = api.validate(*api.load(domain, problem), plan)
    assert validation.valid, validation.reason


def plan_lines(stdout: str) -> list[str]:
    return [line for line in stdout.splitlines() if not line.startswith(";")]


def test_plan_text_on_stdout_and_in_the_plan_file(tmp_path, capsys):
    domain, problem = DOMAINS / "blocksworld/domain.pddl", DOMAINS / "blocksworld/stack-8.pddl"
    plan_file = tmp_path / "plan.txt"
    assert main(["solve", str(domain), str(problem), "--plan-file", str(plan_file)]) == 0
    out = capsys.readouterr()
    lines = out.out.splitlines()
    assert lines[-1] == f"; cost = {len(lines) - 1} (unit cost)"
    assert all(line.startswith("(") and line == line.lower() for line in lines[:-1])
    assert plan_file.read_text() == out.out
    assert_valid(domain, problem, lines[:-1])
    assert "expanded" in out.err  # statistics go to stderr


def test_json_output_has_the_contract_keys(capsys):
    domain, problem = DATA / "elevators-opt08-strips/domain.pddl", DATA / "elevators-opt08-strips/p01.pddl"
    assert main(["solve", str(domain), str(problem), "--json", "--search", "astar"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["status"] == "solved"
    assert set(record["time"]) == {"parse", "ground", "search"}
    assert record["expanded"] > 0 and record["generated"] >= record["expanded"]
    validation = api.validate(*api.load(domain, problem), record["plan"])
    assert validation.valid and validation.cost == record["cost"]


def test_general_cost_plans_say_so(capsys):
    domain, problem = DATA / "elevators-opt08-strips/domain.pddl", DATA / "elevators-opt08-strips/p01.pddl"
    assert main(["solve", str(domain), str(problem), "--quiet"]) == 0
    out = capsys.readouterr()
    assert out.out.splitlines()[-1].endswith("(general cost)") and out.err == ""


OPTIMAL = [("ucs", None), ("astar", "lmcut"), ("astar", "hmax")]
SATISFICING = [("gbfs", "hff"), ("lazy-gbfs", "hff"), ("gbfs", "goalcount"), ("wastar", "hadd")]
EVERY = [("bfs", None), *OPTIMAL, *SATISFICING]
# one small problem per feature family: STRIPS, typing, negative preconditions and equality,
# ADL (conditional effects, quantifiers), derived predicates, action costs; optimal searches
# only where they finish in well under a second
FAMILIES = [
    ("gripper", "prob01", EVERY),
    ("rovers", "p01", EVERY),
    ("miconic-fulladl", "f2-0", EVERY),
    ("philosophers", "p01-phil2", EVERY),
    ("psr-small", "p01-s2-n1-l2-f50", EVERY),
    ("mprime", "prob01", SATISFICING),
    (
        "assembly",
        "prob01",
        [("gbfs", "hff"), ("lazy-gbfs", "hff"), ("wastar", "hadd")],
    ),  # goalcount: one goal
    ("elevators-opt08-strips", "p01", SATISFICING),
]


@pytest.mark.parametrize("family", FAMILIES, ids=[d for d, _, _ in FAMILIES])
def test_searches_find_valid_plans_on_each_feature_family(family, capsys):
    name, problem_name, configs = family
    problem = DATA / name / f"{problem_name}.pddl"
    domain = problem.with_name("domain.pddl")
    if not domain.exists():
        domain = problem.with_name(problem_name.split("-")[0] + "-domain.pddl")
    costs = {}
    for search, heuristic in configs:
        args = ["solve", str(domain), str(problem), "--json", "--search", search]
        if heuristic:
            args += ["--heuristic", heuristic]
        assert main([*args, "--time-limit", "20"]) == 0, (search, heuristic)
        record = json.loads(capsys.readouterr().out)
        validation = api.validate(*api.load(domain, problem), record["plan"])
        assert validation.valid, (search, heuristic, validation.reason)
        assert validation.cost == record["cost"]
        costs[search, heuristic] = record["cost"]
    optimal = {costs[config] for config in OPTIMAL if config in costs}
    assert len(optimal) <= 1  # the optimal searches agree
    assert all(cost >= min(optimal, default=0) for cost in costs.values())


def test_a_proved_unsolvable_problem_exits_11(tmp_path):
    (tmp_path / "domain.pddl").write_text(ONEWAY)
    (tmp_path / "two-trips.pddl").write_text(TWO_TRIPS)
    for search in ("bfs", "gbfs", "astar"):
        out = solve(tmp_path / "domain.pddl", tmp_path / "two-trips.pddl", "--search", search, "--json")
        assert out.returncode == 11, out.stderr
        assert json.loads(out.stdout)["status"] == "unsolvable"


def test_time_limit_holds_on_a_hard_problem():
    start = time.monotonic()
    out = solve(
        DATA / "gripper/domain.pddl", DATA / "gripper/prob07.pddl", "--search", "bfs", "--time-limit", "2"
    )
    elapsed = time.monotonic() - start
    assert out.returncode == 23, out.stderr
    assert "timeout" in out.stderr
    assert elapsed < 3.0


def test_memory_limit_ends_with_out_of_memory_cleanly():
    out = solve(
        DATA / "gripper/domain.pddl",
        DATA / "gripper/prob07.pddl",
        "--search",
        "bfs",
        "--memory-limit",
        "100",
        "--time-limit",
        "60",
        "--json",
    )
    assert out.returncode == 22, out.stderr
    assert json.loads(out.stdout)["status"] == "out-of-memory"
    assert "Traceback" not in out.stderr


def test_same_plan_whatever_the_hash_seed():
    domain, problem = DATA / "logistics00/domain.pddl", DATA / "logistics00/probLOGISTICS-4-0.pddl"
    outputs = set()
    for seed in ("1", "2"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        outputs.add(solve(domain, problem, "--quiet", env=env).stdout)
    assert len(outputs) == 1


def test_domain_warnings_on_stderr_for_pddl_and_json_problems_unless_quiet(tmp_path):
    blocks = DOMAINS / "blocksworld"
    undeclared = tmp_path / "domain.pddl"  # uses types without :typing
    undeclared.write_text((blocks / "domain.pddl").read_text().replace(":strips :typing", ":strips"))
    for problem in (blocks / "stack-3.pddl", blocks / "stack-3.json"):
        loud = solve(undeclared, problem)
        assert loud.returncode == 0, loud.stderr
        assert f"{undeclared}:" in loud.stderr and "warning: uses" in loud.stderr and ":typing" in loud.stderr
        quiet = solve(undeclared, problem, "--quiet")
        assert quiet.returncode == 0 and quiet.stderr == "" and quiet.stdout == loud.stdout


def test_refused_combination_and_bad_input_are_errors_without_traceback(tmp_path):
    domain, problem = DOMAINS / "blocksworld/domain.pddl", DOMAINS / "blocksworld/stack-3.pddl"
    refused = solve(domain, problem, "--search", "bfs", "--heuristic", "hff")
    assert refused.returncode == 34 and "bfs takes no heuristic" in refused.stderr
    broken = tmp_path / "broken.pddl"
    broken.write_text("(define (problem p) (:domain blocksworld)\n  (:init (clear a)\n")
    bad = solve(domain, broken)
    assert bad.returncode == 31 and f"{broken}:" in bad.stderr and "Traceback" not in bad.stderr
    missing = solve(domain, tmp_path / "nowhere.pddl")
    assert missing.returncode == 31 and "Traceback" not in missing.stderr
    bad_limit = solve(domain, problem, "--time-limit", "-3")
    assert bad_limit.returncode == 31


def test_a_bug_of_ours_is_exit_35_with_one_line_and_the_traceback_behind_a_switch(
    tmp_path, monkeypatch, capsys
):
    """An exception that is not the input's fault: a message that says so, no traceback
    unless PROBPLAN_DEBUG is set."""
    import probplan.commands.solve as solve_command
    from probplan.errors import EXIT_INTERNAL_ERROR

    def broken(args):
        raise RuntimeError("a planted bug")

    monkeypatch.setattr(solve_command, "run", broken)
    domain, problem = DATA / "gripper" / "domain.pddl", DATA / "gripper" / "prob01.pddl"
    monkeypatch.delenv("PROBPLAN_DEBUG", raising=False)
    assert main(["solve", str(domain), str(problem)]) == EXIT_INTERNAL_ERROR
    err = capsys.readouterr().err
    assert "internal error" in err and "RuntimeError: a planted bug" in err
    assert "Traceback" not in err
    monkeypatch.setenv("PROBPLAN_DEBUG", "1")
    assert main(["solve", str(domain), str(problem)]) == EXIT_INTERNAL_ERROR
    assert "Traceback (most recent call last)" in capsys.readouterr().err
