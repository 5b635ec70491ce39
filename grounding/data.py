"""Reading demonstration datasets for the SGN, with errors that name the file at fault.

A dataset is the ``.npz`` file of ``probplan demo`` (docs/sim.md).  A directory stands for
every ``.npz`` file directly in it, concatenated in name order — what ``probplan demo
--out DIR`` writes, or several such runs collected in one place.
"""

from __future__ import annotations

import dataclasses
import json
import zipfile
from pathlib import Path

from probplan.errors import InputError
from probplan_sim.dataset import Dataset


def load_dataset(path: str | Path) -> Dataset:
    path = Path(path)
    if path.is_dir():
        files = sorted(path.glob("*.npz"))
        if not files:
            raise InputError(f"{path}: a directory without datasets (.npz files of `probplan demo`)")
        return concatenate([_load_file(f) for f in files], str(path))
    return _load_file(path)


def concatenate(datasets: list[Dataset], where: str) -> Dataset:
    """One dataset of all the demonstrations; they must share domain, layout and vocabulary."""
    first = datasets[0]
    for other in datasets[1:]:
        for what, field in (
            ("domain", "domain"),
            ("state layout", "labels"),
            ("atom vocabulary", "vocabulary"),
        ):
            if getattr(other, field) != getattr(first, field):
                raise InputError(f"{where}: the datasets differ in their {what}; they cannot train one model")
    return dataclasses.replace(first, demos=tuple(d for dataset in datasets for d in dataset.demos))


def _load_file(path: Path) -> Dataset:
    if not path.is_file():
        raise InputError(f"no such dataset: {path}")
    try:
        return Dataset.load(path)
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, json.JSONDecodeError) as error:
        raise InputError(f"{path}: not a dataset of `probplan demo` ({error})") from None
