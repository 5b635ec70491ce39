"""Probabilistic problems in JSON: load, check against the domain, ground to a belief problem.

The format is a contract (docs/belief.md, "JSON problems"): ``objects`` (name → type, or a
list of names for an untyped domain), ``init`` (ground atom → probability that it is true; unlisted
atoms are false), ``goal`` (ground atom → target probability; unlisted atoms are free), and
optionally ``problem`` (a name) and ``domain`` (which must match the domain file).

Every mistake is an :class:`InputError` (exit 31) at the file, line and column of the key or
value at fault, naming the key and what was expected.  ``json`` finds syntax errors; a small
walker over the (then known to be valid) text recovers where each key and value starts,
which ``json`` does not report, and sees duplicate keys, which ``json`` silently merges.

Grounding builds a syntax-tree problem whose initial state is every atom with p > 0 (relaxed
reachability from the atoms that are possibly true) and marks the atoms with 0 < p < 1 as
uncertain, so that grounding never takes them for static truths; a goal atom the task lacks
never changes and keeps its initial probability (see :func:`ground_json_problem`).
"""

from __future__ import annotations

import bisect
import dataclasses
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from probplan.belief.goal import WANTED_TRUE_FROM, GoalDistribution
from probplan.errors import InputError, SourceLocation, source_context
from probplan.pddl import syntax as ast
from probplan.pddl.check import did_you_mean
from probplan.task import Task

if TYPE_CHECKING:  # the grounder is imported when a problem is grounded
    from probplan.ground import GroundingStatistics

SECTIONS = ("problem", "domain", "objects", "init", "goal")
REQUIRED_SECTIONS = ("objects", "init", "goal")
# The format nests three deep (the problem, a section, a list of object names); anything
# deeper is a mistake, and the walker below is recursive, so it stops here with the location
# rather than at Python's recursion limit (json.loads itself stops near 1000 levels).
MAX_JSON_DEPTH = 32

_NAME = re.compile(r"[a-z][a-z0-9_\-]*\Z")
_ATOM = re.compile(r"\(\s*([^\s()]+)((?:\s+[^\s()]+)*)\s*\)\Z")


@dataclass(frozen=True)
class ProbabilisticAtom:
    atom: ast.Atom  # ground: its args are Constants
    probability: float

    @property
    def text(self) -> str:
        """The atom as the format writes it, ``(on a b)``."""
        return str(self.atom)


@dataclass(frozen=True)
class ProbabilisticProblem:
    """A checked JSON problem: the objects, and probabilities on ground atoms."""

    name: str
    domain_name: str
    objects: tuple[ast.TypedName, ...]
    init: tuple[ProbabilisticAtom, ...]
    goal: tuple[ProbabilisticAtom, ...]
    has_costs: bool = False  # the domain declares (total-cost): minimise it, as PDDL would
    file: str = "<problem>"

    @property
    def is_crisp(self) -> bool:
        """All probabilities are 0 or 1: the problem is classical (docs/belief.md)."""
        return all(a.probability in (0.0, 1.0) for a in self.init + self.goal)

    def object_types(self, domain: ast.Domain) -> dict[str, tuple[str, ...]]:
        """Every object's types, the domain's constants included."""
        return {c.name: c.types for c in domain.constants} | {o.name: o.types for o in self.objects}

    def uncertain(self) -> tuple[ast.Atom, ...]:
        """The initial atoms whose truth is unknown (0 < p < 1): kept as atoms by grounding."""
        return tuple(a.atom for a in self.init if 0.0 < a.probability < 1.0)

    def classical(self, threshold: float | None = None) -> ast.Problem:
        """The syntax-tree problem: exact for a crisp problem, or the paper's SP discretisation.

        Without a threshold the initial state holds every possibly true atom (p > 0) and the
        goal asks each goal atom for its wanted value (true iff t ≥ 0.5; false ones as
        negative literals): for a crisp problem this is the problem itself.  With T (SP),
        the thresholded belief is a state, an atom true iff p ≥ T, and so is the thresholded
        goal distribution; as in the paper, the goal is that state's true atoms, the
        conjunction of the goal atoms with t ≥ T.
        """
        if threshold is None:
            init = tuple(a.atom for a in self.init if a.probability > 0.0)
            goal = tuple(a.atom if a.probability >= WANTED_TRUE_FROM else ast.Not(a.atom) for a in self.goal)
        else:
            init = tuple(a.atom for a in self.init if a.probability >= threshold)
            goal = tuple(a.atom for a in self.goal if a.probability >= threshold)
        return ast.Problem(
            name=self.name,
            domain_name=self.domain_name,
            objects=self.objects,
            init=init,
            goal=ast.And(goal),
            metric=ast.Metric() if self.has_costs else None,
            file=self.file,
        )


@dataclass(frozen=True, eq=False)
class BeliefProblem:
    """A grounded probabilistic problem: the task, the initial belief, the goal distribution."""

    task: Task
    initial: np.ndarray  # float64 P(atom) per basic atom of the task
    goal: GoalDistribution
    is_crisp: bool


def load_json_problem(path: str | Path, domain: ast.Domain) -> ProbabilisticProblem:
    """Read and check a JSON problem file against ``domain`` (errors at file:line:column)."""
    from probplan.pddl.parser import read_source

    return parse_json_problem(read_source(str(path), "problem"), str(path), domain)


def parse_json_problem(text: str, file: str, domain: ast.Domain) -> ProbabilisticProblem:
    """Check JSON problem text against ``domain``; ``file`` is what errors name."""
    text = text.removeprefix("\ufeff")  # a byte-order mark: editors count no column for it
    try:
        json.loads(text)
    except json.JSONDecodeError as error:
        location = SourceLocation(file, error.lineno, error.colno)
        hint = ""
        if text.lstrip()[:1] in ("(", ";"):
            hint = " (this looks like a PDDL problem; a JSON problem is an object {...}, docs/belief.md)"
        raise InputError(
            f"invalid JSON: {error.msg}{hint}", location, source_context(text, error.lineno, error.colno)
        ) from None
    except (RecursionError, ValueError):  # too deep, or an integer too long: the walker says where
        pass
    return _Checker(text, file, domain).problem(_Walker(text, file).document())


def ground_json_problem(
    domain: ast.Domain,
    problem: ProbabilisticProblem,
    *,
    prune_irrelevant: bool = True,
    statistics: GroundingStatistics | None = None,
) -> BeliefProblem:
    """Ground with relaxed reachability from the possibly true atoms.

    A crisp problem is grounded exactly as its classical problem would be (relevance
    pruning included), so that the belief planner and the discrete one search the same
    task.  A soft goal is not a conjunction the plan must make true: every goal atom
    matters on its own, even when the goal's wanted values can never hold together (an
    SGN goal may be contradictory), so relevance to the conjunction would prune the
    actions that bring the belief closest; soft problems keep every reachable action.
    Without ``prune_irrelevant`` every action that can ever be applicable stays in the
    task, which is what attempting a given plan needs (an absent action has applicability 0).
    ``statistics`` receives the grounder's counters, as :func:`probplan.ground.ground`'s do.
    """
    from probplan.ground import ground

    classical = problem.classical()
    crisp = problem.is_crisp
    task = ground(
        domain,
        classical if crisp else dataclasses.replace(classical, goal=ast.TRUE),
        uncertain=problem.uncertain(),
        prune_irrelevant=prune_irrelevant and crisp,
        statistics=statistics,
        # a soft initial state is a belief: the invariants of the real state are the laws
        # the actions keep, whether or not every possibly true atom satisfies them
        assume_invariants=not crisp,
    )
    return belief_problem(task, problem)


def belief_problem(task: Task, problem: ProbabilisticProblem) -> BeliefProblem:
    """The initial belief and goal distribution of ``problem`` over the atoms of ``task``."""
    init = {a.text: a.probability for a in problem.init}
    initial = np.array([init.get(text, 0.0) for text in task.atoms[: task.num_basic]])
    index = task.atom_index
    goal_atoms = tuple(a.text for a in problem.goal)
    goal = GoalDistribution(
        atoms=goal_atoms,
        index=np.array([index.get(t, -1) for t in goal_atoms], dtype=np.int64),
        # absent from the task means never changed: it keeps its initial probability
        constant=np.array([init.get(t, 0.0) for t in goal_atoms], dtype=np.float64),
        target=np.array([a.probability for a in problem.goal], dtype=np.float64),
    )
    return BeliefProblem(task, initial, goal, problem.is_crisp)


def fits(domain: ast.Domain, types: tuple[str, ...], wanted: tuple[str, ...]) -> bool:
    """Whether an object of ``types`` may fill a parameter of type ``wanted`` (either-types)."""
    parents = {t.name: t.parents for t in domain.types}
    frontier, seen = list(types), set()
    while frontier:
        current = frontier.pop()
        if current in wanted or ast.OBJECT_TYPE in wanted:
            return True
        if current not in seen:
            seen.add(current)
            frontier.extend(parents.get(current, ()))
    return False


# --- where things are in the text ----------------------------------------------------


@dataclass(frozen=True)
class _Value:
    """A JSON value with where it starts; objects keep their keys' order and duplicates."""

    data: Any  # a scalar, list[_Value], or list[tuple[str, SourceLocation, _Value]]
    kind: str  # "object", "array", "string", "number", "literal"
    location: SourceLocation


# no leading ``\s*``: finditer steps over blank space one character at a time, where a
# ``\s*`` that fails at the end of the text would rescan the rest of it from every blank
_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|[{}\[\],:]|[^\s{}\[\],:"]+')


class _Walker:
    """Reads text that ``json`` accepted, keeping every key's and value's position."""

    def __init__(self, text: str, file: str) -> None:
        self.text = text
        self.file = file
        self.tokens = [(m.group(), m.start()) for m in _TOKEN.finditer(text)]
        self.line_starts = [0] + [m.end() for m in re.finditer("\n", text)]
        self.next = 0

    def document(self) -> _Value:
        return self._value(1)

    def _where(self, offset: int) -> SourceLocation:
        line = bisect.bisect_right(self.line_starts, offset)
        return SourceLocation(self.file, line, offset - self.line_starts[line - 1] + 1)

    def _take(self) -> tuple[str, SourceLocation]:
        token, offset = self.tokens[self.next]
        self.next += 1
        return token, self._where(offset)

    def _value(self, depth: int) -> _Value:
        token, where = self._take()
        if token in ("{", "[") and depth > MAX_JSON_DEPTH:
            raise InputError(
                f"JSON nested more than {MAX_JSON_DEPTH} levels deep; a problem is an object "
                "of sections, each an object or a list of names (docs/belief.md)",
                where,
                source_context(self.text, where.line, where.column),
            )
        if token == "{":
            members: list[tuple[str, SourceLocation, _Value]] = []
            while self.tokens[self.next][0] != "}":
                key, key_where = self._take()
                self._take()  # ":"
                members.append((json.loads(key), key_where, self._value(depth + 1)))
                if self.tokens[self.next][0] == ",":
                    self._take()
            self._take()
            return _Value(members, "object", where)
        if token == "[":
            items: list[_Value] = []
            while self.tokens[self.next][0] != "]":
                items.append(self._value(depth + 1))
                if self.tokens[self.next][0] == ",":
                    self._take()
            self._take()
            return _Value(items, "array", where)
        if token.startswith('"'):
            return _Value(json.loads(token), "string", where)
        if token in ("true", "false", "null"):
            return _Value(json.loads(token), "literal", where)
        try:
            return _Value(json.loads(token), "number", where)
        except ValueError:  # CPython converts integers of at most 4300 digits
            raise InputError(
                f"a number of {len(token)} characters is too long to read; a probability is a "
                "number in [0, 1]",
                where,
                source_context(self.text, where.line, where.column),
            ) from None


# --- checking against the domain -----------------------------------------------------

_KIND_NAMES = {
    "object": "an object {...}",
    "array": "a list [...]",
    "string": "a string",
    "number": "a number",
}


def _found(value: _Value) -> str:
    return json.dumps(value.data) if value.kind == "literal" else _KIND_NAMES[value.kind]


class _Checker:
    def __init__(self, text: str, file: str, domain: ast.Domain) -> None:
        self.text = text
        self.file = file
        self.domain = domain
        self.predicates = {p.name: p for p in domain.predicates}
        self.derived = {d.predicate for d in domain.derived}
        # a parent named only after "-" is a type too
        self.types = {p for t in domain.types for p in (t.name, *t.parents)} - {ast.OBJECT_TYPE}
        self.objects: dict[str, tuple[str, ...]] = {c.name: c.types for c in domain.constants}

    def error(self, message: str, where: SourceLocation) -> InputError:
        return InputError(message, where, source_context(self.text, where.line, where.column))

    def problem(self, root: _Value) -> ProbabilisticProblem:
        if root.kind != "object":
            raise self.error(
                f"a JSON problem is an object with the sections {', '.join(SECTIONS)}; found {_found(root)}",
                root.location,
            )
        sections: dict[str, _Value] = {}
        for key, where, value in self._members(root, "the problem"):
            if key not in SECTIONS:
                expected = ", ".join(SECTIONS)
                raise self.error(
                    f"unknown section {key!r}{did_you_mean(key, SECTIONS)}; expected one of: {expected}",
                    where,
                )
            sections[key] = value
        for key in REQUIRED_SECTIONS:
            if key not in sections:
                raise self.error(f"missing section {key!r}", root.location)
        domain_name = self._domain_name(sections.get("domain"))
        name = self._problem_name(sections.get("problem"))
        objects = self._objects(sections["objects"])
        init = self._atoms(sections["init"], "init")
        goal = self._atoms(sections["goal"], "goal")
        has_costs = any(f.name == ast.TOTAL_COST for f in self.domain.functions)
        return ProbabilisticProblem(name, domain_name, objects, init, goal, has_costs, self.file)

    def _members(self, value: _Value, what: str) -> list[tuple[str, SourceLocation, _Value]]:
        seen: set[str] = set()
        for key, where, _ in value.data:
            if key in seen:
                raise self.error(f"{what}: duplicate key {key!r}", where)
            seen.add(key)
        return value.data

    def _expect(self, value: _Value, kind: str, what: str) -> None:
        if value.kind != kind:
            raise self.error(
                f"{what}: expected {_KIND_NAMES[kind]}, found {_found(value)}",
                value.location,
            )

    def _domain_name(self, value: _Value | None) -> str:
        if value is None:
            return self.domain.name
        self._expect(value, "string", "domain")
        if value.data.lower() != self.domain.name:
            raise self.error(
                f"domain: the problem is for domain {value.data!r}, but the domain file "
                f"defines {self.domain.name!r}",
                value.location,
            )
        return self.domain.name

    def _problem_name(self, value: _Value | None) -> str:
        if value is None:
            return Path(self.file).stem.lower()
        self._expect(value, "string", "problem")
        return value.data.lower()

    def _objects(self, value: _Value) -> tuple[ast.TypedName, ...]:
        typed = bool(self.domain.types)
        declared: list[tuple[str, str, SourceLocation]] = []
        if value.kind == "array":
            if typed and value.data:
                raise self.error(
                    "objects: the domain is typed, so give the objects as {name: type}",
                    value.location,
                )
            for item in value.data:
                self._expect(item, "string", "objects")
                declared.append((item.data, ast.OBJECT_TYPE, item.location))
        elif value.kind == "object":
            for key, where, type_value in self._members(value, "objects"):
                self._expect(type_value, "string", f"objects: {key!r}")
                declared.append((key, type_value.data.lower(), where))
                type_name = type_value.data.lower()
                if type_name != ast.OBJECT_TYPE and type_name not in self.types:
                    known = ", ".join(sorted(self.types)) or "none but object"
                    raise self.error(
                        f"objects: {key!r}: unknown type {type_value.data!r}"
                        f"{did_you_mean(type_name, self.types)} (the domain's types: {known})",
                        type_value.location,
                    )
        else:
            raise self.error(
                "objects: expected {name: type} (or a list of names for an untyped domain), "
                f"found {_found(value)}",
                value.location,
            )
        result: list[ast.TypedName] = []
        for raw, type_name, where in declared:
            name = raw.lower()
            if not _NAME.match(name):
                raise self.error(
                    f"objects: {raw!r} is not a PDDL name (a letter, then letters, digits, '-' or '_')",
                    where,
                )
            if any(o.name == name for o in result):
                raise self.error(f"objects: {raw!r} is declared twice", where)
            if name in self.objects:  # a constant of the domain
                if self.objects[name] == (type_name,):
                    continue
                raise self.error(
                    f"objects: {raw!r} is a constant of the domain of type "
                    f"{' or '.join(self.objects[name])}, not {type_name}",
                    where,
                )
            self.objects[name] = (type_name,)
            result.append(ast.TypedName(name, (type_name,), where))
        return tuple(result)

    def _atoms(self, value: _Value, section: str) -> tuple[ProbabilisticAtom, ...]:
        self._expect(value, "object", section)
        seen: dict[str, SourceLocation] = {}
        result = []
        for key, where, prob in self._members(value, section):
            atom = self._atom(key, where, section)
            text = str(atom)
            if text in seen:
                first = seen[text]
                raise self.error(
                    f"{section}: {key!r} repeats the atom {text} (first at line {first.line}, "
                    f"column {first.column})",
                    where,
                )
            seen[text] = where
            result.append(ProbabilisticAtom(atom, self._probability(prob, section, key)))
        return tuple(result)

    def _atom(self, key: str, where: SourceLocation, section: str) -> ast.Atom:
        what = f"{section}: {key!r}"
        match = _ATOM.match(key.strip().lower())
        if not match:
            raise self.error(f'{what}: expected a ground atom such as "(on a b)"', where)
        predicate, args = match.group(1), match.group(2).split()
        if predicate in self.derived:
            if section == "init":
                raise self.error(
                    f"{what}: {predicate!r} is a derived predicate; its truth follows from "
                    "the other atoms and cannot be given",
                    where,
                )
            params: tuple[ast.TypedName, ...] = next(
                d.params for d in self.domain.derived if d.predicate == predicate
            )
        elif predicate in self.predicates:
            params = self.predicates[predicate].params
        else:
            known = ", ".join(sorted(self.predicates)) or "none"
            close = did_you_mean(predicate, [*self.predicates, *self.derived])
            raise self.error(
                f"{what}: unknown predicate {predicate!r}{close} (the domain's predicates: {known})",
                where,
            )
        if len(args) != len(params):
            raise self.error(
                f"{what}: {predicate!r} takes {len(params)} argument(s), found {len(args)}",
                where,
            )
        for arg, param in zip(args, params, strict=True):
            if arg not in self.objects:
                known = ", ".join(sorted(self.objects)) or "none"
                close = did_you_mean(arg, self.objects)
                raise self.error(f"{what}: unknown object {arg!r}{close} (objects: {known})", where)
            if not fits(self.domain, self.objects[arg], param.types):
                raise self.error(
                    f"{what}: object {arg!r} of type {' or '.join(self.objects[arg])} does not "
                    f"fit parameter {param.name} of {predicate!r}, which wants "
                    f"{' or '.join(param.types)}",
                    where,
                )
        return ast.Atom(predicate, tuple(ast.Constant(a) for a in args), where)

    def _probability(self, value: _Value, section: str, key: str) -> float:
        what = f"{section}: {key!r}"
        if value.kind != "number":
            raise self.error(
                f"{what}: expected a probability (a number in [0, 1]), found {_found(value)}",
                value.location,
            )
        p = float(value.data)
        if math.isnan(p):
            raise self.error(f"{what}: NaN is not a probability", value.location)
        if not 0.0 <= p <= 1.0:
            raise self.error(f"{what}: probability {value.data} is outside [0, 1]", value.location)
        return p
