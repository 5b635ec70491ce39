"""Random edits of good inputs through the command line: the exit codes must stay in the contract.

    python benchmarks/fuzz.py [--seconds 60 | --count N] [--seed 0] [--jobs 1] [--kinds pddl json ...]

Every input starts from a good one: a copied benchmark domain and problem
(tests/data/benchmarks), a probabilistic problem of domains/ (blocksworld, sorting) or a
plan the planner found, and goes through ``probplan ground``, ``solve`` or ``validate``.
The exit must be one of the contract's (docs/cli.md: 0, 1, 11, 12, 23, 31, 34; never 35),
with no traceback, and an exit 31 or 34 names the edited file with ``file:line:column``.
The kinds of edit:

``pddl``: one to three edits (a span deleted, PDDL noise inserted, the file cut, two words
swapped, a parenthesis dropped or added), through ``ground`` or ``solve --time-limit 3``.
``json``: keys dropped, values replaced (NaN, negative, strings, lists), atoms misspelt,
through ``solve`` (belief search and ``--discretize 0.5``) and ``ground``.
``plan``: lines dropped, swapped, garbled, through ``validate`` (exit 0, 1 or 31).
``nest``: a goal, precondition or effect wrapped in 1 to 30,000 levels of ``(and`` or
``(not (not``, or a JSON value in 1 to 50,000 levels of arrays or objects, around the
documented limits (PDDL 100 levels, JSON 32): within them a PDDL problem keeps its answer
(``ground`` its exit code), past them the exit is 34 or 31 at the place.
``huge``: a name of 10^3 to 10^5 characters (everywhere it occurs, or once), 1,000 to
5,000 more objects (through ``validate``: grounding them would measure the grounder, not
the parser), or a file (PDDL, JSON, plan) padded to 0.5 to 3 MB with comments or blank
space, or a JSON section of 1,000 to 20,000 junk entries.
``encoding``: a UTF-8 byte-order mark, UTF-16 with and without one, Latin-1 bytes, CRLF
or lone CR line ends, NUL bytes, invalid UTF-8.  A mark, UTF-16 with a mark, CRLF and CR
change no meaning, so they must keep the original's exit code.
``truncate``: the file cut mid-token, mid-string, mid-number, after an opening
parenthesis, inside a comment, between CR and LF, inside a UTF-8 character, just after a
byte-order mark.

Runs in this process through ``probplan.cli.main`` (thousands of runs a minute); every
input that breaks the contract (or takes over 30 s of CPU: no input here is that big) is
written to ``--out`` and printed.  ``--jobs N`` runs N processes.  The last line gives
the inputs run per kind and the contract breaks, internal errors (exit 35) counted apart.
A fifth of the runs add ``--json``: stdout must be one JSON object, for exit 31 and 34
with its status and the location.  ``tests/test_parse_errors.py`` runs a share of the
``pddl`` edits on every test run, ``tests/test_fuzz_kinds.py`` a few inputs of every kind.
"""

from __future__ import annotations

import argparse
import codecs
import contextlib
import io
import json
import multiprocessing
import random
import re
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from probplan.cli import main as probplan
from probplan.errors import EXIT_INTERNAL_ERROR

ROOT = Path(__file__).resolve().parent.parent
BENCHMARKS = ROOT / "tests" / "data" / "benchmarks"
DOMAINS = ROOT / "domains"
NOISE = ["(", ")", ":action", ":parameters", ":precondition", ":effect", "?x", "- ", "either",
         "and", "not", "forall", "when", "exists", "=", ":types", ":constants", "increase",
         "(total-cost)", "1.5", "-3", ":requirements", ":fluents", ":durative-action", "\x00",
         "é", ";", '"', "object", ":goal", ":init", ":objects", "imply", "or", ":derived",
         ":metric", "maximize"]  # fmt: skip
VALUES = [None, "x", -1, 2, 1e400, "NaN", [], {}, True, 0.5, "(on a)", 1e-320, -0.0]
SEARCH_CODES = {0, 11, 12, 23, 31, 34}
GROUND_CODES = {0, 31, 34}
VALIDATE_CODES = {0, 1, 31, 34}
PDDL_NESTING, JSON_NESTING = 100, 32  # the documented limits (docs/pddl.md, docs/belief.md)


@dataclass
class Case:
    """One input: the command line, the exits it may give, the files written for it.

    ``same_as``: the command line of the unedited input, when the edit keeps the meaning
    (a byte-order mark, CRLF): both must give the same exit code.
    """

    argv: list[str]
    allowed: set[int]
    inputs: list[Path]
    same_as: list[str] | None = None


def run(argv: list[str]) -> tuple[int, str, str]:
    """The exit code, stdout and stderr of one command line."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = probplan(argv)
    return code, out.getvalue(), err.getvalue()


def edit_text(rng: random.Random, text: str) -> str:
    start = rng.randrange(len(text) + 1)
    end = min(len(text), start + rng.randrange(1, 40))
    kind = rng.randrange(6)
    if kind == 0:
        return text[:start] + text[end:]
    if kind == 1:
        return text[:start] + " " + rng.choice(NOISE) + " " + text[start:]
    if kind == 2:
        return text[:start]
    if kind == 3:
        words = text.split()
        if len(words) > 2:
            a, b = rng.randrange(len(words)), rng.randrange(len(words))
            words[a] = words[b]
        return " ".join(words)
    if kind == 4:
        return text[:start] + " " + rng.choice(NOISE) + " " + rng.choice(NOISE) + text[end:]
    return text.replace("(", "", 1) if rng.random() < 0.5 else text + ")"


# --- the good inputs ---------------------------------------------------------------------


def benchmark_pair(rng: random.Random) -> tuple[Path, Path]:
    """A copied benchmark's domain file and one of its problems."""
    folder = rng.choice(sorted(p for p in BENCHMARKS.iterdir() if p.is_dir()))
    problem = rng.choice(sorted(p for p in folder.glob("*.pddl") if "domain" not in p.name))
    domain = folder / "domain.pddl"
    if not domain.exists():  # psr-small: one domain file per problem
        domain = folder / f"{problem.stem.split('-')[0]}-domain.pddl"
    return domain, problem


def json_problem(rng: random.Random) -> tuple[Path, Path]:
    """A probabilistic problem of domains/ and its domain file."""
    problem = rng.choice(sorted(DOMAINS.glob("*/*.json")))
    return problem.parent / "domain.pddl", problem


_plans: dict[tuple[Path, Path], list[str]] = {}


def found_plans(work: Path) -> dict[tuple[Path, Path], list[str]]:
    """Plans the planner finds for the smallest problem of six benchmarks (solved once)."""
    if not _plans:
        for name in ("blocks", "gripper", "miconic", "assembly", "philosophers", "schedule"):
            folder = BENCHMARKS / name
            problem = min(p for p in folder.glob("*.pddl") if p.name != "domain.pddl")
            plan_file = work / "found.plan"
            run(
                ["solve", str(folder / "domain.pddl"), str(problem), "--quiet", "--plan-file", str(plan_file)]
            )
            _plans[folder / "domain.pddl", problem] = plan_file.read_text().splitlines()
    return _plans


def pddl_command(rng: random.Random, domain: Path, problem: Path) -> tuple[list[str], set[int]]:
    if rng.random() < 0.5:
        return ["ground", str(domain), str(problem), "--quiet"], GROUND_CODES
    return ["solve", str(domain), str(problem), "--quiet", "--time-limit", "3"], SEARCH_CODES


def json_command(rng: random.Random, domain: Path, problem: Path) -> tuple[list[str], set[int]]:
    options = rng.choice(
        [["solve", "--time-limit", "3"], ["solve", "--discretize", "0.5", "--time-limit", "3"], ["ground"]]
    )
    return [options[0], str(domain), str(problem), "--quiet", *options[1:]], SEARCH_CODES


# --- the original kinds ------------------------------------------------------------------


def pddl_case(rng: random.Random, work: Path) -> Case:
    domain, problem = benchmark_pair(rng)
    texts = [domain.read_text("latin-1"), problem.read_text("latin-1")]
    for _ in range(rng.randrange(1, 4)):
        which = rng.randrange(2)
        texts[which] = edit_text(rng, texts[which])
    paths = [work / "domain.pddl", work / "problem.pddl"]
    for path, text in zip(paths, texts, strict=True):
        path.write_text(text, encoding="utf-8")
    argv, allowed = pddl_command(rng, *paths)
    return Case(argv, allowed, paths)


def edit_problem(rng: random.Random, problem: dict) -> dict:
    kind = rng.randrange(6)
    sections = [s for s in ("init", "goal", "objects") if isinstance(problem.get(s), dict) and problem[s]]
    if kind == 0 and problem:
        problem.pop(rng.choice(list(problem)))
    elif kind == 1:
        problem[rng.choice([*problem, "extra"])] = rng.choice(VALUES)
    elif kind == 2 and sections:
        section = problem[rng.choice(sections)]
        key = rng.choice(list(section))
        if rng.random() < 0.5:
            section[key] = rng.choice(VALUES)
        else:
            section[key.replace(")", " z)")] = section.pop(key)
    elif kind == 3 and sections:
        atom = rng.choice(["(foo)", "(on a)", "(on zz a)", "on a b", "(clear)", "()", "(ontable A)"])
        problem[rng.choice(sections)][atom] = rng.random()
    elif kind == 4:
        problem["domain"] = rng.choice(["other", 3, None, "BLOCKSWORLD"])
    return problem


def json_case(rng: random.Random, work: Path) -> Case:
    domain, problem_file = json_problem(rng)
    problem = json.loads(problem_file.read_text())
    for _ in range(rng.randrange(1, 4)):
        problem = edit_problem(rng, problem)
    text = json.dumps(problem)
    if rng.random() < 0.1:
        text = text[: rng.randrange(1, 60)]
    path = work / "problem.json"
    path.write_text(text)
    argv, allowed = json_command(rng, domain, path)
    return Case(argv, allowed, [path])


def plan_case(rng: random.Random, work: Path) -> Case:
    (domain, problem), lines = rng.choice(list(found_plans(work).items()))
    lines = list(lines)
    kind = rng.randrange(4)
    if kind == 0 and lines:
        lines.pop(rng.randrange(len(lines)))
    elif kind == 1 and len(lines) > 1:
        a, b = rng.randrange(len(lines)), rng.randrange(len(lines))
        lines[a], lines[b] = lines[b], lines[a]
    elif kind == 2:
        lines.insert(rng.randrange(len(lines) + 1), rng.choice(["(", ")", "(noop)", "a b", "\x00", "0.000:"]))
    elif lines:
        line = rng.randrange(len(lines))
        lines[line] = edit_text(rng, lines[line])
    path = work / "plan.txt"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return Case(["validate", str(domain), str(problem), str(path)], VALIDATE_CODES, [path])


# --- deep nesting ------------------------------------------------------------------------


def balanced_end(text: str, start: int) -> int:
    """The end of the expression that starts at ``start`` (a parenthesised one, or a word)."""
    if text[start] != "(":
        match = re.compile(r"[^\s()]*").match(text, start)
        return match.end() if match else start
    depth = 0
    for at in range(start, len(text)):
        depth += {"(": 1, ")": -1}.get(text[at], 0)
        if depth == 0:
            return at + 1
    return len(text)


def nesting_depth(rng: random.Random, limit: int, most: int) -> int:
    """Levels around ``limit``: well within, at it, just past, far past (up to ``most``)."""
    return rng.choice(
        [
            rng.randrange(1, limit // 2),
            limit - 10,
            limit,
            limit + 1,
            rng.randrange(limit, 10 * limit),
            rng.randrange(10 * limit, most),
        ]
    )


def wrap_pddl(rng: random.Random, text: str, keyword: str, levels: int) -> str | None:
    """The expression after one ``keyword`` of ``text`` inside ``levels`` connectives."""
    places = [m.end() for m in re.finditer(re.escape(keyword) + r"\s*(?=\S)", text)]
    if not places:
        return None
    start = rng.choice(places)
    end = balanced_end(text, start)
    pairs = levels // 2 if keyword == ":goal" or keyword == ":precondition" else 0
    if pairs and rng.random() < 0.5:  # (not (not x)) keeps the meaning
        head, tail = "(not " * (2 * pairs), ")" * (2 * pairs)
    else:
        head, tail = "(and " * levels, ")" * levels
    return text[:start] + head + text[start:end] + tail + text[end:]


def nest_case(rng: random.Random, work: Path) -> Case:
    if rng.random() < 0.5:
        domain, problem = benchmark_pair(rng)
        texts = {"domain": domain.read_text("latin-1"), "problem": problem.read_text("latin-1")}
        keyword = rng.choice([":goal", ":precondition", ":effect"])
        which = "problem" if keyword == ":goal" else "domain"
        levels = nesting_depth(rng, PDDL_NESTING, 30_000)
        wrapped = wrap_pddl(rng, texts[which], keyword, levels)
        if wrapped is not None:
            texts[which] = wrapped
        paths = {name: work / f"{name}.pddl" for name in texts}
        for name, path in paths.items():
            path.write_text(texts[name], encoding="utf-8")
        # a (not (not ..)) or (and ..) changes no answer: within the limit ground's exit stays
        argv = ["ground", str(paths["domain"]), str(paths["problem"]), "--quiet"]
        same = levels + 10 < PDDL_NESTING and wrapped is not None
        return Case(
            argv,
            GROUND_CODES,
            [paths[which]],
            ["ground", str(domain), str(problem), "--quiet"] if same else None,
        )
    domain, problem_file = json_problem(rng)
    problem = json.loads(problem_file.read_text())
    levels = nesting_depth(rng, JSON_NESTING, 50_000)
    places = [(problem, key) for key in problem] + [
        (problem[s], key)
        for s in ("init", "goal", "objects")
        if isinstance(problem.get(s), dict)
        for key in problem[s]
    ]
    holder, key = rng.choice(places)
    inner = json.dumps(holder[key])
    holder[key] = "@nest@"
    if rng.random() < 0.5:
        nested = "[" * levels + inner + "]" * levels
    else:
        nested = '{"a": ' * levels + inner + "}" * levels
    text = json.dumps(problem).replace('"@nest@"', nested, 1)
    if rng.random() < 0.2:  # the whole problem inside arrays
        text = "[" * levels + text + "]" * levels
    path = work / "problem.json"
    path.write_text(text)
    argv, allowed = json_command(rng, domain, path)
    return Case(argv, allowed, [path])


# --- huge names and files ----------------------------------------------------------------


def pad(rng: random.Random, text: str, size: int, comment: str) -> str:
    """``text`` with about ``size`` characters of comments or blank space at a line end."""
    lines = text.split("\n")
    at = rng.randrange(len(lines) + 1)
    filler = rng.choice(
        [f"{comment} {'x' * 70}\n" * (size // 73), " " * size, "\n" * size, "\t \n" * (size // 3)]
    )
    return "\n".join(lines[:at]) + "\n" + filler + "\n".join(lines[at:])


def huge_case(rng: random.Random, work: Path) -> Case:
    kind = rng.choice(["name", "objects", "pad", "json-name", "json-pad", "json-entries", "plan-pad"])
    size = rng.choice([1_000, 10_000, 100_000])
    megabytes = rng.choice([500_000, 1_000_000, 3_000_000])
    if kind == "plan-pad":
        (domain, problem), lines = rng.choice(list(found_plans(work).items()))
        plan = work / "plan.txt"
        plan.write_text(pad(rng, "\n".join(lines) + "\n", megabytes, ";"))
        return Case(["validate", str(domain), str(problem), str(plan)], VALIDATE_CODES, [plan])
    if kind.startswith("json"):
        domain, problem_file = json_problem(rng)
        text = problem_file.read_text()
        if kind == "json-name":
            names = sorted(set(re.findall(r"[a-z][\w-]*", text)))
            name = rng.choice(names)
            long = name + "x" * size
            text = re.sub(rf"\b{re.escape(name)}\b", long, text, count=rng.choice([0, 1]))
        elif kind == "json-pad":
            text = pad(rng, text, megabytes, "")
        else:
            problem = json.loads(text)
            section = rng.choice(["init", "goal", "objects"])
            entries = {f"(junk o{i})": 0.5 for i in range(rng.randrange(1_000, 20_000))}
            problem[section] = (
                {**(problem.get(section) or {}), **entries}
                if isinstance(problem.get(section), dict)
                else entries
            )
            text = json.dumps(problem)
        path = work / "problem.json"
        path.write_text(text)
        argv, allowed = json_command(rng, domain, path)
        return Case(argv, allowed, [path])
    domain, problem = benchmark_pair(rng)
    texts = {"domain": domain.read_text("latin-1"), "problem": problem.read_text("latin-1")}
    which = rng.choice(["domain", "problem"])
    if kind == "name":
        names = sorted(
            set(re.findall(r"(?<![?:\w-])[a-z][\w-]*", texts[which].lower()))
            - {"define", "and", "not", "domain", "problem", "either", "object"}
        )
        name = rng.choice(names)
        long = name + "x" * size
        count = rng.choice([0, 1])  # everywhere (keeps the meaning), or once
        for key in ("domain", "problem") if count == 0 else (which,):
            texts[key] = re.sub(
                rf"(?<![?:\w-]){re.escape(name)}(?![\w-])", long, texts[key], count=count, flags=re.I
            )
    elif kind == "objects":
        which = "problem"
        extra = " ".join(f"junk{i}" for i in range(rng.randrange(1_000, 5_000)))
        texts[which], found = re.subn(r"\(:objects", f"(:objects {extra} ", texts[which], count=1, flags=re.I)
        if not found:
            texts[which] = re.sub(
                r"\(:init", f"(:objects {extra})\n(:init", texts[which], count=1, flags=re.I
            )
    else:
        texts[which] = pad(rng, texts[which], megabytes, ";")
    paths = {name: work / f"{name}.pddl" for name in texts}
    for name, path in paths.items():
        path.write_text(texts[name], encoding="utf-8")
    if kind == "objects":  # an empty plan: the goal checked in the initial state
        plan = work / "plan.txt"
        plan.write_text("")
        return Case(
            ["validate", str(paths["domain"]), str(paths["problem"]), str(plan)],
            VALIDATE_CODES,
            list(paths.values()),
        )
    argv, allowed = pddl_command(rng, paths["domain"], paths["problem"])
    return Case(argv, allowed, list(paths.values()))


# --- encodings and truncation ------------------------------------------------------------


def some_input(
    rng: random.Random, work: Path
) -> tuple[str, Path, Callable[[Path], tuple[list[str], set[int]]]]:
    """The text of one good input, the file it is to be written to and its command line
    (given the written file); the command is deterministic (no time limit)."""
    which = rng.choice(["domain", "problem", "json", "plan"])
    if which == "json":
        domain, problem = json_problem(rng)
        return (
            problem.read_text(),
            work / "problem.json",
            lambda path: (["ground", str(domain), str(path), "--quiet"], GROUND_CODES),
        )
    if which == "plan":
        (domain, problem), lines = rng.choice(list(found_plans(work).items()))
        return (
            "\n".join(lines) + "\n",
            work / "plan.txt",
            lambda path: (["validate", str(domain), str(problem), str(path)], VALIDATE_CODES),
        )
    domain, problem = benchmark_pair(rng)
    if which == "domain":
        return (
            domain.read_text("latin-1"),
            work / "domain.pddl",
            lambda path: (["ground", str(path), str(problem), "--quiet"], GROUND_CODES),
        )
    return (
        problem.read_text("latin-1"),
        work / "problem.pddl",
        lambda path: (["ground", str(domain), str(path), "--quiet"], GROUND_CODES),
    )


LOSSLESS = {"utf-8-bom", "utf-16-bom", "crlf", "cr"}


def encode(rng: random.Random, text: str, how: str) -> bytes:
    """``text`` in the bytes of one encoding edit."""
    at = rng.randrange(len(text) + 1)
    if how == "utf-8-bom":
        return codecs.BOM_UTF8 + text.encode()
    if how == "utf-16-bom":
        return text.encode("utf-16")
    if how == "utf-16":
        return text.encode(rng.choice(["utf-16-le", "utf-16-be"]))
    if how == "latin-1":
        return (text[:at] + rng.choice(["é", "ÿ", "\xa0", "Ü", "; café\n"]) + text[at:]).encode(
            "latin-1", "replace"
        )
    if how == "crlf":
        return text.replace("\n", "\r\n").encode()
    if how == "cr":
        return text.replace("\n", "\r").encode()
    if how == "nul":
        return (text[:at] + "\x00" * rng.randrange(1, 4) + text[at:]).encode()
    bad = rng.choice([b"\xc3", b"\xff\xfe", b"\xed\xa0\x80", b"\x80", b"\xf4\x90\x80\x80", b"\xc0\xaf"])
    data = text.encode()
    at = rng.randrange(len(data) + 1)
    return data[:at] + bad + data[at:]


def encoding_case(rng: random.Random, work: Path) -> Case:
    text, path, command = some_input(rng, work)
    how = rng.choice(["utf-8-bom", "utf-16-bom", "utf-16", "latin-1", "crlf", "cr", "nul", "invalid-utf-8"])
    path.write_bytes(encode(rng, text, how))
    argv, allowed = command(path)
    same_as = None
    if how in LOSSLESS:
        original = work / f"original{path.suffix}"
        original.write_text(text, encoding="utf-8")
        same_as = command(original)[0]
    return Case(argv, allowed, [path], same_as)


CUTS = {  # where in the bytes a cut falls: mid-token, mid-string, ... (the cut is inside the match)
    "token": rb"[A-Za-z][\w-]+",
    "string": rb'"[^"\n]+"',
    "number": rb"\d+(\.\d+)?",
    "parenthesis": rb"\(",
    "comment": rb";[^\n]+",
    "crlf": rb"\r\n",
    "character": rb"[\xc0-\xff][\x80-\xbf]+",
}


def truncate_case(rng: random.Random, work: Path) -> Case:
    text, path, command = some_input(rng, work)
    where = rng.choice([*CUTS, "bom"])
    if where == "bom":
        bom = rng.choice([codecs.BOM_UTF8, codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE])
        codec = {
            codecs.BOM_UTF8: "utf-8",
            codecs.BOM_UTF16_LE: "utf-16-le",
            codecs.BOM_UTF16_BE: "utf-16-be",
        }[bom]
        data = bom + text.encode(codec)
        data = data[: len(bom) + rng.choice([0, 1, 2, 3, rng.randrange(len(data) - len(bom) + 1)])]
    else:
        if where == "crlf":
            text = text.replace("\n", "\r\n")
        elif where == "character":
            at = rng.randrange(len(text) + 1)
            text = text[:at] + rng.choice(["é", "€", "𝄞"]) + text[at:]
        data = text.encode()
        spans = [m.span() for m in re.finditer(CUTS[where], data)]
        if spans:
            start, end = rng.choice(spans)
            data = data[: rng.randrange(start + 1, end)] if end - start > 1 else data[: start + 1]
        else:
            data = data[: rng.randrange(len(data) + 1)]
    path.write_bytes(data)
    argv, allowed = command(path)
    return Case(argv, allowed, [path])


CASES: dict[str, Callable[[random.Random, Path], Case]] = {
    "pddl": pddl_case,
    "json": json_case,
    "plan": plan_case,
    "nest": nest_case,
    "huge": huge_case,
    "encoding": encoding_case,
    "truncate": truncate_case,
}


# CPU seconds (wall time on a shared machine says little): no input of these sizes takes
# that long unless some step is quadratic (the 3 MB plan file: 3 s)
SLOW = 30
_originals: dict[tuple[str, ...], int] = {}


def original_exit(argv: list[str]) -> int:
    """The exit code of an unedited input's command line (each distinct file content run once)."""
    key = tuple(argv) + tuple(Path(arg).read_text("latin-1") for arg in argv if Path(arg).is_file())
    if key not in _originals:
        _originals[key] = run(argv)[0]
    return _originals[key]


FAILURE_STATUS = {31: "input-error", 34: "unsupported"}


def json_breach(case: Case, code: int, out: str) -> str | None:
    """What in the stdout of a ``--json`` run breaks the contract: it is one JSON object,
    and an input error's has its status and the location in an edited file."""
    try:
        reply = json.loads(out)
    except ValueError:
        return "--json printed no JSON object"
    if not isinstance(reply, dict):
        return "--json printed no JSON object"
    if code in FAILURE_STATUS:
        where = reply.get("location") or {}
        if reply.get("status") != FAILURE_STATUS[code] or where.get("file") not in map(str, case.inputs):
            return f"--json: status {reply.get('status')!r} at {where or None} for exit {code}"
    return None


def breach(case: Case, code: int, out: str, err: str, seconds: float) -> str | None:
    """What in one run breaks the contract, or None."""
    if seconds > SLOW:
        return f"took {seconds:.0f} s of CPU"
    if code == EXIT_INTERNAL_ERROR:
        return "internal error"
    if code not in case.allowed:
        return f"exit {code} not in {sorted(case.allowed)}"
    if "Traceback" in err:
        return "a traceback"
    # an input error names the edited file with line and column (or the file it read: a
    # domain given to a problem's command)
    names = "|".join(re.escape(str(path)) for path in case.inputs)
    if code in (31, 34) and not re.match(rf"({names}):\d+:\d+: ", err):
        return "no file:line:column"
    if case.same_as is not None:
        expected = original_exit(case.same_as)
        if expected != code:
            return f"exit {code} where the unedited input gives {expected}"
    return json_breach(case, code, out) if "--json" in case.argv else None


# how often a kind is drawn: a ``huge`` input costs about ten times another (0.2 s), and
# at the same weight would take half of a long run
WEIGHTS = {"huge": 0.2}


def summary(runs: dict[str, int], breaks: int, internal: int) -> str:
    return (
        f"{sum(runs.values())} inputs ("
        + ", ".join(f"{kind} {n}" for kind, n in runs.items())
        + f"); {breaks} contract breaks, of which {internal} internal errors (exit 35)"
    )


def fuzz(
    kinds: list[str], seed: int, count: int | None, seconds: float | None, out: Path
) -> tuple[dict[str, int], int, int]:
    """Run inputs until ``count`` or ``seconds``; the inputs per kind, breaks, internal errors."""
    rng = random.Random(seed)
    work = out / "work"
    work.mkdir(parents=True, exist_ok=True)
    runs = dict.fromkeys(kinds, 0)
    breaks = internal = 0
    deadline = time.monotonic() + seconds if seconds is not None else None
    while (count is None or sum(runs.values()) < count) and (deadline is None or time.monotonic() < deadline):
        kind = rng.choices(kinds, [WEIGHTS.get(kind, 1) for kind in kinds])[0]
        case = CASES[kind](rng, work)
        cpu = time.process_time()
        if rng.random() < 0.2:  # every exit prints one JSON object
            case.argv.append("--json")
        code, stdout, err = run(case.argv)
        runs[kind] += 1
        if sum(runs.values()) % 5_000 == 0:  # a long run shows how far it got
            print(f"seed {seed}: {summary(runs, breaks, internal)}", flush=True)
        problem = breach(case, code, stdout, err, time.process_time() - cpu)
        if problem is None:
            continue
        breaks += 1
        internal += code == EXIT_INTERNAL_ERROR
        keep = out / f"failure-{breaks}"
        keep.mkdir(exist_ok=True)
        for path in case.inputs:
            (keep / path.name).write_bytes(path.read_bytes())
        print(
            f"{kind}: {problem}: exit {code}: probplan {' '.join(case.argv)}\n"
            f"  {err.strip()[-400:]}\n  inputs in {keep}",
            flush=True,
        )
    return runs, breaks, internal


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, help="stop after this long (default 60 without --count)")
    parser.add_argument("--count", type=int, help="stop after this many inputs")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--kinds", nargs="+", choices=list(CASES), default=list(CASES))
    parser.add_argument("--out", type=Path, default=Path("fuzz-failures"))
    parser.add_argument(
        "--jobs", type=int, default=1, help="processes, seeds SEED, SEED+1, ...; the count split"
    )
    args = parser.parse_args()
    seconds = 60 if args.seconds is None and args.count is None else args.seconds
    started = time.monotonic()
    if args.jobs == 1:
        runs, breaks, internal = fuzz(args.kinds, args.seed, args.count, seconds, args.out)
    else:
        shares = (
            [None] * args.jobs
            if args.count is None
            else [args.count // args.jobs + (job < args.count % args.jobs) for job in range(args.jobs)]
        )
        with multiprocessing.Pool(args.jobs) as pool:
            results = pool.starmap(
                fuzz,
                [
                    (args.kinds, args.seed + job, shares[job], seconds, args.out / f"job{job}")
                    for job in range(args.jobs)
                ],
            )
        runs = {kind: sum(result[0][kind] for result in results) for kind in args.kinds}
        breaks, internal = sum(result[1] for result in results), sum(result[2] for result in results)
    print(f"{summary(runs, breaks, internal)}, in {time.monotonic() - started:.0f} s")
    return 1 if breaks else 0


if __name__ == "__main__":
    sys.exit(main())
