"""Fast Downward's search on a compiled Task: ``plan(task, config, limits=...)``.

probplan grounds faster than FD's translator, and FD's C++ search is far faster than
probplan's pure-Python one, so the pair plans fastest: the Task is written as SAS+
(probplan.sas) into a temporary directory, FD's search component (the ``downward`` binary,
not its driver) reads it, and its plan is mapped back to the Task's action indices and
checked on the Task's reference semantics before it is returned.

The binary is looked up in this order: an explicit path, the ``up-fast-downward`` wheel
(``pip install 'probplan[fd]'``), ``downward`` on PATH.  Limits are passed on as FD's
driver passes them: CPU seconds (RLIMIT_CPU; FD exits 23 at the soft limit) and address
space (RLIMIT_AS; FD exits 22), with a wall-clock watchdog besides, since CPU time is not
wall time.  FD's exit codes are probplan's (docs/cli.md), so they map one to one.
"""

from __future__ import annotations

import ctypes
import errno
import importlib.util
import math
import os
import re
import resource
import shutil
import signal
import subprocess
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path

from probplan import sas
from probplan.engines.fd_configs import CONFIGS, DEFAULT_CONFIG, EXTRA
from probplan.errors import InputError, UnsupportedFeature
from probplan.outcome import Limits, SearchResult, Status
from probplan.task import Task
from probplan.timing import StageTimes

__all__ = ["CONFIGS", "DEFAULT_CONFIG", "EXTRA", "find_downward", "plan", "search_string"]

_WHEEL_BINARY = ("downward", "builds", "release", "bin", "downward")
_PR_SET_PDEATHSIG = 1  # linux/prctl.h
_WATCHDOG_GRACE = 2.0  # wall seconds past the CPU limit before the process is killed
_STATS = {
    "expanded": re.compile(r"\] Expanded (\d+) state"),
    "generated": re.compile(r"\] Generated (\d+) state"),
    "evaluated": re.compile(r"\] Evaluated (\d+) state"),
    "search_time": re.compile(r"\] Search time: ([\d.]+)s"),
    "total_time": re.compile(r"\] Total time: ([\d.]+)s"),
    "peak_memory_kb": re.compile(r"^Peak memory: (\d+) KB"),
}
_EXIT_STATUS = {
    11: Status.UNSOLVABLE,
    12: Status.UNSOLVED,
    22: Status.OUT_OF_MEMORY,
    23: Status.TIMEOUT,
    24: Status.TIMEOUT,  # out of memory and time
}


def not_installed_message() -> str:
    return (
        "Fast Downward's search is not installed: pip install 'probplan[" + EXTRA + "]' "
        "(the up-fast-downward wheel), put its 'downward' binary on PATH, or pass --fd-path"
    )


def find_downward(path: str | os.PathLike | None = None) -> Path:
    """The ``downward`` search binary: ``path``, the wheel's, or PATH's (exit 34 if none)."""
    if path is not None:
        candidate = Path(path)
        if candidate.is_dir():
            candidate = candidate / "downward"
        if not (candidate.is_file() and os.access(candidate, os.X_OK)):
            raise InputError(f"--fd-path '{path}': no executable Fast Downward search binary there")
        return candidate
    spec = importlib.util.find_spec("up_fast_downward")  # no import: its package pulls in more
    for root in (spec.submodule_search_locations or []) if spec else []:
        candidate = Path(root).joinpath(*_WHEEL_BINARY)
        if candidate.is_file() and os.access(candidate, os.X_OK):
            return candidate
    found = shutil.which("downward")
    if found:
        return Path(found)
    raise UnsupportedFeature(not_installed_message())


def search_string(config: str | None = None, search: str | None = None) -> str:
    """The FD search string of a named configuration, or the raw one given."""
    if search is not None:
        return search
    name = config or DEFAULT_CONFIG
    if name not in CONFIGS:
        known = ", ".join(CONFIGS)
        raise InputError(f"unknown Fast Downward configuration {name!r}; expected one of {known}")
    return CONFIGS[name]


def plan(
    task: Task,
    config: str = DEFAULT_CONFIG,
    *,
    search: str | None = None,
    limits: Limits | None = None,
    memory_limit_mb: int | None = None,
    downward: str | os.PathLike | None = None,
    log: Callable[[str], None] | None = None,
    times: StageTimes | None = None,
    check: bool = True,
) -> SearchResult:
    """Plan for ``task`` with Fast Downward's search; the plan as indices into ``task.actions``.

    ``config`` names one of :data:`CONFIGS`; ``search`` is a raw FD search string instead.
    ``limits.deadline`` (time.monotonic clock) bounds the search's CPU and wall time;
    ``memory_limit_mb`` its address space.  ``log`` receives FD's output line by line (its
    statistics).  ``times`` gets the stages ``sas`` (encoding and writing) and ``search``.
    The status is one of probplan's (solved, unsolvable, unsolved, timeout, out-of-memory);
    an unknown config or a search string FD rejects is an InputError, a feature FD's
    search does not support for this task (LM-cut with conditional effects) an
    UnsupportedFeature, FD's binary missing an UnsupportedFeature naming the extra.
    """
    binary = find_downward(downward)
    query = search_string(None if search is not None else config, search)
    times = times or StageTimes()
    limits = limits or Limits()
    if limits.expired():
        return SearchResult(Status.TIMEOUT)
    with tempfile.TemporaryDirectory(prefix="probplan-fd-") as workdir:
        sas_path = Path(workdir, "output.sas")
        plan_path = Path(workdir, "sas_plan")
        with times.stage("sas"), open(sas_path, "w") as out:
            encoded = sas.write(task, out)
        with times.stage("search"):
            code, stats, tail = _run(binary, query, sas_path, plan_path, limits, memory_limit_mb, log)
        plan_text = _read_plan(plan_path)
    stats["fd_exit_code"] = code
    expanded, generated = int(stats.pop("expanded", 0)), int(stats.pop("generated", 0))
    statistics = {"engine": "fd", "fd_search": query, "sas_operators": len(encoded.operators), **stats}
    if plan_text is not None and code in (0, 1, 2, 3):
        steps = _map_plan(task, encoded, plan_text, check)
        return SearchResult(Status.SOLVED, steps, _cost(task, steps), expanded, generated, statistics)
    if code in _EXIT_STATUS:
        return SearchResult(_EXIT_STATUS[code], None, None, expanded, generated, statistics)
    if code == 34:
        raise UnsupportedFeature(f"Fast Downward's search does not support this task with {query}: {tail}")
    if code == 33 and search is not None:
        raise InputError(f"Fast Downward rejected --fd-search {search!r}: {tail}")
    raise RuntimeError(f"Fast Downward's search failed (exit {code}) on probplan's SAS+ task: {tail}")


def _run(
    binary: Path,
    query: str,
    sas_path: Path,
    plan_path: Path,
    limits: Limits,
    memory_limit_mb: int | None,
    log: Callable[[str], None] | None,
) -> tuple[int, dict[str, float], str]:
    """Run the search; its exit code (timeouts from the watchdog as 23), statistics, last lines."""
    remaining = None if limits.deadline is None else max(limits.deadline - time.monotonic(), 0.001)

    def set_limits() -> None:  # in the child, before exec: FD's driver does the same
        _die_with_parent()
        if remaining is not None:
            cpu = max(1, math.ceil(remaining))
            _, hard = resource.getrlimit(resource.RLIMIT_CPU)
            top = cpu + 1 if hard == resource.RLIM_INFINITY else min(cpu + 1, hard)
            resource.setrlimit(resource.RLIMIT_CPU, (min(cpu, top), top))
        if memory_limit_mb is not None:
            _, hard = resource.getrlimit(resource.RLIMIT_AS)
            limit = memory_limit_mb << 20
            if hard != resource.RLIM_INFINITY:
                limit = min(limit, hard)
            resource.setrlimit(resource.RLIMIT_AS, (limit, hard))

    command = [str(binary), "--search", query, "--internal-plan-file", str(plan_path)]
    stats: dict[str, float] = {}
    tail: list[str] = []
    with open(sas_path, "rb") as stdin:
        try:
            process = subprocess.Popen(
                command,
                stdin=stdin,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                cwd=sas_path.parent,
                text=True,
                errors="replace",
                preexec_fn=set_limits,
            )
        except OSError as error:  # no room to start it under --memory-limit, or not runnable
            if error.errno == errno.ENOMEM:
                return 22, stats, "no memory to start the search"
            raise UnsupportedFeature(f"cannot run Fast Downward's search {binary}: {error}") from None
    killed = threading.Event()

    def kill() -> None:
        killed.set()
        process.kill()

    watchdog = threading.Timer(remaining + _WATCHDOG_GRACE, kill) if remaining is not None else None
    try:
        if watchdog:
            watchdog.start()
        assert process.stdout is not None
        for line in process.stdout:
            line = line.rstrip("\n")
            if log:
                log(line)
            if line.strip() and not line.startswith("Peak memory"):  # FD's reason comes last
                tail = (tail + [line.strip()])[-3:]
            for key, pattern in _STATS.items():
                match = pattern.search(line)
                if match:
                    text = match.group(1)
                    stats[key] = float(text) if "." in text else int(text)
        code = process.wait()
    finally:
        if watchdog:
            watchdog.cancel()
        if process.poll() is None:
            process.kill()
            process.wait()
    if killed.is_set() or code in (-signal.SIGKILL, -signal.SIGXCPU):
        code = 23 if remaining is not None else code
    return code, stats, " | ".join(tail)


def _die_with_parent() -> None:
    """Have Linux kill the search when probplan dies (a killed test run, a killed shell):
    otherwise an A* search goes on filling memory for as long as its limits allow."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):  # not Linux: the limits still end it
        pass


def _read_plan(path: Path) -> list[str] | None:
    """The plan lines of FD's plan file (an anytime search numbers them: the last is best)."""
    candidates = [path] if path.exists() else []
    if not candidates:
        numbered = sorted(path.parent.glob(path.name + ".*"), key=lambda p: int(p.suffix[1:] or 0))
        candidates = numbered[-1:]
    if not candidates:
        return None
    lines = candidates[0].read_text().splitlines()
    return [line.strip() for line in lines if line.strip().startswith("(")]


def _map_plan(task: Task, encoded: sas.SASTask, lines: list[str], check: bool) -> tuple[int, ...]:
    """FD's plan lines as action indices, checked step by step on the Task's semantics.

    Names map to actions through the SAS+ operators; should two actions share a name, the
    one applicable in the current state is taken.  A plan that fails here is a bug in the
    SAS+ encoding, not the user's: it raises RuntimeError (exit 35).
    """
    by_name: dict[str, list[int]] = {}
    for op in encoded.operators:
        by_name.setdefault(f"({op.name})", []).append(op.action)
    if not check and all(len(actions) == 1 for actions in by_name.values()):
        try:
            return tuple(by_name[line][0] for line in lines)
        except KeyError as unknown:
            raise RuntimeError(f"Fast Downward's plan names {unknown}, no operator of the task") from None
    state = task.initial_state()
    steps = []
    for number, line in enumerate(lines, 1):
        candidates = [a for a in by_name.get(line, []) if task.applicable(state, task.actions[a])]
        if not candidates:
            raise RuntimeError(
                f"step {number} of Fast Downward's plan, {line}, is not applicable in probplan's task"
            )
        steps.append(candidates[0])
        state = task.successor(state, task.actions[candidates[0]])
    if not task.is_goal(state):
        raise RuntimeError("Fast Downward's plan does not reach the goal of probplan's task")
    return tuple(steps)


def _cost(task: Task, steps: tuple[int, ...]) -> int:
    return sum(task.actions[i].cost for i in steps) if task.has_costs else len(steps)
