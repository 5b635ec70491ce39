"""probplan: a PDDL planning toolkit with a belief-state planner (docs/api.md).

The library's entry point is :mod:`probplan.api`; ``probplan`` on the command line is
:mod:`probplan.cli`.  Importing this package imports nothing else: every ``probplan``
process imports it, and ``importlib.metadata`` alone costs 40 ms, so ``__version__`` is
looked up when first read (PEP 562).
"""

from __future__ import annotations

__all__ = ["__version__"]


def __getattr__(name: str) -> str:
    """``probplan.__version__``: the installed distribution's version."""
    if name != "__version__":
        raise AttributeError(f"module 'probplan' has no attribute {name!r}")
    from importlib.metadata import PackageNotFoundError, version

    try:
        found = version("probplan")
    except PackageNotFoundError:  # a checkout on sys.path that was never installed
        found = "0+unknown"
    globals()["__version__"] = found
    return found
