"""``probplan ground DOMAIN PROBLEM``: ground a problem and report what came out of it.

Prints the counts of the compiled task (atoms, actions, axioms) and the time per stage;
``--json`` gives the same as one object, ``--list`` the ground atoms, actions and axioms
themselves, which is how one inspects what the grounder made of a domain.  ``--sas FILE``
writes the task in Fast Downward's SAS+ format (probplan.sas), for FD's search or any tool
that reads its translator's output.
"""

from __future__ import annotations

import argparse
import json
import sys

from probplan import api
from probplan.commands.report import check_plan_file, to_stderr
from probplan.errors import InputError
from probplan.ground import GroundingStatistics
from probplan.task import Task
from probplan.timing import StageTimes


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("domain", help="the domain file (.pddl)")
    parser.add_argument("problem", help="the problem file (.pddl, or a probabilistic .json)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--list", action="store_true", help="also print the ground atoms, actions and axioms")
    parser.add_argument(
        "--sas", metavar="FILE", help="also write the task in Fast Downward's SAS+ format to FILE"
    )
    parser.add_argument("--quiet", action="store_true", help="no warnings on stderr")
    parser.add_argument(
        "--keep-irrelevant",
        action="store_true",
        help="skip the backward relevance analysis (keep actions that cannot matter for the goal)",
    )


def run(args: argparse.Namespace) -> int:
    if args.sas:  # before the grounding, which may take a while
        check_plan_file(args.sas, "SAS+ file")
    times = StageTimes()
    statistics = GroundingStatistics()
    task = _load_task(args, times, statistics)
    counts = {
        "atoms": task.num_atoms,
        "basic_atoms": task.num_basic,
        "derived_atoms": task.num_atoms - task.num_basic,
        "actions": len(task.actions),
        "axioms": len(task.axioms),
        "conditional_effects": sum(len(a.conditional) for a in task.actions),
        "reachable_facts": statistics.reachable_facts,
        "actions_before_relevance": statistics.actions_before_relevance,
    }
    if args.sas:
        with times.stage("sas"):
            counts.update(_write_sas(task, args.sas))
    if args.json:
        out = dict(counts, time={k: round(v, 6) for k, v in times.seconds.items()})
        if args.list:
            out["task"] = _listing(task)
        print(json.dumps(out))
        return 0
    for name, value in counts.items():
        print(f"{name}: {value}")
    print("time: " + ", ".join(f"{k} {v:.3f}s" for k, v in times.seconds.items()))
    if args.list:
        listing = _listing(task)
        sys.stdout.write("\n".join(["", "atoms:", *listing["atoms"], "", "actions:", *listing["actions"]]))
        if listing["axioms"]:
            sys.stdout.write("\n\naxioms:\n" + "\n".join(listing["axioms"]))
        sys.stdout.write("\n")
    return 0


def _write_sas(task: Task, path: str) -> dict[str, int]:
    """Write the SAS+ file; the counts of the SAS+ task, for the report."""
    from probplan import sas

    try:
        with open(path, "w") as out:
            encoded = sas.write(task, out)
    except OSError as error:
        raise InputError(f"cannot write the SAS+ file '{path}': {error.strerror or error}") from None
    return {
        "sas_variables": len(encoded.variables),
        "sas_mutex_groups": len(encoded.mutexes),
        "sas_operators": len(encoded.operators),
        "sas_axioms": len(encoded.rules),
    }


def _load_task(args: argparse.Namespace, times: StageTimes, statistics: GroundingStatistics) -> Task:
    return api.load_task(
        args.domain,
        args.problem,
        times=times,
        prune_irrelevant=not args.keep_irrelevant,
        statistics=statistics,
        warn=None if args.quiet else to_stderr(),
    )


def _listing(task: Task) -> dict[str, list[str]]:
    def atoms(ids, negated=False) -> str:
        return " ".join(f"(not {task.atoms[i]})" if negated else task.atoms[i] for i in ids)

    actions = []
    for a in task.actions:
        parts = [f"{a.name} cost {a.cost}", f"  pre: {atoms(a.pre_pos)} {atoms(a.pre_neg, True)}".rstrip()]
        parts.append(f"  eff: {atoms(a.add)} {atoms(a.delete, True)}".rstrip())
        for c in a.conditional:
            parts.append(
                f"  when {atoms(c.condition_pos)} {atoms(c.condition_neg, True)}: "
                f"{atoms(c.add)} {atoms(c.delete, True)}"
            )
        actions.append("\n".join(parts))
    axioms = [
        f"layer {ax.layer}: {task.atoms[ax.head]} <- {atoms(ax.body_pos)} {atoms(ax.body_neg, True)}".rstrip()
        for ax in task.axioms
    ]
    return {"atoms": list(task.atoms), "actions": actions, "axioms": axioms}
