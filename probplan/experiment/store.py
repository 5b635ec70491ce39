"""The result store: one CSV fragment per (domain, training size, seed, method), on disk.

A fragment is written atomically (a temporary file renamed) once all of its episodes have
run, so a fragment that exists is complete and is never recomputed: an interrupted sweep
resumes where it stopped.  Workers also keep a one-line progress file per unfinished
fragment, which the runner sums for its progress bar whatever engine runs the cells (a process pool here, a
Dask cluster on a shared file system).  The combined CSV of a domain is assembled from its
fragments.
"""

from __future__ import annotations

import csv
import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

COLUMNS = (
    "domain",
    "method",
    "size",
    "seed",
    "instance",
    "task",
    "reached",
    "strict",
    "stop",
    "iterations",
    "executed",
    "rejected",
    "init_errors",
    "goal_errors",
    "plan_seconds",
    "seconds",
)


class Store:
    def __init__(self, root: str | Path, domain: str) -> None:
        self.root = Path(root)
        self.domain = domain

    # --- places ---------------------------------------------------------------------------

    def fragment(self, size: int, seed: int, method: str) -> Path:
        return self.root / "episodes" / self.domain / f"size{size:03d}-seed{seed}-{method}.csv"

    def model(self, size: int, seed: int, kind: str) -> Path:
        return self.root / "models" / self.domain / f"size{size:03d}-seed{seed}-{kind}.pt"

    def data(self, name: str) -> Path:
        return self.root / "data" / self.domain / f"{name}.npz"

    def timing(self, size: int, seed: int, what: str) -> Path:
        return self.root / "timings" / self.domain / f"size{size:03d}-seed{seed}-{what}.json"

    def progress(self, size: int, seed: int, method: str) -> Path:
        return self.root / "progress" / self.domain / f"size{size:03d}-seed{seed}-{method}.txt"

    @property
    def combined(self) -> Path:
        return self.root / f"episodes-{self.domain}.csv"

    # --- reading and writing --------------------------------------------------------------

    def done(self, size: int, seed: int, method: str) -> bool:
        return self.fragment(size, seed, method).exists()

    def write_fragment(self, size: int, seed: int, method: str, rows: Iterable[dict[str, Any]]) -> Path:
        path = self.fragment(size, seed, method)
        with _atomic(path) as temporary, temporary.open("w", newline="") as stream:
            writer = csv.DictWriter(stream, fieldnames=COLUMNS)
            writer.writeheader()
            writer.writerows(rows)
        return path

    def write_json(self, path: Path, content: dict[str, Any]) -> None:
        with _atomic(path) as temporary:
            temporary.write_text(json.dumps(content, indent=1) + "\n")

    def set_progress(self, size: int, seed: int, method: str, episodes: int) -> None:
        path = self.progress(size, seed, method)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(f"{episodes}\n")

    def clear_progress(self, size: int, seed: int, method: str) -> None:
        self.progress(size, seed, method).unlink(missing_ok=True)

    def episodes_in_progress(self) -> int:
        """Episodes of unfinished fragments run so far (progress files, whatever engine)."""
        folder = self.root / "progress" / self.domain
        total = 0
        for path in folder.glob("*.txt") if folder.exists() else ():
            try:
                total += int(path.read_text() or 0)
            except ValueError:  # being rewritten right now
                continue
        return total

    def rows(self) -> list[dict[str, str]]:
        """Every episode of every fragment of the domain, in fragment name order."""
        folder = self.root / "episodes" / self.domain
        rows: list[dict[str, str]] = []
        for path in sorted(folder.glob("*.csv")) if folder.exists() else ():
            with path.open(newline="") as stream:
                rows.extend(csv.DictReader(stream))
        return rows

    def combine(self) -> Path:
        rows = self.rows()
        with _atomic(self.combined) as temporary, temporary.open("w", newline="") as stream:
            writer = csv.DictWriter(stream, fieldnames=COLUMNS)
            writer.writeheader()
            writer.writerows(rows)
        return self.combined

    def timings(self) -> list[dict[str, Any]]:
        folder = self.root / "timings" / self.domain
        return [json.loads(p.read_text()) for p in sorted(folder.glob("*.json"))] if folder.exists() else []


class _atomic:
    """``with _atomic(path) as temporary:`` write ``temporary``; it becomes ``path`` on success."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")

    def __enter__(self) -> Path:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        return self.temporary

    def __exit__(self, kind, value, traceback) -> None:
        if kind is None:
            self.temporary.replace(self.path)
        else:
            self.temporary.unlink(missing_ok=True)
