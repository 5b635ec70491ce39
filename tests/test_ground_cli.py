"""``probplan ground``: counts, JSON, listing, and exit codes for bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from probplan.cli import main

DATA = Path(__file__).parent / "data" / "benchmarks"
GRIPPER = (DATA / "gripper" / "domain.pddl", DATA / "gripper" / "prob01.pddl")


def test_json_reports_counts_and_stage_times(capsys):
    assert main(["ground", *map(str, GRIPPER), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert (out["atoms"], out["actions"], out["axioms"]) == (20, 34, 0)
    assert set(out["time"]) == {"parse", "ground"}


def test_list_shows_the_ground_actions(capsys):
    assert main(["ground", *map(str, GRIPPER), "--list"]) == 0
    out = capsys.readouterr().out
    assert "actions: 34" in out and "(pick ball1 rooma left) cost 1" in out


def test_a_missing_file_is_an_input_error_without_traceback():
    result = subprocess.run(
        [sys.executable, "-m", "probplan.cli", "ground", "nope.pddl", "nope.pddl"],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 31
    assert "nope.pddl" in result.stderr and "Traceback" not in result.stderr


def test_an_unsupported_feature_exits_34_naming_it(tmp_path, capsys):
    domain = tmp_path / "d.pddl"
    domain.write_text("""(define (domain d) (:requirements :durative-actions)
      (:predicates (p))
      (:durative-action a :parameters () :duration (= ?duration 1)
        :condition (at start (p)) :effect (at end (not (p)))))""")
    problem = tmp_path / "p.pddl"
    problem.write_text("(define (problem x) (:domain d) (:init (p)) (:goal (not (p))))")
    assert main(["ground", str(domain), str(problem)]) == 34
    err = capsys.readouterr().err
    assert "durative" in err and f"{domain}:3:" in err


def test_a_bad_command_line_is_an_input_error():
    assert main(["ground", "only-one-file.pddl"]) == 31
