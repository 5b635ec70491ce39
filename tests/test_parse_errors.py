"""Syntax errors and unsupported features: exit code, file:line:column, what was expected.

The bad inputs live in tests/data/bad/<folder>/, one mistake per file, each saying in its
first comment lines what it is and what must be reported, e.g.::

    ; input: problem                  (default: domain; "problem of X.pddl": checked against X)
    ; expect error at "(on b c))": expected ')'

``error`` means InputError (exit 31), ``unsupported`` UnsupportedFeature (exit 34).  The
quoted text is where the error must be reported: its first occurrence after the header,
``"text#2"`` the second, ``"text#last"`` the last, ``"text+3"`` three characters further;
``at end`` means the end of the file.  The message must contain the text after the colon.
test_check.py runs the semantic folder with the same machinery.
"""

from __future__ import annotations

import contextlib
import io
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_ground import TRANSLATOR_OPERATORS, benchmark_files  # the copied benchmark pairs

from probplan.cli import main
from probplan.errors import EXIT_INPUT_ERROR, EXIT_UNSUPPORTED, InputError, ProbplanError
from probplan.pddl.parser import load_domain, load_problem, parse_domain, parse_problem, read_source

BAD = Path(__file__).parent / "data" / "bad"
_EXPECT = re.compile(r'; expect (error|unsupported) at (end|"(.*)"): (.*)')
_MARKER = re.compile(r"(?P<text>.*?)(?:#(?P<nth>\d+|last))?(?:\+(?P<shift>\d+))?")


@dataclass(frozen=True)
class BadCase:
    path: Path
    kind: str  # "domain" or "problem"
    domain: Path | None  # the domain a problem is checked against
    exit_code: int
    line: int
    column: int
    fragment: str

    @classmethod
    def read(cls, path: Path) -> BadCase:
        text = path.read_text()
        header = [line for line in text.splitlines() if line.startswith(";")]
        kind, domain = "domain", None
        expect = None
        for line in header:
            if line.startswith("; input: "):
                kind = line.split(": ", 1)[1].strip()
            elif line.startswith("; problem of "):
                kind, domain = "problem", path.parent / line.split("of ", 1)[1].strip()
            elif line.startswith("; expect "):
                expect = _EXPECT.fullmatch(line)
        assert expect is not None, f"{path}: no '; expect' line"
        exit_code = EXIT_INPUT_ERROR if expect[1] == "error" else EXIT_UNSUPPORTED
        line, column = _position(text, len(header), expect[3])
        return cls(path, kind, domain, exit_code, line, column, expect[4])

    def run(self) -> ProbplanError:
        with pytest.raises(ProbplanError) as caught:
            if self.kind == "domain":
                load_domain(self.path)
            else:
                load_problem(self.path, load_domain(self.domain) if self.domain else None)
        return caught.value


def _position(text: str, header_lines: int, marker: str | None) -> tuple[int, int]:
    """Line and column of the marker's occurrence in the body (or of the end of text)."""
    lines = text.splitlines()
    body_start = sum(len(line) + 1 for line in lines[:header_lines])
    if marker is None:
        stripped = text.rstrip()
        return stripped.count("\n") + 1, len(stripped) - stripped.rfind("\n")
    parts = _MARKER.fullmatch(marker)
    assert parts is not None
    needle, nth, shift = parts["text"], parts["nth"] or "1", int(parts["shift"] or 0)
    positions = [m.start() for m in re.finditer(re.escape(needle), text) if m.start() >= body_start]
    assert positions, f"marker {needle!r} not found"
    offset = (positions[-1] if nth == "last" else positions[int(nth) - 1]) + shift
    line = text.count("\n", 0, offset) + 1
    return line, offset - (text.rfind("\n", 0, offset) + 1) + 1


def cases(folder: str) -> list[BadCase]:
    paths = sorted((BAD / folder).glob("*.pddl"))
    return [BadCase.read(p) for p in paths if not p.name.startswith("_")]


def check_reported(case: BadCase, error: ProbplanError) -> None:
    """The exit code, the position, the message and the source line with a caret."""
    assert error.exit_code == case.exit_code, str(error)
    assert error.location is not None, str(error)
    assert (error.location.file, error.location.line, error.location.column) == (
        str(case.path),
        case.line,
        case.column,
    ), str(error)
    assert case.fragment in error.message, str(error)
    text = str(error)
    assert text.startswith(f"{case.path}:{case.line}:{case.column}: "), text
    source, caret = text.splitlines()[1:3]
    assert caret.strip() == "^" and len(caret) - 1 <= len(source), text
    assert "Traceback" not in text and "lark" not in text.lower(), text


SYNTAX = cases("syntax")
UNSUPPORTED = cases("unsupported")


@pytest.mark.parametrize("case", SYNTAX, ids=[c.path.stem for c in SYNTAX])
def test_syntax_error_is_reported_where_it_is(case: BadCase) -> None:
    check_reported(case, case.run())


@pytest.mark.parametrize("case", UNSUPPORTED, ids=[c.path.stem for c in UNSUPPORTED])
def test_unsupported_feature_is_named_where_it_is_used(case: BadCase) -> None:
    error = case.run()
    check_reported(case, error)
    assert error.kind == "unsupported"


def test_every_folder_has_cases() -> None:
    assert len(SYNTAX) >= 30 and len(UNSUPPORTED) >= 20


def test_syntax_messages_speak_pddl_not_lark() -> None:
    """No lark terminal names: every expected thing is a PDDL word or a quoted keyword."""
    for case in SYNTAX:
        message = case.run().message
        assert not re.search(r"\b[A-Z]{3,}(_[A-Z]+)*\b", message.replace("PDDL", "")), message


# --- inline cases: files, encodings, the command line ----------------------------------


def test_missing_file_names_the_path(tmp_path: Path) -> None:
    missing = tmp_path / "no-such-domain.pddl"
    with pytest.raises(InputError) as caught:
        load_domain(missing)
    assert str(missing) in str(caught.value) and "no such file" in str(caught.value)
    assert caught.value.exit_code == EXIT_INPUT_ERROR


def test_directory_instead_of_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="directory"):
        load_problem(tmp_path)


def test_latin1_comment_is_read_and_columns_count_characters(tmp_path: Path) -> None:
    path = tmp_path / "latin1.pddl"
    path.write_bytes(
        b"; Caf\xe9 cr\xe8me\n(define (domain d) (:predicates (p)) (:action a :parameters () :effect (q)))\n"
    )
    with pytest.raises(InputError) as caught:
        load_domain(path)
    assert (caught.value.location.line, caught.value.location.column) == (2, 73)
    assert "undefined predicate 'q'" in caught.value.message


def test_non_ascii_letters_before_an_error_keep_its_column() -> None:
    # 'İ'.lower() has two characters: lower-casing must not shift what follows
    with pytest.raises(InputError) as caught:
        parse_domain("; İİİ\n(define (domain d) (:predicates (p)) $)", "d.pddl")
    assert (caught.value.location.line, caught.value.location.column) == (2, 38)


def test_unexpected_end_says_which_paren_is_open() -> None:
    with pytest.raises(InputError) as caught:
        parse_problem("(define (problem p)\n  (:domain d)\n  (:init (p)\n", "p.pddl")
    assert "the '(' at 3:3 is never closed" in caught.value.message


def test_cli_reports_input_errors_without_traceback(capsys: pytest.CaptureFixture) -> None:
    case = next(c for c in SYNTAX if c.path.stem == "missing-paren-in-precondition")
    problem = BAD / "semantic" / "problem-domain-mismatch.pddl"
    code = main(["ground", str(case.path), str(problem)])
    err = capsys.readouterr().err
    assert code == EXIT_INPUT_ERROR
    assert err.startswith(f"{case.path}:{case.line}:{case.column}: error: expected")
    assert "Traceback" not in err


def test_cli_reports_unsupported_features_with_exit_34(capsys: pytest.CaptureFixture) -> None:
    case = next(c for c in UNSUPPORTED if c.path.stem == "durative-action")
    code = main(["ground", str(case.path), str(case.path)])
    assert code == EXIT_UNSUPPORTED
    assert "unsupported: durative actions" in capsys.readouterr().err


def test_unwritable_cache_directory_still_parses(tmp_path: Path) -> None:
    """No cache (read-only cache home): the parser is built in memory, silently."""
    cache_home = tmp_path / "cache"
    cache_home.mkdir()
    cache_home.chmod(0o500)
    domain = Path(__file__).parent / "data" / "benchmarks" / "gripper" / "domain.pddl"
    script = (
        f"import sys; from probplan.pddl.parser import load_domain; print(load_domain({str(domain)!r}).name)"
    )
    result = subprocess.run(
        [sys.executable, "-c", script],
        env={"XDG_CACHE_HOME": str(cache_home), "HOME": str(tmp_path), "PATH": ""},
        capture_output=True,
        text=True,
        check=False,
    )
    cache_home.chmod(0o700)
    assert (result.returncode, result.stdout.strip(), result.stderr) == (0, "gripper-strips", "")


def test_read_source_of_a_plain_file(tmp_path: Path) -> None:
    path = tmp_path / "x.pddl"
    path.write_text("(define (domain x))")
    assert read_source(str(path)) == "(define (domain x))"


# --- mutated benchmark files -------------------------------------------------------------

PAIRS = [benchmark_files(domain, problem) for domain, problem in sorted(TRANSLATOR_OPERATORS)]
NOISE = [
    "(",
    ")",
    ":parameters",
    ":precondition",
    ":effect",
    "?x",
    "- ",
    "either",
    "and",
    "not",
    "forall",
    "when",
    "=",
    ":types",
    "increase",
    "(total-cost)",
    "-3",
    "1.5",
    ":derived",
    ":durative-action",
    "\x00",
    "é",
    ";",
    '"',
    "object",
    ":init",
    ":goal",
    "imply",
    "or",
]


@st.composite
def mutations(draw):
    """A benchmark pair with one edit of one file: a span deleted, noise inserted, a cut."""
    domain, problem = draw(st.sampled_from(PAIRS))
    texts = {"domain": domain.read_text("latin-1"), "problem": problem.read_text("latin-1")}
    which = draw(st.sampled_from(sorted(texts)))
    text = texts[which]
    start = draw(st.integers(0, len(text)))
    end = min(len(text), start + draw(st.integers(1, 40)))
    edit = draw(st.sampled_from(["delete", "insert", "cut"]))
    if edit == "delete":
        text = text[:start] + text[end:]
    elif edit == "insert":
        text = text[:start] + " " + draw(st.sampled_from(NOISE)) + " " + text[start:]
    else:
        text = text[:start]
    texts[which] = text
    return texts


@settings(max_examples=80, deadline=None)
@given(mutations())
def test_mutated_benchmark_files_give_a_contract_exit_code_and_a_located_message(texts) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        paths = {name: Path(tmp) / f"{name}.pddl" for name in texts}
        for name, path in paths.items():
            path.write_text(texts[name], encoding="utf-8")
        err = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            code = main(["ground", str(paths["domain"]), str(paths["problem"]), "--quiet"])
    assert code in (0, EXIT_INPUT_ERROR, EXIT_UNSUPPORTED), err.getvalue()
    if code:  # file:line:column of one of the two files, then the message
        assert re.match(
            rf"({re.escape(str(paths['domain']))}|{re.escape(str(paths['problem']))}):\d+:\d+: ",
            err.getvalue(),
        ), err.getvalue()
