"""The wheel installs three top-level names, all of them ours: probplan and its satellites.

``grounding/`` and ``sim/`` live at the top of the repository but install as
``probplan_grounding`` and ``probplan_sim`` (pyproject.toml): generic top-level names would
clash with other distributions.  The wheel is built from a copy of the tracked files, with
the setuptools already installed (no index, about a second).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).parent.parent
INSTALLED_AS = {"probplan": "probplan", "grounding": "probplan_grounding", "sim": "probplan_sim"}
OLD_NAMES = re.compile(r"^\s*(from|import) (sim|grounding)\b", re.M)


def test_the_wheel_holds_probplan_and_its_satellites_under_their_own_names(tmp_path):
    tracked = subprocess.run(
        ["git", "ls-files", "pyproject.toml", "README.md", "domains", *INSTALLED_AS],
        cwd=ROOT, capture_output=True, text=True, check=True,
    ).stdout.split()  # fmt: skip
    source = tmp_path / "source"
    for name in tracked:
        (source / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / name, source / name)
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
         "--wheel-dir", str(tmp_path), str(source)],
        check=True, capture_output=True,
    )  # fmt: skip
    (wheel,) = tmp_path.glob("probplan-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    top = {name.split("/")[0] for name in names if not name.split("/")[0].endswith((".dist-info", ".data"))}
    assert top == set(INSTALLED_AS.values())

    def installed(path: str) -> str:
        first, *rest = path.split("/")
        return "/".join([INSTALLED_AS[first], *rest])

    packages = {installed(n.rsplit("/", 1)[0]) for n in tracked if n.endswith("/__init__.py")}
    assert packages == {n.rsplit("/", 1)[0] for n in names if n.endswith("/__init__.py")}, "pyproject's list"
    for data in (
        "probplan/py.typed",
        "probplan/pddl/grammar.lark",
        "probplan_sim/data/ntp/stack_2000.json.gz",
    ):
        assert data in names
    stale = [
        n for n in names if n.endswith(".py") and OLD_NAMES.search(zipfile.ZipFile(wheel).read(n).decode())
    ]
    assert stale == []  # an import by the repository's folder name fails once installed
