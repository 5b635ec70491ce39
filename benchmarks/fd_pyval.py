"""Every plan of ``probplan solve --engine fd`` checked by a second, independent validator.

``--engine fd`` already validates each plan FD returns with probplan's lifted validator
before answering (docs/engines.md); this re-solves every problem of the sets and hands the
plan, with the original domain and problem files, to pddl-pyvalidator's ``pyval`` (a peer,
installed in a separate virtualenv and never a dependency: ``--pyval PATH``).  A problem
pyval cannot read (an unsupported requirement, a parse error of its own) is counted apart,
so "valid" means what it says.  Writes the per-problem verdicts and the counts.

    python benchmarks/fd_pyval.py --pyval /tmp/peers/bin/pyval
    python benchmarks/fd_pyval.py --pyval PYVAL --root DIR --suite FILE [--solved-in RESULTS]
        [--pyval-seconds 300] [--out FILE]

``--root``/``--suite`` take the problems of a suite file under a downward-benchmarks
checkout, as benchmarks/fd_engine.py does; ``--solved-in`` (fd_engine.py's JSON lines)
re-solves only the problems ``--engine fd`` solved there, the others are listed as not
solved without spending the time limit on them again.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fd_engine import load, suite_problems  # noqa: E402  (benchmarks/fd_engine.py)
from ground import SHARED, byte_compile_probplan, problems  # noqa: E402  (benchmarks/ground.py)

PYVAL_SECONDS = 300
RESULTS = Path(__file__).resolve().parent / "results" / "fd-engine-pyval.txt"


def solve(domain: Path, problem: Path, config: str, limit: float) -> tuple[int, list[str] | None]:
    command = [sys.executable, "-m", "probplan.cli", "solve", str(domain), str(problem)]
    command += ["--engine", "fd", "--fd-config", config, "--time-limit", str(limit), "--json", "--quiet"]
    try:
        out = subprocess.run(command, capture_output=True, text=True, timeout=limit + 30)
    except subprocess.TimeoutExpired:
        return 23, None
    report = json.loads(out.stdout) if out.stdout.strip() else {}
    return out.returncode, report.get("plan") if out.returncode == 0 else None


def pyval(executable: str, domain: Path, problem: Path, plan: list[str], seconds: float) -> tuple[str, str]:
    """("valid" | "invalid" | "unread", why): unread when pyval cannot read the files or runs out of time."""
    with tempfile.NamedTemporaryFile("w", suffix=".plan") as file:
        file.write("\n".join(plan) + "\n")
        file.flush()
        try:
            out = subprocess.run(
                [executable, "--json", str(domain), str(problem), file.name],
                capture_output=True,
                text=True,
                timeout=seconds,
            )
        except subprocess.TimeoutExpired:
            return "unread", f"pyval took more than {seconds:g} s"
    try:
        report = json.loads(out.stdout)
    except json.JSONDecodeError:
        last = (out.stderr or out.stdout).strip().splitlines()
        return "unread", last[-1] if last else f"exit {out.returncode}"
    phases = report.get("phases", {})
    for phase in ("syntax", "structure"):
        if phases.get(phase, {}).get("status") != "PASS":
            return "unread", f"{phase}: {phases.get(phase, {}).get('errors')}"[:200]
    if report.get("status") == "VALID":
        return "valid", ""
    unmet = [g["expression"] for g in phases.get("goals", []) if not g.get("satisfied")]
    return "invalid", f"execution {phases.get('execution', {}).get('status')}, unmet goals {unmet[:5]}"[:200]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pyval", required=True, help="pddl-pyvalidator's pyval command")
    parser.add_argument("--sets", nargs="+", default=["benchmarks", "benchmarks-large"])
    parser.add_argument("--domain")
    parser.add_argument("--config", default="lama-first")
    parser.add_argument("--time-limit", type=float, default=60.0)
    parser.add_argument("--out", type=Path, default=RESULTS)
    parser.add_argument("--suite", type=Path, help="problems listed in this file, under --root")
    parser.add_argument("--root", type=Path, help="a downward-benchmarks checkout, for --suite")
    parser.add_argument("--solved-in", type=Path, help="fd_engine.py results: only what engine-fd solved")
    parser.add_argument("--pyval-seconds", type=float, default=PYVAL_SECONDS)
    args = parser.parse_args()
    if args.suite and not args.root:
        parser.error("--suite needs --root (a downward-benchmarks checkout)")
    if not args.suite and not SHARED.exists():
        sys.exit(f"no {SHARED}: the benchmark sets live in ../shared")
    byte_compile_probplan()
    counts: Counter[str] = Counter()
    command = f"python benchmarks/fd_pyval.py --pyval PYVAL --config {args.config}"
    if args.suite:
        command += f" --root DIR --suite {args.suite}"
    lines = [f"# {command} --time-limit {args.time_limit:g} --pyval-seconds {args.pyval_seconds:g}"]
    solved = (
        {(r.set, r.domain, r.problem) for r in load(args.solved_in) if r.runner == "engine-fd" and r.solved}
        if args.solved_in
        else None
    )
    chosen = suite_problems(args.root, args.suite) if args.suite else problems(args.sets, args.domain)
    for set_name, domain_name, domain, problem in chosen:
        plan, verdict, reason = None, "no plan (not solved in --solved-in)", ""
        if solved is None or (set_name, domain_name, problem.name) in solved:
            code, plan = solve(domain, problem, args.config, args.time_limit)
            verdict = f"no plan (exit {code})"
        if plan is not None:
            verdict, reason = pyval(args.pyval, domain, problem, plan, args.pyval_seconds)
        counts[verdict.split(" (")[0]] += 1
        line = f"{set_name}/{domain_name}/{problem.name}: {verdict}" + (f" — {reason}" if reason else "")
        lines.append(line)
        print(line, flush=True)
    total = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
    lines.append(f"; {sum(counts.values())} problems: {total}")
    print(lines[-1])
    args.out.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
