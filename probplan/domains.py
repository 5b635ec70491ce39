"""Where the project's own PDDL domains (``domains/`` of the repository) are found.

From a checkout or an editable install they are the repository's ``domains/`` folder;
a regular install puts a copy under ``<prefix>/share/probplan/domains`` (pyproject's
data-files), so the simulator and the experiments find them either way.
"""

from __future__ import annotations

import sys
from pathlib import Path

from probplan.errors import InputError

_CANDIDATES = (
    Path(__file__).resolve().parent.parent / "domains",
    Path(sys.prefix) / "share" / "probplan" / "domains",
)


def domains_folder() -> Path:
    for folder in _CANDIDATES:
        if folder.is_dir():
            return folder
    raise InputError(
        "the project's domains/ folder is missing (looked in "
        + ", ".join(str(c) for c in _CANDIDATES)
        + "); reinstall probplan"
    )


def domain_file(name: str) -> Path:
    """``domains/<name>/domain.pddl``, e.g. ``domain_file("blocksworld")``."""
    path = domains_folder() / name / "domain.pddl"
    if not path.exists():
        known = sorted(p.name for p in domains_folder().iterdir() if (p / "domain.pddl").exists())
        raise InputError(f"no project domain named {name!r} (known: {', '.join(known)})")
    return path
