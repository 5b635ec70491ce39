"""The README's Python examples run, from the repository root, as written."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)


@pytest.mark.parametrize("code", BLOCKS, ids=[f"block{i}" for i in range(len(BLOCKS))])
def test_readme_python_example_runs(code, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    exec(compile(code, "README.md", "exec"), {"__name__": "readme"})
    for line in code.splitlines():  # "# text" after a print shows what it prints
        if line.startswith("print(") and "#" in line:
            assert line.split("#", 1)[1].strip() in capsys.readouterr().out


def test_the_readme_starts_with_the_install_and_test_commands():
    lines = [
        line.strip() for line in (ROOT / "README.md").read_text().splitlines() if line.startswith("    ")
    ]
    assert lines[0].startswith("python3 -m venv .venv") and "pip install -e '.[all]'" in lines[0]
    assert lines[1] == ".venv/bin/python -m pytest"
    ci = (ROOT / ".ci" / "run").read_text()
    assert lines[1] in ci and "pip install --quiet -e '.[all]'" in ci
    compile_step = "python -m compileall -q probplan grounding sim"
    assert compile_step in lines[0] and compile_step in ci
    assert os.access(ROOT / ".ci" / "run", os.X_OK)
