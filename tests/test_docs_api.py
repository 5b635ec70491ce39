"""docs/api.md's examples run, in order and in one namespace, as a user would paste them.

They run in a fresh directory that has the project's domains, so the files they write
(a plan, an experiment cell) land there; a ``# text`` after a ``print(...)`` is what the
example says it prints, and must be in what the block printed.
"""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).parent.parent
BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "api.md").read_text(), re.S)


def test_docs_api_examples_run_and_print_what_they_say(tmp_path, monkeypatch, capsys):
    import torch

    torch.set_num_threads(1)  # the machine's cores are shared
    (tmp_path / "domains").symlink_to(ROOT / "domains")
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": "docs_api"}
    assert len(BLOCKS) >= 8
    for number, code in enumerate(BLOCKS):
        exec(compile(code, f"docs/api.md block {number}", "exec"), namespace)
        printed = capsys.readouterr().out
        for line in code.splitlines():
            if line.startswith("print(") and "  # " in line:
                assert line.split("  # ", 1)[1].strip() in printed, (number, line, printed)
