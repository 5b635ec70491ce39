"""Inputs benchmarks/fuzz.py found outside the contract, each with its documented exit now."""

from __future__ import annotations

import codecs
from pathlib import Path

from probplan.cli import main

BLOCKS = Path(__file__).resolve().parent.parent / "domains" / "blocksworld"


def test_truncated_utf16_is_an_input_error_at_the_bad_bytes(capsys, tmp_path) -> None:
    """A UTF-16 file cut after an odd number of bytes (fuzz kind ``truncate``, cut after its
    byte-order mark) had no location: the message now names line and column."""
    problem = tmp_path / "p.json"
    problem.write_bytes(codecs.BOM_UTF16_LE + '{"init":\n {"(clear a)": 1}}'.encode("utf-16-le")[:-1])
    assert main(["ground", str(BLOCKS / "domain.pddl"), str(problem), "--quiet"]) == 31
    # the last '}' is the character cut in half
    assert capsys.readouterr().err.startswith(f"{problem}:2:18: error: cannot read problem file: invalid UTF-16")
