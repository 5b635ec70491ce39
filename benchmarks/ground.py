"""Parse + ground wall time and counts, side by side with Fast Downward's translator.

    python benchmarks/ground.py [--repeat 3] [--sets benchmarks benchmarks-large] [--domain NAME]

For every problem: the whole-process wall time of ``probplan ground --json`` and of
``python -m fast_downward.translate`` (when that peer is installed, in /work/peers or on
the PATH), the median over ``--repeat`` runs taken alternately so machine noise hits both
alike; our ground action count against the translator's operator count (after its
relevance analysis, "Translator operators"), and the ratios.  The summary gives the median
time ratio where the translator needs at least 0.5 s, the worst ratio, and the largest
operator-count ratio.  Beside the wall times, the CPU seconds (user + system) of each child
process: on a shared, loaded machine wall time doubles when another job takes the core,
and which problems need "at least 0.5 s" shifts with it; CPU time does not.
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
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SHARED = ROOT.parent / "shared"
PEER_PYTHONS = [Path("/work/peers/bin/python"), Path(sys.prefix) / "bin" / "python"]


def problems(sets: list[str], only: str | None):
    for name in sets:
        base = SHARED / name
        for domain_dir in sorted(p for p in base.iterdir() if p.is_dir()):
            if only and domain_dir.name != only:
                continue
            for problem in sorted(domain_dir.glob("*.pddl")):
                if "domain" in problem.name:
                    continue
                domain = domain_dir / "domain.pddl"
                if not domain.exists():
                    domain = domain_dir / (problem.name.split("-")[0] + "-domain.pddl")
                yield name, domain_dir.name, domain, problem


def byte_compile_probplan(source: str | None = None) -> None:
    """Byte-compile the probplan package the runs use (``source``/probplan, or the installed
    one), as pip does at install time.

    An editable install has no ``.pyc`` files until a first import writes them, and under
    ``PYTHONDONTWRITEBYTECODE=1`` (set on some machines) never: every run would compile
    ~40 modules again (0.15 s here), while the peers, installed by pip, start from bytecode.
    """
    import compileall

    if source:
        package = Path(source) / "probplan"
    else:
        import probplan

        package = Path(probplan.__file__).parent
    compileall.compile_dir(package, quiet=1)


def find_translator() -> list[str] | None:
    for python in PEER_PYTHONS:
        if python.exists():
            probe = subprocess.run([str(python), "-c", "import fast_downward.translate"], capture_output=True)
            if probe.returncode == 0:
                return [str(python), "-m", "fast_downward.translate"]
    return None


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed(cmd: list[str], timeout: float, cwd: str | None = None):
    """(wall seconds, CPU seconds of the child, completed process)."""
    cpu, start = _children_cpu(), time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=cwd)
    return time.perf_counter() - start, _children_cpu() - cpu, out


def run_probplan(domain: Path, problem: Path, timeout: float) -> tuple[float, float, dict | None]:
    exe = shutil.which("probplan") or str(Path(sys.prefix) / "bin" / "probplan")
    wall, cpu, out = timed([exe, "ground", str(domain), str(problem), "--json"], timeout)
    if out.returncode != 0:
        return wall, cpu, None
    return wall, cpu, json.loads(out.stdout)


def run_translator(cmd: list[str], domain: Path, problem: Path, timeout: float):
    with tempfile.TemporaryDirectory() as tmp:
        wall, cpu, out = timed(
            [*cmd, str(domain), str(problem), "--sas-file", os.path.join(tmp, "out.sas")], timeout, tmp
        )
    ops = re.search(r"Translator operators: (\d+)", out.stdout)
    axioms = re.search(r"Translator axioms: (\d+)", out.stdout)
    if out.returncode != 0 or ops is None:
        return wall, cpu, None
    return wall, cpu, {"operators": int(ops.group(1)), "axioms": int(axioms.group(1)) if axioms else 0}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--sets", nargs="+", default=["benchmarks", "benchmarks-large"])
    parser.add_argument("--domain", help="only this domain folder")
    parser.add_argument("--timeout", type=float, default=120)
    args = parser.parse_args()
    byte_compile_probplan()
    translator = find_translator()
    if translator is None:
        print("fast_downward.translate not installed: reporting probplan alone", file=sys.stderr)

    header = (
        f"{'set':<17}{'domain':<24}{'problem':<28}{'ours s':>8}{'FD s':>8}{'ratio':>7}"
        f"{'actions':>9}{'FD ops':>9}{'ops ratio':>10}{'axioms':>8}"
        f"{'ours cpu':>10}{'FD cpu':>8}{'ratio':>7}"
    )
    print(header)
    slow_ratios, all_ratios, op_ratios, failures = [], [], [], []
    slow_cpu_ratios = []
    for set_name, domain_name, domain, problem in problems(args.sets, args.domain):
        ours_times, fd_times, ours_cpus, fd_cpus = [], [], [], []
        ours = fd = None
        for _ in range(args.repeat):
            t, cpu, ours = run_probplan(domain, problem, args.timeout)
            ours_times.append(t)
            ours_cpus.append(cpu)
            if translator:
                t, cpu, fd = run_translator(translator, domain, problem, args.timeout)
                fd_times.append(t)
                fd_cpus.append(cpu)
        ours_t = statistics.median(ours_times)
        line = f"{set_name:<17}{domain_name:<24}{problem.stem[:27]:<28}{ours_t:>8.3f}"
        if ours is None:
            failures.append(f"{domain_name}/{problem.name}")
            print(line + "   probplan FAILED")
            continue
        if fd is not None:
            fd_t = statistics.median(fd_times)
            ratio = ours_t / fd_t
            op_ratio = ours["actions"] / fd["operators"] if fd["operators"] else float("nan")
            all_ratios.append(ratio)
            op_ratios.append((op_ratio, f"{domain_name}/{problem.stem}"))
            if fd_t >= 0.5:
                slow_ratios.append(ratio)
            line += f"{fd_t:>8.3f}{ratio:>7.2f}{ours['actions']:>9}{fd['operators']:>9}{op_ratio:>10.3f}"
        else:
            line += f"{'-':>8}{'-':>7}{ours['actions']:>9}{'-':>9}{'-':>10}"
        line += f"{ours['axioms']:>8}{statistics.median(ours_cpus):>10.3f}"
        if fd is not None:
            fd_cpu = statistics.median(fd_cpus)
            cpu_ratio = statistics.median(ours_cpus) / fd_cpu
            if fd_cpu >= 0.5:
                slow_cpu_ratios.append(cpu_ratio)
            line += f"{fd_cpu:>8.3f}{cpu_ratio:>7.2f}"
        print(line, flush=True)

    print()
    if failures:
        print(f"probplan failed on {len(failures)}: {', '.join(failures)}")
    if slow_ratios:
        print(
            f"time ratio where FD needs >= 0.5 s: median {statistics.median(slow_ratios):.3f}, "
            f"max {max(slow_ratios):.3f} over {len(slow_ratios)} problems"
        )
    if slow_cpu_ratios:
        print(
            f"CPU time ratio where FD needs >= 0.5 s of CPU: "
            f"median {statistics.median(slow_cpu_ratios):.3f}, "
            f"max {max(slow_cpu_ratios):.3f} over {len(slow_cpu_ratios)} problems"
        )
    if all_ratios:
        print(
            f"time ratio over all {len(all_ratios)} problems: median "
            f"{statistics.median(all_ratios):.3f}, max {max(all_ratios):.3f}"
        )
    if op_ratios:
        worst = max(op_ratios)
        print(
            f"action/operator count ratio: max {worst[0]:.3f} ({worst[1]}), "
            f"problems above 1.1: {sum(r > 1.1 for r, _ in op_ratios)}"
        )
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
