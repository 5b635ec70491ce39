"""``probplan solve --engine fd`` against Fast Downward's own driver, whole process, side by side.

    python benchmarks/fd_engine.py [--sets benchmarks benchmarks-large] [--config lama-first]
        [--time-limit 60] [--with-default] [--domain NAME] [--results FILE] [--reuse]
    python benchmarks/fd_engine.py --root DIR --suite FILE [--with-default] [--results FILE] [--reuse]
    python benchmarks/fd_engine.py --summarize [--results FILE]

For every problem of ../shared/<set>: ``probplan solve --engine fd --fd-config CONFIG`` (our
parse + ground, the SAS+ file, FD's search binary, our lifted validator) and FD's driver
``fast-downward.py`` (its translator, then the same search binary with the same search
string: ``--alias lama-first`` for lama-first), alternately first, each at ``--time-limit``
seconds for the whole process; with ``--with-default`` also probplan's pure-Python default
search.  Per run: solved?, whole-process wall and CPU seconds, and separately our
parse+ground / SAS+ / search stages (from ``--json``) and the driver's translator /
search times (from its log).  Runs go to ``--results`` (JSON lines; ``--reuse`` keeps those
already there), the summary per domain — coverage, the median and worst wall ratio ours /
driver where the driver needs at least 1 s, ground vs translate — to stdout and to the
results file's ``.md`` companion.

With ``--suite FILE`` the problems are the suite's lines instead, ``domain-dir/problem.pddl``
relative to ``--root`` (a checkout of https://github.com/aibasel/downward-benchmarks; lines
starting with ``#`` are comments), the set named after the suite file's stem; the domain file
is the directory's ``domain.pddl``, else the problem's own (``domain-P.pddl``,
``P-domain.pddl`` or ``domain_P.pddl`` for problem ``P.pddl``).  benchmarks/ipc-larger.txt
is such a suite, its header says how it was chosen:

    git clone https://github.com/aibasel/downward-benchmarks /tmp/downward-benchmarks
    python benchmarks/fd_engine.py --root /tmp/downward-benchmarks --suite benchmarks/ipc-larger.txt \
        --with-default --results benchmarks/results/fd-engine-ipc-larger.jsonl

FD's driver comes from the same ``up-fast-downward`` wheel as the search binary (the [fd]
extra), its translator from ``fast-downward-translate``, both in this virtualenv.
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
from dataclasses import asdict, dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from ground import SHARED, byte_compile_probplan, problems, timed  # noqa: E402  (benchmarks/ground.py)

from probplan.engines.fd import find_downward  # noqa: E402
from probplan.engines.fd_configs import CONFIGS  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results" / "fd-engine-runs.jsonl"
SLOW_DRIVER = 1.0  # seconds: the ratio counts where the driver needs at least this
SLOW_TRANSLATOR = 0.5  # seconds: ground / translate counts where the translator needs this
_TRANSLATE_DONE = re.compile(r"^Done! \[([\d.]+)s CPU, ([\d.]+)s wall-clock\]", re.MULTILINE)
_SEARCH_TOTAL = re.compile(r"\] Total time: ([\d.]+)s")


@dataclass
class Run:
    runner: str  # "engine-fd", "fd-driver", "default"
    config: str
    set: str
    domain: str
    problem: str
    solved: bool
    exit_code: int
    wall: float
    cpu: float
    front: float | None = None  # ours: parse + ground; the driver: its translator (wall)
    sas: float | None = None  # ours: encoding and writing the SAS+ file
    search: float | None = None  # FD's own "Total time" of the search binary
    plan_cost: int | None = None


def driver_path() -> Path:
    """fast-downward.py beside the wheel's search binary (…/downward/builds/release/bin)."""
    return find_downward().parents[3] / "fast-downward.py"


def run_engine(config: str, domain: Path, problem: Path, limit: float, engine: str) -> dict:
    command = [sys.executable, "-m", "probplan.cli", "solve", str(domain), str(problem)]
    command += ["--time-limit", str(limit), "--json", "--quiet"]
    if engine == "fd":
        command += ["--engine", "fd", "--fd-config", config]
    try:
        wall, cpu, out = timed(command, timeout=limit + 30)
    except subprocess.TimeoutExpired:
        return {"solved": False, "exit_code": 23, "wall": limit + 30, "cpu": float("nan")}
    report = json.loads(out.stdout) if out.stdout.strip() else {}
    times = report.get("time", {})
    return {
        "solved": out.returncode == 0,
        "exit_code": out.returncode,
        "wall": wall,
        "cpu": cpu,
        "front": (times["parse"] + times["ground"]) if "ground" in times else None,
        "sas": times.get("sas"),
        "search": report.get("total_time"),
        "plan_cost": report.get("cost"),
    }


def run_driver(config: str, domain: Path, problem: Path, limit: float) -> dict:
    search = ["--alias", config] if config == "lama-first" else ["--search", CONFIGS[config]]
    with tempfile.TemporaryDirectory(prefix="fd-driver-") as work:
        command = [sys.executable, str(driver_path()), "--overall-time-limit", f"{int(limit)}s"]
        command += ["--plan-file", str(Path(work, "plan")), *_driver_order(search, domain, problem)]
        try:
            wall, cpu, out = timed(command, timeout=limit + 30, cwd=work)
            log, code = out.stdout, out.returncode
        except subprocess.TimeoutExpired as killed:
            # its limit is CPU time, which a loaded machine stretches past the wall-clock
            # one; the log so far still says whether and how fast the translator finished
            wall, cpu, code = limit + 30, float("nan"), 23
            log = killed.stdout.decode() if isinstance(killed.stdout, bytes) else killed.stdout or ""
    translate = _TRANSLATE_DONE.findall(log)
    search_total = _SEARCH_TOTAL.findall(log)
    return {
        "solved": code == 0,
        "exit_code": code,
        "wall": wall,
        "cpu": cpu,
        "front": float(translate[-1][1]) if translate else None,
        "search": float(search_total[-1]) if search_total else None,
    }


def _driver_order(search: list[str], domain: Path, problem: Path) -> list[str]:
    # an alias goes before the files, search options after them
    if search[0] == "--alias":
        return [*search, str(domain), str(problem)]
    return [str(domain), str(problem), *search]


def suite_problems(root: Path, suite: Path):
    """(set, domain, domain file, problem file) for each ``domain-dir/problem.pddl`` line of
    ``suite``, as ground.problems() yields them for the shared sets."""
    for line in suite.read_text().splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        problem = root / line
        candidates = ["domain.pddl", f"domain-{problem.name}", f"{problem.stem}-domain.pddl"]
        candidates.append(f"domain_{problem.name}")
        domain = next((problem.parent / c for c in candidates if (problem.parent / c).exists()), None)
        if domain is None:
            sys.exit(f"{suite}: no domain file for {line} under {root}")
        yield suite.stem, problem.parent.name, domain, problem


def load(path: Path) -> list[Run]:
    if not path.exists():
        return []
    return [Run(**json.loads(line)) for line in path.read_text().splitlines() if line.strip()]


def measure(args: argparse.Namespace) -> None:
    byte_compile_probplan()
    done = (
        {(r.runner, r.config, r.set, r.domain, r.problem) for r in load(args.results)}
        if args.reuse
        else set()
    )
    if not args.reuse:
        args.results.write_text("")
    runners = ["engine-fd", "fd-driver"] + (["default"] if args.with_default else [])
    chosen = suite_problems(args.root, args.suite) if args.suite else problems(args.sets, args.domain)
    for number, (set_name, domain_name, domain, problem) in enumerate(chosen):
        order = runners if number % 2 == 0 else [runners[1], runners[0], *runners[2:]]
        line = [f"{set_name}/{domain_name}/{problem.name}"]
        for runner in order:
            key = (runner, args.config, set_name, domain_name, problem.name)
            if key in done:
                continue
            if runner == "fd-driver":
                fields = run_driver(args.config, domain, problem, args.time_limit)
            else:
                engine = "fd" if runner == "engine-fd" else "probplan"
                fields = run_engine(args.config, domain, problem, args.time_limit, engine)
            run = Run(runner, args.config, set_name, domain_name, problem.name, **fields)
            with args.results.open("a") as out:
                out.write(json.dumps(asdict(run)) + "\n")
            line.append(f"{runner} {'ok' if run.solved else run.exit_code} {run.wall:.2f}s")
        print("  ".join(line), flush=True)


def _median(values: list[float]) -> str:
    return f"{statistics.median(values):.2f}" if values else "-"


def summarize(path: Path, limit: float) -> str:
    """Coverage counts a run solved within ``limit`` wall seconds: FD's driver limits CPU
    time, which a loaded machine stretches past the wall-clock limit that probplan keeps."""
    runs = load(path)
    for run in runs:
        run.solved = run.solved and run.wall <= limit
    by_key: dict[tuple, dict[str, Run]] = {}
    for run in runs:
        by_key.setdefault((run.config, run.set, run.domain, run.problem), {})[run.runner] = run
    with_default = any(r.runner == "default" for r in runs)
    head = "| set | domain | problems | solved --engine fd | solved FD driver |"
    head += " solved default |" if with_default else ""
    head += " wall ratio median (driver ≥ 1 s: n) | worst | ground / translate median (translator ≥ 0.5 s) |"
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    all_ratios: list[float] = []
    all_fronts: list[float] = []
    groups: dict[tuple[str, str], list[dict[str, Run]]] = {}
    for (_, set_name, domain, _), pair in sorted(by_key.items()):
        groups.setdefault((set_name, domain), []).append(pair)
    for (set_name, domain), pairs in groups.items():
        pairs = [p for p in pairs if "engine-fd" in p and "fd-driver" in p]
        ours = sum(p["engine-fd"].solved for p in pairs)
        theirs = sum(p["fd-driver"].solved for p in pairs)
        ratios = [
            p["engine-fd"].wall / p["fd-driver"].wall
            for p in pairs
            if p["engine-fd"].solved and p["fd-driver"].solved and p["fd-driver"].wall >= SLOW_DRIVER
        ]
        fronts = [
            p["engine-fd"].front / p["fd-driver"].front
            for p in pairs
            if p["engine-fd"].front and p["fd-driver"].front and p["fd-driver"].front >= SLOW_TRANSLATOR
        ]
        all_ratios += ratios
        all_fronts += fronts
        row = f"| {set_name} | {domain} | {len(pairs)} | {ours} | {theirs} |"
        if with_default:
            row += f" {sum(p['default'].solved for p in pairs if 'default' in p)} |"
        worst = f"{max(ratios):.2f}" if ratios else "-"
        row += f" {_median(ratios)} ({len(ratios)}) | {worst} | {_median(fronts)} |"
        lines.append(row)
    total_ours = sum(p["engine-fd"].solved for p in by_key.values() if "engine-fd" in p)
    total_theirs = sum(p["fd-driver"].solved for p in by_key.values() if "fd-driver" in p)
    lines.append("")
    lines.append(
        f"All: {len(by_key)} problems, solved {total_ours} with --engine fd, {total_theirs} with the driver; "
    )
    if all_ratios:
        lines[-1] += (
            f"wall ratio ours / driver where the driver needs ≥ {SLOW_DRIVER:g} s: "
            f"median {_median(all_ratios)}, "
            f"worst {max(all_ratios):.2f} over {len(all_ratios)} problems; "
        )
    lines[-1] += (
        f"parse + ground / FD's translator (translator ≥ {SLOW_TRANSLATOR:g} s): "
        f"median {_median(all_fronts)} over {len(all_fronts)} problems"
    )
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sets", nargs="+", default=["benchmarks", "benchmarks-large"])
    parser.add_argument("--domain")
    parser.add_argument("--suite", type=Path, help="problems listed in this file, under --root")
    parser.add_argument("--root", type=Path, help="a downward-benchmarks checkout, for --suite")
    parser.add_argument("--config", default="lama-first", choices=tuple(CONFIGS))
    parser.add_argument("--time-limit", type=float, default=60.0)
    parser.add_argument("--with-default", action="store_true", help="also probplan's pure-Python default")
    parser.add_argument("--results", type=Path, default=RESULTS)
    parser.add_argument("--reuse", action="store_true")
    parser.add_argument("--summarize", action="store_true")
    args = parser.parse_args()
    if args.suite and not args.root:
        parser.error("--suite needs --root (a downward-benchmarks checkout)")
    if not args.suite and not SHARED.exists():
        sys.exit(f"no {SHARED}: the benchmark sets live in ../shared")
    if not args.summarize:
        measure(args)
    summary = summarize(args.results, args.time_limit)
    args.results.with_suffix(".md").write_text(summary)
    print(summary)


if __name__ == "__main__":
    main()
