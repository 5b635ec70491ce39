"""Discrete search side by side with pyperplan and Fast Downward: coverage, time, expansions.

    python benchmarks/search.py [--sets benchmarks] [--domain NAME] [--limit 60]
                                [--configs NAME ...] [--results FILE] [--reuse]
    python benchmarks/search.py --ratios [--repeat 3] [--results FILE]
    python benchmarks/search.py --throughput [--repeat 3]
    python benchmarks/search.py --check-plans [--results FILE]
    python benchmarks/search.py --generators [--repeat 3]

Default mode: every problem of the sets, with every configuration (ours, and the peers'
when installed: pyperplan in /work/peers or ``--peers DIR``, Fast Downward's driver shipped by
up_fast_downward), one process per run with ``--limit`` seconds and ``--memory`` MB.
Every plan found is validated by ``probplan validate`` at once, and by pddl-pyvalidator
(``pyval``) in a separate pass, ``--check-plans``: pyval is pure Python and needs minutes
on some ADL plans, so it runs apart (even alongside) and writes its verdicts into the
results file.  Prints one line per problem (solved?, wall time, expansions, plan length per
configuration), coverage per domain, and the "Done when" figures.  Results go to
``--results`` (JSON, one record per run); ``--reuse`` keeps the records already there
(the peers do not change between runs of ours) and runs only what is missing.

``--ratios``: on the problems where pyperplan needed 1-30 s in the results file, runs ours
and pyperplan's same algorithm and heuristic alternately ``--repeat`` times and prints the
median whole-process wall-time ratios.

``--generators``: blind breadth-first search in this process, finding the applicable
actions with the compiled decision tree, the same tree walked as data, or a test of every
action: expansions per CPU second (up to 300,000 expansions per run).

``--throughput``: blind breadth-first search on the blocks and gripper problems of the sets
(ours, FD's ``astar(blind())`` and pyperplan's ``bfs``): expansions per second of search
time, medians of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ground import byte_compile_probplan, problems  # noqa: E402  (benchmarks/ground.py)


def use_peers(folder: Path) -> None:
    """Take pyperplan, pyval and FD's driver from the virtualenv ``folder`` (``--peers``)."""
    global PEERS, PYPERPLAN, PYVAL, FD_DRIVER
    PEERS = folder
    PYPERPLAN = PEERS / "bin" / "pyperplan"
    PYVAL = PEERS / "bin" / "pyval"
    FD_DRIVER = PEERS / "lib/python3.11/site-packages/up_fast_downward/downward/fast-downward.py"


use_peers(Path("/work/peers"))
PROBPLAN = shutil.which("probplan") or str(Path(sys.prefix) / "bin" / "probplan")
# --probplan-src DIR runs the probplan package found in DIR (a snapshot of the tree), so that
# editing the working tree does not change a long benchmark half-way
PROBPLAN_SRC: str | None = None
PYVAL_SECONDS = 300  # pyval is pure Python: minutes on some ADL plans (assembly)


def _probplan_command() -> list[str]:
    return [PROBPLAN] if PROBPLAN_SRC is None else [sys.executable, "-m", "probplan.cli"]


# name → (planner, arguments)
CONFIGS: dict[str, tuple[str, list[str]]] = {
    "gbfs-hff": ("probplan", ["--search", "gbfs", "--heuristic", "hff"]),
    "gbfs-hff-nopref": ("probplan", ["--search", "gbfs", "--heuristic", "hff", "--no-preferred"]),
    "lazy-gbfs-hff": ("probplan", ["--search", "lazy-gbfs", "--heuristic", "hff"]),
    "bfs": ("probplan", ["--search", "bfs"]),
    "astar-blind": ("probplan", ["--search", "astar", "--heuristic", "blind"]),
    "astar-lmcut": ("probplan", ["--search", "astar", "--heuristic", "lmcut"]),
    "pyperplan-bfs": ("pyperplan", ["-s", "bfs"]),
    "pyperplan-gbf-hff": ("pyperplan", ["-s", "gbf", "-H", "hff"]),
    "fd-astar-blind": ("fd", ["astar(blind())"]),
    "fd-eager-ff": ("fd", ["eager_greedy([ff()])"]),
}
DEFAULT_CONFIGS = [
    "gbfs-hff",
    "gbfs-hff-nopref",
    "bfs",
    "pyperplan-bfs",
    "pyperplan-gbf-hff",
    "fd-astar-blind",
    "fd-eager-ff",
]
# ours → the peer run with the same algorithm and heuristic
SAME_ALGORITHM = {
    "gbfs-hff-nopref": "pyperplan-gbf-hff",
    "gbfs-hff": "pyperplan-gbf-hff",
    "bfs": "pyperplan-bfs",
}


@dataclass
class Run:
    config: str
    set: str
    domain: str
    problem: str
    status: str  # solved / unsolvable / unsolved / timeout / out-of-memory / error
    wall: float
    expanded: int | None = None
    search_time: float | None = None
    length: int | None = None
    cost: int | None = None
    valid_pyval: bool | None = None
    valid_ours: bool | None = None
    plan: list[str] | None = None


def _limit_memory(megabytes: int):
    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (megabytes << 20, megabytes << 20))

    return apply


def _plan_lines(text: str) -> list[str]:
    return [line.strip() for line in text.splitlines() if line.strip().startswith("(")]


def run_config(
    config: str, domain: Path, problem: Path, limit: float, memory: int
) -> tuple[str, float, int | None, float | None, list[str] | None]:
    """One run in a scratch folder: (status, wall seconds, expanded, search seconds, plan)."""
    planner, extra = CONFIGS[config]
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        # pyperplan writes its plan next to the problem: give it copies
        local_domain, local_problem = work / "domain.pddl", work / problem.name
        shutil.copy(domain, local_domain)
        shutil.copy(problem, local_problem)
        if planner == "probplan":
            cmd = [
                *_probplan_command(),
                "solve",
                str(local_domain),
                str(local_problem),
                *extra,
                "--json",
                "--quiet",
                "--time-limit",
                str(limit),
                "--memory-limit",
                str(memory),
            ]
        elif planner == "pyperplan":
            cmd = [str(PYPERPLAN), *extra, str(local_domain), str(local_problem)]
        else:
            cmd = [
                str(PEERS / "bin" / "python"),
                str(FD_DRIVER),
                "--overall-time-limit",
                f"{int(limit)}s",
                "--overall-memory-limit",
                f"{memory}M",
                str(local_domain),
                str(local_problem),
                "--search",
                extra[0],
            ]
        start = time.perf_counter()
        try:
            out = subprocess.run(
                cmd,
                env=_environment(planner),
                capture_output=True,
                text=True,
                cwd=work,
                timeout=limit + 5,
                preexec_fn=None if planner == "fd" else _limit_memory(memory),
            )
        except subprocess.TimeoutExpired:
            return "timeout", time.perf_counter() - start, None, None, None
        wall = time.perf_counter() - start
        if planner == "probplan":
            try:
                record = json.loads(out.stdout)
            except json.JSONDecodeError:
                return "error", wall, None, None, None
            return (
                record["status"],
                wall,
                record.get("expanded"),
                record.get("time", {}).get("search"),
                record.get("plan"),
            )
        log = out.stdout + out.stderr
        if planner == "pyperplan":
            solution = local_problem.with_name(local_problem.name + ".soln")
            expanded = re.findall(r"(\d+) Nodes expanded", log)
            search_time = re.findall(r"Search time: ([\d.]+)", log)
            plan = _plan_lines(solution.read_text()) if solution.exists() else None
            status = (
                "solved"
                if plan is not None
                else (
                    "out-of-memory"
                    if "MemoryError" in log
                    else "unsolvable"
                    if "No solution could be found" in log
                    else "unsolved"
                )
            )
        else:
            expanded = re.findall(r"Expanded (\d+) state\(s\)", log)
            search_time = re.findall(r"Search time: ([\d.]+)s", log)
            plan_file = work / "sas_plan"
            plan = _plan_lines(plan_file.read_text()) if plan_file.exists() else None
            status = {0: "solved", 11: "unsolvable", 12: "unsolved", 22: "out-of-memory", 23: "timeout"}.get(
                out.returncode, "error"
            )
            if plan is None and status == "solved":
                status = "error"
        return (
            status,
            wall,
            int(expanded[-1]) if expanded else None,
            float(search_time[-1]) if search_time else None,
            plan,
        )


def _environment(planner: str) -> dict[str, str]:
    env = dict(os.environ)
    if planner == "probplan" and PROBPLAN_SRC is not None:
        env["PYTHONPATH"] = PROBPLAN_SRC
    return env


def validate_ours(domain: Path, problem: Path, plan: list[str]) -> bool:
    with tempfile.TemporaryDirectory() as tmp:
        plan_file = Path(tmp) / "plan"
        plan_file.write_text("\n".join(plan) + "\n")
        command = [PROBPLAN, "validate", str(domain), str(problem), str(plan_file)]
        return subprocess.run(command, capture_output=True, text=True).returncode == 0


def validate_pyval(domain: Path, problem: Path, plan: list[str]) -> bool | None:
    """pyval's verdict; None when it needs more than PYVAL_SECONDS or cannot parse the input."""
    with tempfile.TemporaryDirectory() as tmp:
        plan_file = Path(tmp) / "plan"
        plan_file.write_text("\n".join(plan) + "\n")
        command = [str(PYVAL), "--json", str(domain), str(problem), str(plan_file)]
        try:
            out = subprocess.run(command, capture_output=True, text=True, timeout=PYVAL_SECONDS)
        except subprocess.TimeoutExpired:
            return None
    try:
        status = json.loads(out.stdout).get("status")
    except json.JSONDecodeError:
        return False
    if status == "SYNTAX_ERROR":
        # pyval cannot read the domain (logistics00 declares (in ?obj ?obj), with a repeated
        # parameter name): no verdict on the plan
        return None
    return status == "VALID"


def check_plans_mode(args: argparse.Namespace) -> int:
    """Give every stored plan pyval's verdict (the slow half of validation, run apart).

    Verdicts go to a companion file (``--results`` + ``.pyval``), so a coverage run may
    keep appending to the results file meanwhile."""
    if not PYVAL.exists():
        print("pyval is not installed", file=sys.stderr)
        return 1
    for run in load_results(args.results):
        if run.plan is None or run.valid_pyval is not None:
            continue
        valid = validate_pyval(*_paths(run), run.plan)
        print(f"{run.config:<20}{run.domain:<24}{run.problem:<24}pyval {valid}", flush=True)
        if valid is not None:
            with _verdicts_file(args.results).open("a") as out:
                out.write(json.dumps({"key": _key(run), "plan": run.plan, "valid": valid}) + "\n")
    return 0


def available(config: str) -> bool:
    planner = CONFIGS[config][0]
    if planner == "pyperplan":
        return PYPERPLAN.exists()
    if planner == "fd":
        return FD_DRIVER.exists()
    return True


def load_results(path: Path) -> list[Run]:
    """The runs in ``path``, with the pyval verdicts of its ``.pyval`` companion merged in."""
    if not path.exists():
        return []
    runs = [Run(**json.loads(line)) for line in path.read_text().splitlines() if line.strip()]
    verdicts = _verdicts_file(path)
    if verdicts.exists():
        found = {}
        for line in verdicts.read_text().splitlines():
            record = json.loads(line)
            found[record["key"], tuple(record["plan"])] = record["valid"]
        for run in runs:
            if run.plan is not None and run.valid_pyval is None:
                run.valid_pyval = found.get((_key(run), tuple(run.plan)))
    return runs


def _verdicts_file(path: Path) -> Path:
    return path.with_name(path.name + ".pyval")


def _key(run: Run) -> str:
    return f"{run.config}/{run.set}/{run.domain}/{run.problem}"


def coverage_mode(args: argparse.Namespace) -> int:
    configs = [c for c in args.configs if available(c)]
    for missing in set(args.configs) - set(configs):
        print(f"{missing}: peer not installed, skipped", file=sys.stderr)
    results = load_results(args.results) if args.reuse else []
    done = {(r.config, r.set, r.domain, r.problem) for r in results}
    if not args.reuse:
        args.results.write_text("")
    print(f"{'domain':<24}{'problem':<22}" + "".join(f"{c[:18]:>19}" for c in configs))
    for set_name, domain_name, domain, problem in problems(args.sets, args.domain):
        cells = []
        for config in configs:
            key = (config, set_name, domain_name, problem.stem)
            if key in done:
                run = next(r for r in results if (r.config, r.set, r.domain, r.problem) == key)
            else:
                status, wall, expanded, search_time, plan = run_config(
                    config, domain, problem, args.limit, args.memory
                )
                run = Run(
                    config, set_name, domain_name, problem.stem, status, round(wall, 3), expanded, search_time
                )
                if plan is not None:
                    run.length = len(plan)
                    run.plan = plan
                    run.valid_ours = validate_ours(domain, problem, plan)
                results.append(run)
                with args.results.open("a") as out:
                    out.write(json.dumps(asdict(run)) + "\n")
            mark = "+" if run.status == "solved" else "-"
            if run.status == "solved" and (run.valid_pyval is False or run.valid_ours is False):
                mark = "!"  # an invalid plan
            cells.append(f"{mark} {run.wall:6.2f}s {run.length or '':>4}")
        print(f"{domain_name:<24}{problem.stem[:21]:<22}" + "".join(f"{c:>19}" for c in cells), flush=True)
    summarize(results, configs, args.sets)
    return 0


def summarize(results: list[Run], configs: list[str], sets: list[str]) -> None:
    results = [r for r in results if r.set in sets and r.config in configs]
    domains = sorted({r.domain for r in results})

    def solved(run: Run) -> bool:
        return run.status == "solved" and run.valid_pyval is not False and run.valid_ours is not False

    print(
        f"\ncoverage (solved with a valid plan), per domain\n{'domain':<24}"
        + "".join(f"{c[:18]:>19}" for c in configs)
    )
    totals = dict.fromkeys(configs, 0)
    for domain in domains:
        row = f"{domain:<24}"
        for config in configs:
            runs = [r for r in results if r.domain == domain and r.config == config]
            count = sum(map(solved, runs))
            totals[config] += count
            row += f"{f'{count}/{len(runs)}':>19}"
        print(row)
    print(f"{'total':<24}" + "".join(f"{totals[c]:>19}" for c in configs))

    unchecked = [r for r in results if r.status == "solved" and r.valid_pyval is None]
    if unchecked:
        per_domain: dict[str, int] = {}
        for run in unchecked:
            per_domain[run.domain] = per_domain.get(run.domain, 0) + 1
        print(
            f"\nplans pyval did not check (not installed, over {PYVAL_SECONDS} s, or input it cannot "
            f"parse): {len(unchecked)}; " + ", ".join(f"{d} {n}" for d, n in sorted(per_domain.items()))
        )
    invalid = [r for r in results if r.status == "solved" and not solved(r)]
    print(
        f"\ninvalid plans: {len(invalid)}"
        + "".join(
            f"\n  {r.config} {r.domain}/{r.problem} pyval={r.valid_pyval} ours={r.valid_ours}"
            for r in invalid
        )
    )
    ours = [c for c in configs if CONFIGS[c][0] == "probplan"]
    pyperplan = [c for c in configs if CONFIGS[c][0] == "pyperplan"]
    if ours and pyperplan:

        def best(group: list[str], domain: str) -> int:
            return max(sum(solved(r) for r in results if r.domain == domain and r.config == c) for c in group)

        behind = [
            f"{domain} ({best(ours, domain)} < {best(pyperplan, domain)})"
            for domain in domains
            if best(ours, domain) < best(pyperplan, domain)
        ]
        print(
            f"domains where our best configuration solves fewer than pyperplan's best: "
            f"{', '.join(behind) if behind else 'none'}"
        )
    if "fd-eager-ff" in configs and ours:
        fd = totals["fd-eager-ff"]
        for config in ours:
            print(
                f"{config}: {totals[config]} solved = {totals[config] / max(fd, 1):.1%} of fd-eager-ff's {fd}"
            )
    for config, peer in SAME_ALGORITHM.items():
        if config not in configs or peer not in configs:
            continue
        ratios = []
        for r in results:
            if r.config == peer and solved(r) and 1 <= r.wall <= 30:
                mine = next(
                    (
                        m
                        for m in results
                        if m.config == config and (m.set, m.domain, m.problem) == (r.set, r.domain, r.problem)
                    ),
                    None,
                )
                if mine is not None:
                    # unsolved by us: the full limit is the honest lower bound on our time
                    ratios.append(mine.wall / r.wall)
        if ratios:
            print(
                f"{config} / {peer} wall time where {peer} needs 1-30 s (single runs): median "
                f"{statistics.median(ratios):.3f} over {len(ratios)} problems"
            )


def ratios_mode(args: argparse.Namespace) -> int:
    results = load_results(args.results)
    for config, peer in SAME_ALGORITHM.items():
        picks = [
            r
            for r in results
            if r.config == peer and r.status == "solved" and 1 <= r.wall <= 30 and r.set in args.sets
        ]
        if not picks:
            continue
        print(f"\n{config} vs {peer}: {len(picks)} problems where {peer} needs 1-30 s")
        ratios = []
        for r in picks:
            domain, problem = _paths(r)
            ours_t, theirs_t = [], []
            for _ in range(args.repeat):  # alternately, so that noise hits both alike
                status, wall, *_ = run_config(config, domain, problem, args.limit, args.memory)
                ours_t.append(wall if status == "solved" else args.limit)
                theirs_t.append(run_config(peer, domain, problem, args.limit, args.memory)[1])
            ratio = statistics.median(ours_t) / statistics.median(theirs_t)
            ratios.append(ratio)
            print(
                f"  {r.domain:<24}{r.problem:<24} ours {statistics.median(ours_t):7.3f}s  "
                f"{peer} {statistics.median(theirs_t):7.3f}s  ratio {ratio:.3f}",
                flush=True,
            )
        print(f"  median ratio {statistics.median(ratios):.3f}")
    return 0


def _paths(run: Run) -> tuple[Path, Path]:
    for _, _, domain, problem in problems([run.set], run.domain):
        if problem.stem == run.problem:
            return domain, problem
    raise FileNotFoundError(run.problem)


def throughput_mode(args: argparse.Namespace) -> int:
    configs = [c for c in ("bfs", "fd-astar-blind", "pyperplan-bfs") if available(c)]
    print(f"{'domain':<10}{'problem':<18}" + "".join(f"{c + ' exp/s':>24}" for c in configs))
    for _, domain_name, domain, problem in problems(args.sets, None):
        if domain_name not in ("blocks", "gripper"):
            continue
        cells = []
        for config in configs:
            rates = []
            for _ in range(args.repeat):
                status, wall, expanded, search_time, _ = run_config(
                    config, domain, problem, args.limit, args.memory
                )
                if status == "solved" and expanded and search_time:
                    rates.append(expanded / search_time)
            cells.append(f"{statistics.median(rates):>24,.0f}" if rates else f"{'-':>24}")
        print(f"{domain_name:<10}{problem.stem:<18}" + "".join(cells), flush=True)
    return 0


def generators_mode(args: argparse.Namespace) -> int:
    """Blind BFS in this process with three ways of finding the applicable actions."""
    from probplan import api
    from probplan.outcome import Limits
    from probplan.search.bfs import breadth_first_search
    from probplan.search.monitor import Monitor
    from probplan.search.successors import (
        SuccessorGenerator,
        _data_walk,
        action_literals,
        build_tree,
    )

    print(
        f"{'domain':<10}{'problem':<18}{'compiled tree':>16}{'tree as data':>16}{'every action':>16}"
        "   (expansions per CPU second, median of --repeat)"
    )
    for _, domain_name, domain, problem in problems(args.sets, None):
        if domain_name not in ("blocks", "gripper"):
            continue
        task = api.load_task(domain, problem)
        pres = action_literals(task)
        bits = task.bits
        tests = list(enumerate(zip(bits.pre_pos, bits.pre_neg)))

        def test_all(state, tests=tests):
            return [i for i, (pos, neg) in tests if state & pos == pos and not state & neg]

        variants = {
            "compiled": None,
            "data": _data_walk(build_tree(pres)),
            "every": test_all,
        }
        cells = []
        for applicable in variants.values():
            rates = []
            for _ in range(args.repeat):
                model = SuccessorGenerator(task)
                if applicable is not None:
                    model.applicable = applicable
                start = time.process_time()
                result = breadth_first_search(model, Monitor(Limits(max_expansions=300_000), None))
                rates.append(result.expanded / (time.process_time() - start))
            cells.append(f"{statistics.median(rates):>16,.0f}")
        print(f"{domain_name:<10}{problem.stem:<18}" + "".join(cells), flush=True)
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sets", nargs="+", default=["benchmarks"])
    parser.add_argument("--domain", help="only this domain folder")
    parser.add_argument("--limit", type=float, default=60, help="seconds per run")
    parser.add_argument("--memory", type=int, default=3000, help="MB per run")
    parser.add_argument("--configs", nargs="+", default=DEFAULT_CONFIGS, choices=list(CONFIGS))
    parser.add_argument("--results", type=Path, default=Path(tempfile.gettempdir()) / "probplan-search.jsonl")
    parser.add_argument("--reuse", action="store_true", help="keep the runs already in --results")
    parser.add_argument("--ratios", action="store_true")
    parser.add_argument("--throughput", action="store_true")
    parser.add_argument("--generators", action="store_true")
    parser.add_argument("--check-plans", action="store_true", help="pyval on the stored plans")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--probplan-src", help="run the probplan package in this folder")
    parser.add_argument("--peers", type=Path, default=PEERS, help="the peers' virtualenv (/work/peers)")
    args = parser.parse_args()
    use_peers(args.peers)
    global PROBPLAN_SRC
    PROBPLAN_SRC = args.probplan_src
    os.environ.setdefault("PYTHONHASHSEED", "0")
    byte_compile_probplan(PROBPLAN_SRC)
    if args.check_plans:
        return check_plans_mode(args)
    if args.generators:
        return generators_mode(args)
    if args.throughput:
        return throughput_mode(args)
    if args.ratios:
        return ratios_mode(args)
    return coverage_mode(args)


if __name__ == "__main__":
    sys.exit(main())
