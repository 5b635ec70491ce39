"""The sweep: every (training size, seed) cell, on a local process pool or a Dask cluster.

Cells are independent (cell.py) and write their own results, so the engine only has to
run :func:`probplan.experiment.cell.run_cell` somewhere and wait: a process pool of
``jobs`` workers by default, or, with ``cluster``, a Dask ``distributed`` client ("local"
starts a local cluster of ``jobs`` single-threaded workers; any other value is a scheduler
address).  On a cluster, the output directory must be on a file system every worker sees.
Demonstrations are recorded first, once per seed, in the parent, so that concurrent
cells never record the same file.

Progress: a bar on stderr over all the sweep's episodes, fed by the store's progress files.
"""

from __future__ import annotations

import multiprocessing
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import TextIO

from probplan.experiment.cell import ORACLE_SIZE, CellResult, ExperimentConfig, demonstrations, run_cell
from probplan.experiment.methods import LEARNED
from probplan.experiment.store import Store


@dataclass(frozen=True)
class Sweep:
    config: ExperimentConfig
    sizes: tuple[int, ...]
    seeds: tuple[int, ...]

    @property
    def cells(self) -> list[tuple[int, int]]:
        """The oracle's cell first, then seed by seed, sizes ascending: an interrupted sweep
        leaves whole curves of its first seeds."""
        cells = [(ORACLE_SIZE, 0)] if "oracle" in self.config.methods else []
        return cells + [(size, seed) for seed in self.seeds for size in sorted(self.sizes)]

    def methods_of(self, size: int) -> tuple[str, ...]:
        if size == ORACLE_SIZE:
            return ("oracle",)
        return tuple(m for m in self.config.methods if m in LEARNED)

    def missing(self, store: Store) -> list[tuple[int, int]]:
        return [c for c in self.cells if any(not store.done(*c, m) for m in self.methods_of(c[0]))]

    def episodes(self, store: Store, cells: Sequence[tuple[int, int]]) -> tuple[int, int]:
        """(episodes to run in ``cells``, of which already finished)."""
        total = finished = 0
        for size, seed in cells:
            for method in self.methods_of(size):
                total += self.config.test_tasks
                finished += self.config.test_tasks if store.done(size, seed, method) else 0
        return total, finished


def prepare(sweep: Sweep, store: Store, log: Callable[[str], None]) -> None:
    """Record the test demonstrations and each seed's training demonstrations."""
    protocol = sweep.config.protocol()
    instances = protocol.test_instances(sweep.config.test_tasks)
    with protocol.make_env() as env:
        clock = time.perf_counter()
        demonstrations(env, store, f"test-{sweep.config.test_tasks}", [i.demo for i in instances])
        log(f"test demonstrations ready ({time.perf_counter() - clock:.1f} s)")
        largest = max(sweep.sizes, default=0)
        if largest and any(size != ORACLE_SIZE for size, _ in sweep.missing(store)):
            for seed in sweep.seeds:
                clock = time.perf_counter()
                demonstrations(
                    env, store, f"train-seed{seed}-{largest}", protocol.training_set(largest, seed)
                )
                log(f"training demonstrations of seed {seed} ready ({time.perf_counter() - clock:.1f} s)")


def run_sweep(
    sweep: Sweep,
    *,
    jobs: int = 1,
    cluster: str | None = None,
    stream: TextIO = sys.stderr,
    poll: float = 1.0,
) -> list[CellResult]:
    store = Store(sweep.config.out, sweep.config.domain)

    def log(line: str) -> None:
        print(f"\r\x1b[K{line}", file=stream, flush=True)

    prepare(sweep, store, log)
    cells = sweep.missing(store)
    total, finished = sweep.episodes(store, sweep.cells)
    bar = ProgressBar(total, finished, stream)
    largest = max(sweep.sizes, default=0)
    results: list[CellResult] = []

    def finished_cell(result: CellResult) -> None:
        results.append(result)
        if result.ran:
            log(
                f"cell size {result.size} seed {result.seed}: {', '.join(result.ran)} "
                f"({result.cpu_seconds:.0f} s CPU)"
            )

    def progress() -> None:
        bar.show(sweep.episodes(store, sweep.cells)[1] + store.episodes_in_progress())

    arguments = [(sweep.config, size, seed, largest) for size, seed in cells]
    if cluster is not None:
        _run_on_dask(arguments, cluster, jobs, finished_cell, progress, poll)
    elif jobs <= 1:  # in this process; a thread keeps the bar moving while a cell runs
        stop = threading.Event()

        def tick() -> None:
            while not stop.wait(poll):
                progress()

        ticker = threading.Thread(target=tick, daemon=True)
        ticker.start()
        try:
            for args in arguments:
                finished_cell(run_cell(*args))
        finally:
            stop.set()
            ticker.join()
    else:
        with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
            pending: set[Future] = {pool.submit(run_cell, *args) for args in arguments}
            while pending:
                done, pending = wait(pending, timeout=poll, return_when=FIRST_COMPLETED)
                for future in done:
                    finished_cell(future.result())
                progress()
    progress()
    bar.close()
    return results


def _run_on_dask(arguments, cluster: str, jobs: int, finished_cell, progress, poll: float) -> None:
    try:
        from distributed import Client, LocalCluster
    except ModuleNotFoundError:
        raise ModuleNotFoundError(
            "--cluster needs Dask's distributed scheduler: pip install 'probplan[cluster]'",
            name="distributed",
        ) from None
    from distributed import wait as dask_wait

    local = (
        LocalCluster(n_workers=max(jobs, 1), threads_per_worker=1, processes=True)
        if cluster == "local"
        else None
    )
    try:
        with Client(local if local is not None else cluster) as client:
            pending = [client.submit(run_cell, *args, pure=False) for args in arguments]
            while pending:
                try:
                    done, not_done = dask_wait(pending, timeout=poll, return_when="FIRST_COMPLETED")
                except TimeoutError:  # Dask's wait raises where concurrent.futures' returns
                    progress()
                    continue
                for future in done:
                    finished_cell(future.result())
                pending = list(not_done)
                progress()
    finally:
        if local is not None:
            local.close()


class ProgressBar:
    """``[#####-----] 1234/10500 episodes  5:12 elapsed  ETA 31:40`` on one stderr line."""

    WIDTH = 30

    def __init__(self, total: int, finished: int, stream: TextIO) -> None:
        self.total = total
        self.initial = finished
        self.stream = stream
        self.started = time.monotonic()
        self.last = -1

    def show(self, done: int) -> None:
        if done == self.last:
            return
        self.last = done
        filled = self.WIDTH * done // max(self.total, 1)
        elapsed = time.monotonic() - self.started
        rate = (done - self.initial) / elapsed if elapsed > 0 else 0.0
        eta = f"ETA {_clock((self.total - done) / rate)}" if rate > 0 else "ETA ?"
        bar = "#" * filled + "-" * (self.WIDTH - filled)
        line = f"[{bar}] {done}/{self.total} episodes  {_clock(elapsed)} elapsed  {eta}"
        print(f"\r\x1b[K{line}", end="", file=self.stream, flush=True)

    def close(self) -> None:
        print(file=self.stream, flush=True)


def _clock(seconds: float) -> str:
    seconds = int(seconds)
    hours, rest = divmod(seconds, 3600)
    return f"{hours}:{rest // 60:02d}:{rest % 60:02d}" if hours else f"{rest // 60}:{rest % 60:02d}"
