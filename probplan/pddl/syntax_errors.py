r"""Syntax errors in PDDL words: lark's exceptions become located :class:`InputError`\ s.

What the parser expected is said as a PDDL user names it ("expected ')' or a predicate
name", never lark's terminal names), found is the word as written, with a hint where one
helps: a misspelt keyword gets the closest one, an unexpected end of file names the
innermost '(' that is never closed.  Separate from :mod:`probplan.pddl.parser`, which
builds the tree, because the wording changes for reasons the grammar does not.
"""

from __future__ import annotations

import re
from typing import Any

from lark import Token
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from probplan.errors import InputError, SourceLocation, source_context

__all__ = ["syntax_error"]

# What each terminal of the grammar is, in the words of a PDDL user.
_TERMINAL_WORDS: dict[str, str] = {
    "LPAR": "'('",
    "RPAR": "')'",
    "MINUS": "'-'",
    "DOMAIN_NAME": "a domain name",
    "PROBLEM_NAME": "a problem name",
    "TYPE_NAME": "a type name",
    "OBJECT_NAME": "an object name",
    "PREDICATE_NAME": "a predicate name",
    "FUNCTION_NAME": "a function name",
    "ACTION_NAME": "an action name",
    "VARIABLE": "a variable (?name)",
    "NUMBER": "a number",
    "FLAT_ATOM": "an atom",
    "FLAT_ATOMS": "an atom",
    "OBJECT_NAMES": "an object name",
    "REQUIREMENT_FLAG": "a requirement flag such as ':strips'",
    "COMPARISON": "'='",
    "OPTIMIZATION": "'minimize'",
    "ASSIGNMENT": "'increase'",
    "$END": "the end of the file",
    "<END-OF-FILE>": "the end of the file",
}
# Terminals a user never needs to be told about: they only exist to reject a feature.
_UNMENTIONED = frozenset({"UNSUPPORTED_SECTION", "PREFERENCE", "PREFERENCE_NAME", "ARITHMETIC"})
# The order in which expected things are listed: names first, punctuation last.
_ORDER = [
    "DEFINE",
    "DOMAIN",
    "PROBLEM",
    "DOMAIN_REFERENCE",
    "REQUIREMENTS",
    "TYPES",
    "CONSTANTS",
    "PREDICATES",
    "FUNCTIONS",
    "ACTION",
    "DERIVED",
    "OBJECTS",
    "INIT",
    "GOAL",
    "METRIC",
    "_PARAMETERS",
    "_PRECONDITION",
    "_EFFECT",
    "DOMAIN_NAME",
    "PROBLEM_NAME",
    "ACTION_NAME",
    "PREDICATE_NAME",
    "FUNCTION_NAME",
    "TYPE_NAME",
    "VARIABLE",
    "OBJECT_NAME",
    "NUMBER",
    "REQUIREMENT_FLAG",
    "AND",
    "OR",
    "NOT",
    "IMPLY",
    "EXISTS",
    "FORALL",
    "WHEN",
    "ASSIGNMENT",
    "EITHER",
    "COMPARISON",
    "OPTIMIZATION",
    "MINUS",
    "LPAR",
    "RPAR",
    "$END",
]
_SECTION_TERMINALS = frozenset(
    {
        "REQUIREMENTS",
        "TYPES",
        "CONSTANTS",
        "PREDICATES",
        "FUNCTIONS",
        "ACTION",
        "DERIVED",
        "DOMAIN_REFERENCE",
        "OBJECTS",
        "INIT",
        "GOAL",
        "METRIC",
        "_PARAMETERS",
        "_PRECONDITION",
        "_EFFECT",
    }
)
_SECTIONS_OF = {
    "domain": frozenset(
        {":requirements", ":types", ":constants", ":predicates", ":functions", ":action"} | {":derived"}
    ),
    "problem": frozenset({":domain", ":requirements", ":objects", ":init", ":goal", ":metric"}),
}
_ACTION_KEYWORDS = frozenset({":parameters", ":precondition", ":effect"})
_KNOWN_KEYWORDS = _SECTIONS_OF["domain"] | _SECTIONS_OF["problem"] | _ACTION_KEYWORDS
_KEYWORDS = (
    "and",
    "or",
    "not",
    "imply",
    "exists",
    "forall",
    "when",
    "either",
    "increase",
    "define",
    "domain",
    "problem",
)


def _spelling(terminal: str) -> str | None:
    """The keyword a keyword terminal stands for, e.g. ``_EFFECT`` -> ``:effect``."""
    if terminal in _SECTION_TERMINALS:
        name = terminal.strip("_").lower()
        return ":domain" if name == "domain_reference" else ":" + name
    if terminal in {
        "DEFINE",
        "DOMAIN",
        "PROBLEM",
        "AND",
        "OR",
        "NOT",
        "IMPLY",
        "EXISTS",
        "FORALL",
        "WHEN",
        "EITHER",
    }:
        return terminal.lower()
    return None


def _describe_expected(terminals: set[str] | frozenset[str]) -> str:
    # the speed-up runs are alternatives of words listed anyway
    hidden = _UNMENTIONED | {"FLAT_ATOMS", "OBJECT_NAMES"}
    if "LPAR" in terminals:
        hidden |= {"FLAT_ATOM"}
    ranked = sorted(
        (t for t in terminals if t not in hidden),
        key=lambda t: _ORDER.index(t) if t in _ORDER else len(_ORDER),
    )
    words = []
    for terminal in ranked:
        spelling = _spelling(terminal)
        word = f"'{spelling}'" if spelling else _TERMINAL_WORDS.get(terminal, terminal.lower())
        if word not in words:
            words.append(word)
    if not words:
        return "nothing more"
    if len(words) == 1:
        return words[0]
    return ", ".join(words[:-1]) + " or " + words[-1]


_FLAT = frozenset({"FLAT_ATOM", "FLAT_ATOMS"})
_FIRST_ATOM = re.compile(r"\([^()]*\)")
_FIRST_WORD = re.compile(r"[()]|[^\s();]+")


def _end_of(text: str) -> tuple[int, int]:
    line = text.count("\n") + 1
    return line, len(text) - (text.rfind("\n") + 1) + 1


def _innermost_unclosed_paren(text: str) -> tuple[int, int] | None:
    """Line and column of the last '(' never closed, skipping comments."""
    open_positions: list[int] = []
    in_comment = False
    for index, char in enumerate(text):
        if in_comment:
            in_comment = char != "\n"
        elif char == ";":
            in_comment = True
        elif char == "(":
            open_positions.append(index)
        elif char == ")" and open_positions:
            open_positions.pop()
    if not open_positions:
        return None
    index = open_positions[-1]
    return text.count("\n", 0, index) + 1, index - (text.rfind("\n", 0, index) + 1) + 1


def syntax_error(error: UnexpectedInput, text: str, file: str, start: str) -> InputError:
    """Turn lark's exception into a message in PDDL terms, with the source line."""
    hint = ""
    if isinstance(error, (UnexpectedToken, UnexpectedEOF)) and (
        isinstance(error, UnexpectedEOF) or error.token.type == "$END"
    ):
        line, column = _end_of(text.rstrip()) if text.strip() else (1, 1)
        expected = _acceptable(error)
        found = "the end of the file"
        unclosed = _innermost_unclosed_paren(text)
        if unclosed:
            hint = f" (the '(' at {unclosed[0]}:{unclosed[1]} is never closed)"
    elif isinstance(error, UnexpectedToken):
        token = error.token
        line, column = token.line, token.column
        expected = _acceptable(error)
        # The root lexer that made this token may have taken a run of names or atoms;
        # the user is shown the first word (or flat atom) of it, as written.
        first = (_FIRST_ATOM if token.type in _FLAT else _FIRST_WORD).match(text, token.start_pos)
        found = f"'{first[0] if first else token}'"
        word = first[0].lower() if first else str(token)  # only compared with keywords
        hint = _hint(error, word, expected, start, text)
    else:
        assert isinstance(error, UnexpectedCharacters)
        line, column = error.line, error.column
        expected = error.allowed or set()
        found = f"the character {text[error.pos_in_stream]!r}"
    message = f"expected {_describe_expected(expected)}, found {found}{hint}"
    location = SourceLocation(file, line, column)
    return InputError(message, location, source_context(text, line, column))


def _acceptable(error: UnexpectedToken | UnexpectedEOF) -> set[str]:
    """The terminals that could really come next.

    The set lark reports is the LALR lookahead of the parser's state, which merges the
    contexts of a rule (after a goal it would list ':effect', allowed after a
    precondition); feeding each candidate to a copy of the parser keeps only those that
    fit here.  Only the error path pays for it.
    """
    parser = getattr(error, "interactive_parser", None)
    if parser is not None:
        return set(parser.accepts())
    return set(error.expected)


def _hint(error: UnexpectedToken, value: str, expected: Any, start: str, text: str) -> str:
    """A guess at the mistake behind a syntax error, where one is likely."""
    from probplan.pddl.check import closest_name

    at_end = set(expected) <= {"$END", "<END-OF-FILE>"}
    if at_end:
        closed = _last_close_paren(text, error.token.start_pos)
        if value == ")":
            return " (unbalanced parentheses: this ')' closes nothing)"
        if closed:
            return f" (the file's outer list ended at {closed[0]}:{closed[1]}: a ')' too many?)"
    if "DOMAIN" in expected and value == "problem" and start == "domain":
        return " (this is a problem file, not a domain file)"
    if "PROBLEM" in expected and value == "domain" and start == "problem":
        return " (this is a domain file, not a problem file)"
    spellings = [s for s in map(_spelling, expected) if s]
    if value in _KNOWN_KEYWORDS and value not in spellings:
        if "LPAR" in expected:  # still inside a list of conditions or effects
            return f" (a ')' missing before {value!r}?)"
        other = "problem" if start == "domain" else "domain"
        if value in _SECTIONS_OF[other] and value not in _SECTIONS_OF[start]:
            return f" ({value!r} is a section of a {other}, not of a {start})"
        if value in _ACTION_KEYWORDS and "RPAR" in expected:
            return " (an action has :parameters, :precondition and :effect, once each, in order)"
        return ""
    if value.startswith(":") and spellings:
        guess = closest_name(value, spellings)
        known = "section" if any(t in _SECTION_TERMINALS for t in expected) else "keyword"
        return f" (unknown {known} {value!r}" + (f"; did you mean {guess!r}?)" if guess else ")")
    if spellings:
        guess = closest_name(value, spellings)
        if guess:
            return f" (did you mean {guess!r}?)"
    previous = _previous_token(error)
    if previous is not None and previous.type.endswith("_NAME"):
        guess = closest_name(previous.value, _KEYWORDS)
        if guess:
            return f" ({previous.value!r} was read as a name; did you mean {guess!r}?)"
    if value == "(" and "RPAR" in expected and "LPAR" not in expected:
        return " (a ')' missing before it?)"
    return ""


def _last_close_paren(text: str, before: int | None) -> tuple[int, int] | None:
    """Line and column of the last ')' before an offset, outside comments."""
    if before is None:
        return None
    code = [line.split(";", 1)[0] for line in text[:before].split("\n")]
    for row in range(len(code) - 1, -1, -1):
        column = code[row].rfind(")")
        if column >= 0:
            return row + 1, column + 1
    return None


def _previous_token(error: UnexpectedToken) -> Token | None:
    parser = getattr(error, "interactive_parser", None)
    stack: list[Any] = parser.parser_state.value_stack if parser is not None else []
    return stack[-1] if stack and isinstance(stack[-1], Token) else None
