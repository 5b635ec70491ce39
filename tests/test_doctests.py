"""The examples in the library's docstrings run and print what they say (docs/api.md).

Every module of the core package is searched, so a new docstring example is tested
without being listed here; the satellites (``grounding``, ``sim``) load torch and
pybullet, whose import alone would cost this test seconds.
"""

from __future__ import annotations

import doctest
import importlib
import importlib.util
import pkgutil
from pathlib import Path

import pytest

import probplan

ROOT = Path(__file__).parent.parent
MODULES = sorted(
    info.name
    for info in pkgutil.walk_packages(probplan.__path__, "probplan.")
    if ">>> " in Path(importlib.util.find_spec(info.name).origin).read_text()  # type: ignore[union-attr, arg-type]
)


def test_the_library_has_docstring_examples():
    assert {"probplan.api", "probplan.solution", "probplan.task"} <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name, monkeypatch):
    monkeypatch.chdir(ROOT)  # the examples name the project's domains by relative path
    module = importlib.import_module(name)
    failures, tried = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert tried and not failures
