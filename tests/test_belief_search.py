"""Belief search on soft problems, and `probplan solve` on .json problems.

The paper's Figure 3 cases: the Continuous Planner (CP) plans for a goal distribution whose
thresholded state is wrong (On(H,G) missed) or invalid (On(E,A) and Clear(A)), while the
discretised symbolic planner (SP) misses the block or fails.  Then the stopping rule, the
minimum-applicability cut, limits, and the output contract.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from probplan.belief.model import compile_model
from probplan.belief.search import BeliefSearchOptions, search
from probplan.cli import main
from probplan.errors import EXIT_INPUT_ERROR, EXIT_UNSOLVABLE, EXIT_UNSUPPORTED
from probplan.jsonproblem import ground_json_problem, load_json_problem
from probplan.outcome import Limits, Status
from probplan.pddl.parser import load_domain

DOMAINS = Path(__file__).resolve().parent.parent / "domains"
BLOCKS = DOMAINS / "blocksworld"
SORTING = DOMAINS / "sorting"
FIGURE_3A = BLOCKS / "figure3a-missing-on-h-g.json"
FIGURE_3B = BLOCKS / "figure3b-on-e-a-and-clear-a.json"


def solve(capsys, domain: Path, problem: Path, *options: str) -> tuple[int, dict]:
    """``probplan solve --json``; these are the Continuous Planner's tests: --method cp
    unless the options choose (the default method is mpv)."""
    if not {"--method", "--discretize"}.intersection(options):
        options = ("--method", "cp", *options)
    code = main(["solve", str(domain / "domain.pddl"), str(problem), "--json", *options])
    return code, json.loads(capsys.readouterr().out)


def belief_of(domain_dir: Path, problem: Path):
    domain = load_domain(domain_dir / "domain.pddl")
    belief = ground_json_problem(domain, load_json_problem(problem, domain))
    return belief, compile_model(belief.task)


# --- the paper's Figure 3 -------------------------------------------------------------


def test_figure_3a_cp_stacks_h_on_g_which_the_thresholded_goal_misses(capsys):
    code, cp = solve(capsys, BLOCKS, FIGURE_3A)
    assert code == 0 and cp["status"] == "closest"  # a plan; the goal test is not met
    assert "(stack h g)" in cp["plan"]
    code, sp = solve(capsys, BLOCKS, FIGURE_3A, "--discretize", "0.5")
    assert code == 0 and "(stack h g)" not in sp["plan"]
    # SP's plan, attempted on the belief, ends farther from the goal distribution
    assert cp["belief"]["final_distance"] < sp["belief"]["final_distance"]
    assert cp["belief"]["goal_probability"] > sp["belief"]["goal_probability"]


def test_figure_3b_cp_plans_for_an_invalid_goal_that_sp_cannot_reach(capsys):
    code, cp = solve(capsys, BLOCKS, FIGURE_3B)
    assert code == 0 and "(stack e a)" in cp["plan"]
    assert not cp["belief"]["goal_test"]  # (clear a) cannot be likely with e on a
    assert cp["belief"]["final_distance"] < cp["belief"]["initial_distance"] / 2
    # the thresholded goal holds (on e a) and (clear a), which the grounder's mutex
    # invariants prove unreachable: SP fails at once
    code, sp = solve(capsys, BLOCKS, FIGURE_3B, "--discretize", "0.5", "--time-limit", "10")
    assert code == 11 and sp["status"] == "unsolvable" and sp["plan"] is None


def test_sorting_goal_with_an_item_in_two_containers(capsys):
    problem = SORTING / "sort-4-two-containers.json"
    code, cp = solve(capsys, SORTING, problem)
    assert code == 0 and "(put-in item_1 container_3)" in cp["plan"]
    code, sp = solve(capsys, SORTING, problem, "--discretize", "0.5")
    assert code == EXIT_UNSOLVABLE and sp["status"] == "unsolvable"


def test_the_plan_improves_every_goal_atom_the_paper_cares_about():
    belief, model = belief_of(BLOCKS, FIGURE_3A)
    result = search(model, belief.goal, belief.initial, BeliefSearchOptions(), Limits(), crisp=False)
    p = belief.initial
    for action in result.plan:
        p = model.attempt(p, action)
    on_h_g = belief.task.atom_index["(on h g)"]
    assert belief.initial[on_h_g] < 0.1 and p[on_h_g] > 0.5


# --- search behaviour on soft beliefs ---------------------------------------------------


def test_the_search_crosses_the_plateau_of_the_first_pick_up():
    belief, model = belief_of(BLOCKS, BLOCKS / "stack-8-noisy.json")
    result = search(model, belief.goal, belief.initial, BeliefSearchOptions(), Limits(), crisp=False)
    first = model.attempt(belief.initial, result.plan[0])
    assert belief.goal.distance(first, "l1") > belief.goal.distance(belief.initial, "l1")
    assert result.status is Status.SOLVED and len(result.plan) >= 6


def test_patience_bounds_the_expansions_after_the_last_improvement():
    belief, model = belief_of(BLOCKS, BLOCKS / "stack-8-noisy.json")
    for patience in (5, 50):
        options = BeliefSearchOptions(patience=patience)
        result = search(model, belief.goal, belief.initial, options, Limits(), crisp=False)
        assert result.statistics["stopped"] == "patience"
        assert result.status is Status.SOLVED and not result.statistics["goal_reached"]
    short = search(model, belief.goal, belief.initial, BeliefSearchOptions(patience=5), Limits(), crisp=False)
    assert short.expanded < result.expanded


def test_require_goal_turns_a_best_effort_plan_into_a_failure(capsys):
    code, out = solve(capsys, BLOCKS, FIGURE_3B, "--require-goal")
    assert code == 12 and out["status"] == "unsolved" and out["plan"] is None


def _consistent_noisy_problem(tmp_path: Path) -> Path:
    """Three blocks on the table, a tower as the goal, soft but not contradictory."""
    blocks = ["a", "b", "c"]
    atoms = ["(handempty)"] + [f"({p} {x})" for p in ("ontable", "clear", "holding") for x in blocks]
    atoms += [f"(on {x} {y})" for x in blocks for y in blocks if x != y]
    start = {"(handempty)"} | {f"(ontable {x})" for x in blocks} | {f"(clear {x})" for x in blocks}
    goal = {"(handempty)", "(ontable c)", "(on b c)", "(on a b)", "(clear a)"}
    problem = {
        "objects": dict.fromkeys(blocks, "block"),
        "init": {a: 0.95 if a in start else 0.02 for a in atoms},
        "goal": {a: 0.9 if a in goal else 0.05 for a in atoms},
    }
    path = tmp_path / "tower.json"
    path.write_text(json.dumps(problem))
    return path


def test_a_reachable_soft_goal_stops_at_the_goal_test(capsys, tmp_path):
    code, out = solve(capsys, BLOCKS, _consistent_noisy_problem(tmp_path))
    assert code == 0 and out["belief"]["goal_test"] and out["belief"]["stopped"] == "goal"
    assert out["plan"] == ["(pick-up b)", "(stack b c)", "(pick-up a)", "(stack a b)"]
    assert out["belief"]["violated"] == {}


def test_a_strict_tolerance_returns_the_closest_belief_instead(capsys, tmp_path):
    code, out = solve(capsys, BLOCKS, _consistent_noisy_problem(tmp_path), "--goal-tolerance", "0.05")
    assert code == 0 and not out["belief"]["goal_test"]
    assert out["belief"]["stopped"] in ("patience", "exhausted")
    assert out["plan"][-1] == "(stack a b)"


def test_no_action_above_the_minimum_applicability_is_no_plan(capsys):
    code, out = solve(capsys, BLOCKS, FIGURE_3A, "--min-applicability", "0.99")
    assert code == 12 and out["status"] == "unsolved"


def test_applicability_of_every_step_respects_the_minimum():
    belief, model = belief_of(BLOCKS, FIGURE_3A)
    for minimum in (0.5, 0.85):
        options = BeliefSearchOptions(min_applicability=minimum)
        result = search(model, belief.goal, belief.initial, options, Limits(), crisp=False)
        p = belief.initial
        for action in result.plan:
            app = model.applicability(p)[action]
            assert app >= minimum
            p = model.attempt(p, action, app)


def test_expansion_limit_ends_without_a_plan():
    belief, model = belief_of(BLOCKS, FIGURE_3A)
    result = search(
        model, belief.goal, belief.initial, BeliefSearchOptions(), Limits(max_expansions=3), crisp=False
    )
    assert result.status is Status.UNSOLVED and result.plan is None and result.expanded == 3


@pytest.mark.parametrize("algorithm", ["astar", "wastar", "gbfs", "ucs", "bfs"])
@pytest.mark.parametrize("distance", ["l1", "kl", "goal-probability"])
def test_every_search_and_distance_returns_an_applicable_improving_plan(algorithm, distance):
    belief, model = belief_of(SORTING, SORTING / "sort-4-noisy.json")
    options = BeliefSearchOptions(algorithm=algorithm, distance=distance, patience=50)
    result = search(model, belief.goal, belief.initial, options, Limits.from_seconds(10), crisp=False)
    assert result.status is Status.SOLVED
    p = belief.initial
    for action in result.plan:
        p = model.attempt(p, action)
    final, initial = belief.goal.distance(p, distance), belief.goal.distance(belief.initial, distance)
    assert final < initial
    assert final == pytest.approx(result.statistics["best_distance"], rel=1e-9, abs=1e-9)


def test_finer_duplicate_bins_keep_more_nodes():
    belief, model = belief_of(BLOCKS, FIGURE_3A)
    counts = []
    for bins in (2, 100):
        options = BeliefSearchOptions(duplicate_bins=bins, patience=30)
        counts.append(search(model, belief.goal, belief.initial, options, Limits(), crisp=False).generated)
    assert counts[0] < counts[1]


def _soft_search(tmp_path: Path, domain_dir: Path, problem: dict, options: BeliefSearchOptions):
    path = tmp_path / "problem.json"
    path.write_text(json.dumps(problem))
    belief, model = belief_of(domain_dir, path)
    result = search(model, belief.goal, belief.initial, options, Limits(max_expansions=5000), crisp=False)
    return result, [belief.task.actions[a].name for a in result.plan or ()]


def test_a_closer_belief_reached_at_the_same_cost_takes_its_key_over(tmp_path):
    """a1 and a2 both make (m) likely: one thresholded key.  a1, more applicable, comes
    first; a2 also lowers (w), which the goal wants false, without moving it across 0.5:
    its belief is closer, and it must not be dropped as a duplicate of a1's."""
    domain = tmp_path / "domain.pddl"
    domain.write_text(
        """(define (domain two-ways) (:predicates (s) (t) (m) (w))
  (:action a1 :parameters () :precondition (s) :effect (m))
  (:action a2 :parameters () :precondition (t) :effect (and (m) (not (w)))))"""
    )
    problem = {
        "objects": [],
        "init": {"(s)": 0.7, "(t)": 0.6, "(m)": 0.1, "(w)": 0.45},
        "goal": {"(m)": 1.0, "(w)": 0.0},
    }
    result, plan = _soft_search(tmp_path, tmp_path, problem, BeliefSearchOptions())
    assert plan == ["(a2)"] and result.statistics["goal_reached"]
    assert result.statistics["best_distance"] == pytest.approx(0.36 + 0.18)


def test_an_action_needing_three_atoms_at_0_7_is_attempted_by_default(tmp_path):
    """Its applicability is 0.7³ = 0.34: a floor of 0.5 left no plan at all."""
    problem = {
        "objects": {"a": "block"},
        "init": {"(clear a)": 0.7, "(ontable a)": 0.7, "(handempty)": 0.7},
        "goal": {"(holding a)": 0.95},
    }
    _, plan = _soft_search(tmp_path, BLOCKS, problem, BeliefSearchOptions())
    assert plan == ["(pick-up a)"]
    result, _ = _soft_search(tmp_path, BLOCKS, problem, BeliefSearchOptions(min_applicability=0.5))
    assert result.plan is None


def _reached_goal_with_a_confused_atom(blocks: str = "abcd") -> dict:
    """A on B, the other blocks on the table, read at 0.95 / 0.05; the goal is the same
    state but with (on a b) at 0.46, wanted false: the Figure-3(a) confusion, once the
    closed loop has reached the goal."""
    atoms = ["(handempty)"] + [f"({p} {x})" for p in ("ontable", "clear", "holding") for x in blocks]
    atoms += [f"(on {x} {y})" for x in blocks for y in blocks if x != y]
    true = {"(handempty)", "(on a b)", "(clear a)", "(ontable b)"}
    true |= {f"({p} {x})" for p in ("ontable", "clear") for x in blocks[2:]}
    init = {a: 0.95 if a in true else 0.05 for a in atoms}
    return {"objects": dict.fromkeys(blocks, "block"), "init": init, "goal": init | {"(on a b)": 0.46}}


def test_a_goal_test_passed_by_smearing_does_not_end_the_search(tmp_path):
    """Attempts of low applicability can pull (on a b) under 0.5 while every other atom
    drifts from its target (a nine-step juggle of the four blocks): that node passes the goal
    test but is farther from the goal distribution than the initial belief, and executed, it
    undid the reached goal.  Nothing is closer, so there is no plan.  (The floor is given:
    the juggle needs attempts below 0.5.)"""
    options = BeliefSearchOptions(min_applicability=0.2)
    result, plan = _soft_search(tmp_path, BLOCKS, _reached_goal_with_a_confused_atom(), options)
    assert result.plan is None and not result.statistics["goal_reached"]


def _noisy_towers(seed: int) -> tuple[dict, set[tuple[str, str]]]:
    """Eight blocks on the table, a goal of a 4- and a 3-tower; every atom read as
    sigmoid(±3 + z), z ~ N(0, 1), in the start and in the goal (the noise benchmark's σ = 1)."""
    rng = np.random.default_rng(seed)
    blocks = [f"b{i}" for i in range(8)]
    atoms = ["(handempty)"] + [f"({p} {x})" for p in ("ontable", "clear", "holding") for x in blocks]
    atoms += [f"(on {x} {y})" for x in blocks for y in blocks]
    order = [blocks[i] for i in rng.permutation(8)]
    on = {(t[k + 1], t[k]) for t in (order[:4], order[4:7]) for k in range(len(t) - 1)}
    start = {"(handempty)"} | {f"({p} {b})" for p in ("ontable", "clear") for b in blocks}
    goal = {f"(on {u} {lo})" for u, lo in on} | {"(handempty)"}
    goal |= {f"(ontable {b})" for b in blocks if b not in {u for u, _ in on}}
    goal |= {f"(clear {b})" for b in blocks if b not in {lo for _, lo in on}}

    def noisy(true: set[str]) -> dict[str, float]:
        z = rng.standard_normal(len(atoms))
        return {
            a: round(float(1 / (1 + np.exp(-(3 * (a in true or -1) + z[i])))), 4) for i, a in enumerate(atoms)
        }

    problem = {"objects": dict.fromkeys(blocks, "block"), "init": noisy(start), "goal": noisy(goal)}
    return problem, on


def _bottom_up(plan: list[str], on: set[tuple[str, str]]) -> bool:
    """No block is stacked onto a block that has still to be put on its own goal support."""
    below, placed = dict(on), set()
    for step in plan:
        name, *args = step.strip("()").split()
        if name == "stack":
            if args[1] in below and args[1] not in placed:
                return False
            if tuple(args) in on:
                placed.add(args[0])
    return True


@pytest.mark.parametrize("seed", [3, 7])
def test_the_default_search_stacks_noisy_towers_bottom_up(tmp_path, seed):
    """With 200 expansions of patience (or a floor of 0.5) the search stopped at the closest
    belief of a shorter plan that starts a tower on a block which must still move — a state
    the closed loop cannot repair, since every repair looks farther from the goal."""
    problem, on = _noisy_towers(seed)
    _, plan = _soft_search(tmp_path, BLOCKS, problem, BeliefSearchOptions())
    assert _bottom_up(plan, on) and len(plan) >= 9
    for worse in (BeliefSearchOptions(patience=200), BeliefSearchOptions(min_applicability=0.5)):
        _, short = _soft_search(tmp_path, BLOCKS, problem, worse)
        assert not _bottom_up(short, on)


# --- the command line ---------------------------------------------------------------------


def test_crisp_json_problem_gives_the_pddl_problems_plan(capsys):
    code, belief = solve(capsys, BLOCKS, BLOCKS / "stack-3.json", "--search", "gbfs")
    pddl = main(
        [
            "solve",
            str(BLOCKS / "domain.pddl"),
            str(BLOCKS / "stack-3.pddl"),
            "--json",
            "--search",
            "gbfs",
            "--heuristic",
            "goalcount",
        ]
    )
    discrete = json.loads(capsys.readouterr().out)
    assert code == pddl == 0
    assert belief["plan"] == discrete["plan"] and belief["belief"]["goal_test"]
    assert belief["belief"]["goal_probability"] == 1.0 and belief["belief"]["final_distance"] == 0.0


def test_json_output_carries_the_belief_object(capsys):
    code, out = solve(capsys, BLOCKS, FIGURE_3A)
    assert set(out) >= {"status", "plan", "cost", "expanded", "generated", "time", "belief"}
    report = out["belief"]
    assert set(report) >= {"final_distance", "goal_probability", "applicability", "goal_test"}
    assert len(report["applicability"]) == len(out["plan"]) == out["cost"]
    assert all(a >= 0.5 for a in report["applicability"])
    assert report["violated"] == {"(on h g)": pytest.approx(report["violated"]["(on h g)"])}
    assert set(out["time"]) == {"parse", "ground", "search"}


def test_plain_output_is_the_plan_and_the_cost_line(capsys, tmp_path):
    plan_file = tmp_path / "plan.txt"
    code = main(["solve", str(BLOCKS / "domain.pddl"), str(FIGURE_3A), "--plan-file", str(plan_file)])
    out, err = capsys.readouterr()
    lines = out.splitlines()
    assert code == 0 and lines[-1] == f"; cost = {len(lines) - 1} (unit cost)"
    assert all(line.startswith("(") and line == line.lower() for line in lines[:-1])
    assert plan_file.read_text() == out
    assert "; belief: l1 distance" in err


def test_classical_options_are_refused_for_the_belief_planner(capsys):
    cp = ["--method", "cp"]
    code = main(["solve", str(BLOCKS / "domain.pddl"), str(FIGURE_3A), "--heuristic", "hff", *cp])
    assert code == EXIT_INPUT_ERROR and "--discretize" in capsys.readouterr().err
    code = main(["solve", str(BLOCKS / "domain.pddl"), str(FIGURE_3A), "--search", "lazy-gbfs", *cp])
    assert code == EXIT_INPUT_ERROR and "no search lazy-gbfs" in capsys.readouterr().err
    assert (
        main(
            [
                "solve",
                str(BLOCKS / "domain.pddl"),
                str(FIGURE_3A),
                "--search",
                "lazy-gbfs",
                "--discretize",
                "0.5",
            ]
        )
        == 0
    )


@pytest.mark.parametrize(
    "option",
    [
        ["--discretize", "1.5"],
        ["--goal-tolerance", "1"],
        ["--min-applicability", "0"],
        ["--duplicate-bins", "1"],
        ["--distance", "l2"],
        ["--patience", "0"],
    ],
)
def test_bad_belief_options_are_input_errors(capsys, option):
    assert main(["solve", str(BLOCKS / "domain.pddl"), str(FIGURE_3A), *option]) == EXIT_INPUT_ERROR


def test_derived_predicates_are_refused_in_belief_mode(capsys, tmp_path):
    domain = tmp_path / "domain.pddl"
    domain.write_text(
        """(define (domain lamps) (:requirements :derived-predicates)
  (:predicates (on ?x) (lit ?x))
  (:derived (lit ?x) (on ?x))
  (:action switch :parameters (?x) :precondition (not (on ?x)) :effect (on ?x)))"""
    )
    problem = tmp_path / "p.json"
    problem.write_text('{"objects": ["l1"], "init": {"(on l1)": 0.3}, "goal": {"(lit l1)": 1}}')
    code = main(["solve", str(domain), str(problem)])
    err = capsys.readouterr().err
    assert code == EXIT_UNSUPPORTED and "derived predicates" in err and "Traceback" not in err


def test_conditional_effects_and_costs_in_a_json_problem(capsys, tmp_path):
    domain = tmp_path / "domain.pddl"
    domain.write_text(
        """(define (domain paint) (:requirements :conditional-effects :action-costs)
  (:predicates (wet ?x) (red ?x) (dry ?x))
  (:functions (total-cost) - number)
  (:action paint :parameters (?x) :precondition (dry ?x)
     :effect (and (red ?x) (when (wet ?x) (not (red ?x))) (increase (total-cost) 3)))
  (:action dry :parameters (?x) :precondition (wet ?x)
     :effect (and (dry ?x) (not (wet ?x)) (increase (total-cost) 1))))"""
    )
    problem = tmp_path / "p.json"
    problem.write_text(
        '{"objects": ["box"], "init": {"(wet box)": 0.7, "(dry box)": 0.8}, "goal": {"(red box)": 1}}'
    )
    code = main(["solve", str(domain), str(problem), "--json", "--patience", "20"])
    out = json.loads(capsys.readouterr().out)
    assert (
        code == 0
        and out["plan"][-1] == "(paint box)"
        and out["cost"] == 3 * out["plan"].count("(paint box)") + out["plan"].count("(dry box)")
    )
    assert out["belief"]["goal_probability"] > 0.5


def test_bad_json_through_the_command_line_is_exit_31(capsys, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"objects": {}, "init": {"(clear a)": 0.5}, "goal": {}}')
    code = main(["solve", str(BLOCKS / "domain.pddl"), str(bad)])
    err = capsys.readouterr().err
    assert code == EXIT_INPUT_ERROR and f"{bad}:1:26: error: init: '(clear a)': unknown object 'a'" in err


def test_initial_belief_marginals_match_the_file():
    belief, _ = belief_of(BLOCKS, FIGURE_3B)
    data = json.loads(FIGURE_3B.read_text())["init"]
    for atom, p in data.items():
        if atom in belief.task.atom_index:
            assert belief.initial[belief.task.atom_index[atom]] == p
    assert np.isin(belief.initial, list(data.values()) + [0.0]).all()
