"""Errors a user can cause, each with the exit code of its class.

The exit codes follow Fast Downward's driver (see docs/cli.md): a caller can tell a typo
in a domain file (31) from a feature we do not support (34) from a bug of ours (35)
without reading the message.  Messages name the file, line and column where one applies,
so an editor can jump there; the command line prints them and never a traceback.
"""

from __future__ import annotations

from dataclasses import dataclass

EXIT_SOLVED = 0
EXIT_INVALID_PLAN = 1
EXIT_UNSOLVABLE = 11
EXIT_UNSOLVED_INCOMPLETE = 12
EXIT_OUT_OF_MEMORY = 22
EXIT_OUT_OF_TIME = 23
EXIT_INPUT_ERROR = 31
EXIT_UNSUPPORTED = 34
EXIT_INTERNAL_ERROR = 35


@dataclass(frozen=True)
class SourceLocation:
    """Where in which file a construct starts (1-based line and column)."""

    file: str
    line: int
    column: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"


class ProbplanError(Exception):
    """Base of every error that is the input's fault rather than ours."""

    exit_code = EXIT_INPUT_ERROR
    kind = "error"

    def __init__(
        self,
        message: str,
        location: SourceLocation | None = None,
        context: str | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.location = location
        self.context = context

    def __str__(self) -> str:
        where = f"{self.location}: " if self.location else ""
        text = f"{where}{self.kind}: {self.message}"
        if self.context:
            text += "\n" + self.context
        return text


class InputError(ProbplanError):
    """Malformed or inconsistent input: syntax, undefined names, arity, bad values."""

    exit_code = EXIT_INPUT_ERROR


class UnsupportedFeature(ProbplanError):
    """Well-formed input that uses a feature outside what probplan implements."""

    exit_code = EXIT_UNSUPPORTED
    kind = "unsupported"


def source_context(text: str, line: int, column: int) -> str:
    """The offending source line with a caret under the column, as compilers print it."""
    lines = text.splitlines()
    if not 1 <= line <= len(lines):
        return ""
    source_line = lines[line - 1].expandtabs(1)
    return f"  {source_line}\n  {' ' * (column - 1)}^"
