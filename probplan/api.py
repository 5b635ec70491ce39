"""The Python API: parse, ground, validate — the pipeline's stages as plain functions.

    >>> from probplan import api
    >>> domain, problem = api.load("domains/blocksworld/domain.pddl",
    ...                            "domains/blocksworld/stack-3.pddl")
    >>> task = api.ground(domain, problem)
    >>> len(task.actions), task.atoms[0]
    (18, '(clear a)')

Every function raises :class:`probplan.errors.InputError` (or ``UnsupportedFeature``) with
file, line and column for bad input; nothing here prints or exits.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING

from probplan.commands.report import StageTimes
from probplan.ground import GroundingStatistics, ground  # ground is re-exported
from probplan.pddl import syntax as ast
from probplan.pddl.parser import load_domain, load_problem
from probplan.task import Task

if TYPE_CHECKING:  # the validator and plan files load when first used: start-up counts
    from probplan.pddl.plan import PlanStep
    from probplan.validate import Validation

__all__ = ["load", "ground", "load_task", "warn_requirements", "load_plan", "validate", "Task"]


def load(domain_path: str | Path, problem_path: str | Path) -> tuple[ast.Domain, ast.Problem]:
    """Parse a domain and a PDDL problem and check them against each other."""
    domain = load_domain(domain_path)
    return domain, load_problem(problem_path, domain)


def load_task(
    domain_path: str | Path,
    problem_path: str | Path,
    *,
    times: StageTimes | None = None,
    prune_irrelevant: bool = True,
    statistics: GroundingStatistics | None = None,
    warn: Callable[[str], None] | None = None,
) -> Task:
    """Parse and ground in one call, timing the ``parse`` and ``ground`` stages.

    A ``.json`` problem is a probabilistic one (docs/belief.md): it is grounded from its
    possibly-true atoms, with the uncertain ones kept.  ``warn`` receives the domain's
    warnings (requirements used but not declared, unknown flags, implicit types).
    """
    times = times or StageTimes()
    if str(problem_path).lower().endswith(".json"):
        from probplan.jsonproblem import ground_json_problem, load_json_problem

        with times.stage("parse"):
            domain = load_domain(domain_path)
            probabilistic = load_json_problem(problem_path, domain)
        warn_requirements(warn, domain)
        with times.stage("ground"):
            return ground_json_problem(domain, probabilistic, prune_irrelevant=prune_irrelevant).task
    with times.stage("parse"):
        domain, problem = load(domain_path, problem_path)
    warn_requirements(warn, domain, problem)
    with times.stage("ground"):
        return ground(domain, problem, prune_irrelevant=prune_irrelevant, statistics=statistics)


def warn_requirements(
    warn: Callable[[str], None] | None, domain: ast.Domain, problem: ast.Problem | None = None
) -> None:
    """Pass the domain's warnings to ``warn``; they are worked out only if someone listens."""
    from probplan.pddl.check import requirement_warnings

    for warning in requirement_warnings(domain, problem) if warn else ():
        warn(str(warning))


def load_plan(path: str | Path) -> tuple[PlanStep, ...]:
    """Read a plan file: one ``(action arg ...)`` per line, ``;`` comments."""
    from probplan.pddl.parser import read_source
    from probplan.pddl.plan import parse_plan

    return parse_plan(read_source(path), str(path))


def validate(domain: ast.Domain, problem: ast.Problem, plan: Iterable) -> Validation:
    """Check a plan (steps with ``name`` and ``args``, or plan lines as strings)."""
    from probplan.pddl.plan import parse_plan
    from probplan.validate import validate as _validate

    steps = [parse_plan(step, "<plan>")[0] if isinstance(step, str) else step for step in plan]
    return _validate(domain, problem, steps)
