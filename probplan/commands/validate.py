"""``probplan validate DOMAIN PROBLEM PLAN``: exit 0 for a valid plan, 1 with the reason.

The check runs on the lifted semantics (probplan/validate.py), independent of grounding.
"""

from __future__ import annotations

import argparse
import json

from probplan import api
from probplan.commands.report import location_json
from probplan.errors import EXIT_INVALID_PLAN


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("domain", help="the domain file (.pddl)")
    parser.add_argument("problem", help="the problem file (.pddl)")
    parser.add_argument("plan", help="the plan file: one (action arg ...) per line, ; comments")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    domain, problem = api.load(args.domain, args.problem)
    plan = api.load_plan(args.plan)
    result = api.validate(domain, problem, plan)
    where = result.location
    if args.json:
        print(
            json.dumps(
                {
                    "valid": result.valid,
                    "cost": result.cost,
                    "steps": result.steps,
                    "reason": result.reason,
                    "failed_step": result.failed_step,
                    "location": location_json(where),
                    "unmet_goals": list(result.unmet_goals),
                }
            )
        )
    elif result.valid:
        print(f"plan valid: {result.steps} steps, cost {result.cost}")
    else:
        print(f"{where}: plan invalid: {result.reason}" if where else f"plan invalid: {result.reason}")
    return 0 if result.valid else EXIT_INVALID_PLAN
