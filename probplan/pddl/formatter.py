"""Syntax tree -> PDDL text, indented for people, and read back by the parser to an equal tree.

The round trip (``parse(format(tree)) == tree``) is a property test over random domains
and problems; it is also how a program writes a domain or problem it has built or
changed.  A list that fits in the line width is printed on one line; a longer one puts
each element on its own line, indented under its head.
"""

from __future__ import annotations

from probplan.pddl.syntax import (
    OBJECT_TYPE,
    TRUE,
    ActionDef,
    AddEffect,
    And,
    AndEffect,
    Atom,
    Condition,
    DeleteEffect,
    DerivedDef,
    Domain,
    Effect,
    Exists,
    Forall,
    ForallEffect,
    FunctionTerm,
    Imply,
    IncreaseCost,
    Not,
    Or,
    Problem,
    TypedName,
    WhenEffect,
)

__all__ = ["format_domain", "format_problem", "format_condition", "format_effect"]

WIDTH = 92
INDENT = "  "

# An s-expression: a word, or a list of s-expressions.
Sexp = str | list  # nested lists of str


def format_domain(domain: Domain) -> str:
    sections: list[str] = []
    if domain.requirements:
        sections.append(_requirements(domain.requirements))
    if domain.types:
        typed = [TypedName(t.name, t.parents) for t in domain.types]
        sections.append(_list_section(":types", _typed_words(typed)))
    if domain.constants:
        sections.append(_list_section(":constants", _typed_words(domain.constants)))
    if domain.predicates:
        skeletons = [_skeleton(p.name, p.params) for p in domain.predicates]
        sections.append(_block(":predicates", skeletons))
    if domain.functions:
        functions = [f"{_skeleton(f.name, f.params)} - {f.type}" for f in domain.functions]
        sections.append(_block(":functions", functions))
    sections += [_action(action) for action in domain.actions]
    sections += [_derived(rule) for rule in domain.derived]
    return _define(f"(domain {domain.name})", sections)


def format_problem(problem: Problem) -> str:
    sections = [f"{INDENT}(:domain {problem.domain_name})"]
    if problem.requirements:
        sections.append(_requirements(problem.requirements))
    if problem.objects:
        sections.append(_list_section(":objects", _typed_words(problem.objects)))
    facts = [_flat(_atom(atom)) for atom in problem.init]
    facts += [f"(= {_flat(_function(fact.function))} {fact.value})" for fact in problem.numeric_init]
    sections.append(_block(":init", facts))
    sections.append(INDENT + _render(_condition(problem.goal), 2, "(:goal ", tail=1) + ")")
    if problem.metric is not None:
        expression = _flat(_function(problem.metric.expression))
        sections.append(f"{INDENT}(:metric {problem.metric.direction} {expression})")
    return _define(f"(problem {problem.name})", sections)


def format_condition(condition: Condition) -> str:
    return _render(_condition(condition), 0, tail=0)


def format_effect(effect: Effect) -> str:
    return _render(_effect(effect), 0, tail=0)


# --- sections ----------------------------------------------------------------------------


def _define(header: str, sections: list[str]) -> str:
    return f"(define {header}\n" + "\n".join(sections) + "\n)\n"


def _requirements(flags: tuple[str, ...]) -> str:
    return INDENT + _wrapped("(:requirements ", list(flags), len(INDENT)) + ")"


def _list_section(keyword: str, words: list[str]) -> str:
    """A typed list: on one line if it fits, else one ``names - type`` group per line."""
    single = f"{INDENT}({keyword} " + " ".join(words) + ")"
    if len(single) <= WIDTH:
        return single
    lines = [f"{INDENT}({keyword}"]
    lines += [_wrapped("", group.split(" "), len(INDENT * 2)) for group in _groups(words)]
    return f"\n{INDENT * 2}".join(lines) + ")"


def _groups(words: list[str]) -> list[str]:
    """The ``names - type`` groups of a typed list's words, each as one string."""
    groups: list[list[str]] = [[]]
    for index, word in enumerate(words):
        groups[-1].append(word)
        if index > 0 and words[index - 1] == "-" and index + 1 < len(words):
            groups.append([])
    return [" ".join(group) for group in groups if group]


def _block(keyword: str, items: list[str]) -> str:
    """A section with one item per line."""
    if not items:
        return f"{INDENT}({keyword})"
    body = "\n".join(INDENT * 2 + item for item in items)
    return f"{INDENT}({keyword}\n{body})"


def _action(action: ActionDef) -> str:
    groups = _groups(_typed_words(action.params))
    parameters = _wrapped(":parameters (", groups, len(INDENT * 2)) + ")"
    lines = [f"{INDENT}(:action {action.name}", INDENT * 2 + parameters]
    if action.precondition != TRUE:
        precondition = _condition(action.precondition)
        tail = 0 if action.effect != AndEffect(()) else 1
        lines.append(INDENT * 2 + _render(precondition, 4, ":precondition ", tail))
    if action.effect != AndEffect(()):
        lines.append(INDENT * 2 + _render(_effect(action.effect), 4, ":effect ", tail=1))
    return "\n".join(lines) + ")"


def _derived(rule: DerivedDef) -> str:
    head = _skeleton(rule.predicate, rule.params)
    body = _render(_condition(rule.body), 4, tail=1)
    return f"{INDENT}(:derived {head}\n{INDENT * 2}{body})"


def _skeleton(name: str, params: tuple[TypedName, ...]) -> str:
    return "(" + " ".join([name, *_typed_words(params)]) + ")"


def _wrapped(opening: str, units: list[str], indent: int) -> str:
    """Units after ``opening``, filled up to the width, continuation lines aligned after it."""
    lines = [opening]
    for unit in units:
        fresh = len(lines[-1]) == len(opening)
        if not fresh and indent + len(lines[-1]) + 1 + len(unit) >= WIDTH:
            lines.append(" " * len(opening))
            fresh = True
        lines[-1] += unit if fresh else " " + unit
    return ("\n" + " " * indent).join(lines)


def _typed_words(names: tuple[TypedName, ...] | list[TypedName]) -> list[str]:
    """``a b - t c``: a run of names of one type shares its ``- t``.

    Only the last run may leave ``- object`` out: untyped names before a ``- t`` would
    take that type.
    """
    words: list[str] = []
    for index, name in enumerate(names):
        words.append(name.name)
        following = names[index + 1] if index + 1 < len(names) else None
        if following is not None and following.types == name.types:
            continue
        if following is not None or name.types != (OBJECT_TYPE,):
            words += ["-", _type(name.types)]
    return words


def _type(types: tuple[str, ...]) -> str:
    return types[0] if len(types) == 1 else "(either " + " ".join(types) + ")"


# --- conditions and effects as s-expressions ----------------------------------------------


def _atom(atom: Atom) -> Sexp:
    return [atom.predicate, *(arg.name for arg in atom.args)]


def _function(term: FunctionTerm) -> Sexp:
    return [term.name, *(arg.name for arg in term.args)]


def _condition(condition: Condition) -> Sexp:
    if isinstance(condition, Atom):
        return _atom(condition)
    if isinstance(condition, And):
        return ["and", *map(_condition, condition.args)]
    if isinstance(condition, Or):
        return ["or", *map(_condition, condition.args)]
    if isinstance(condition, Not):
        return ["not", _condition(condition.arg)]
    if isinstance(condition, Imply):
        return ["imply", _condition(condition.antecedent), _condition(condition.consequent)]
    if isinstance(condition, Exists):
        return ["exists", _typed_words(condition.params), _condition(condition.body)]
    if isinstance(condition, Forall):
        return ["forall", _typed_words(condition.params), _condition(condition.body)]
    raise TypeError(f"not a condition: {condition!r}")


def _effect(effect: Effect) -> Sexp:
    if isinstance(effect, AddEffect):
        return _atom(effect.atom)
    if isinstance(effect, DeleteEffect):
        return ["not", _atom(effect.atom)]
    if isinstance(effect, AndEffect):
        return ["and", *map(_effect, effect.effects)]
    if isinstance(effect, ForallEffect):
        return ["forall", _typed_words(effect.params), _effect(effect.effect)]
    if isinstance(effect, WhenEffect):
        return ["when", _condition(effect.condition), _effect(effect.effect)]
    if isinstance(effect, IncreaseCost):
        amount = effect.amount
        value = _function(amount) if isinstance(amount, FunctionTerm) else str(amount)
        return ["increase", ["total-cost"], value]
    raise TypeError(f"not an effect: {effect!r}")


def _flat(sexp: Sexp) -> str:
    if isinstance(sexp, str):
        return sexp
    return "(" + " ".join(map(_flat, sexp)) + ")"


def _render(sexp: Sexp, indent: int, prefix: str = "", tail: int = 1) -> str:
    """``sexp`` after ``prefix`` on a line indented by ``indent``, followed by ``tail``
    closing parentheses: on one line if it all fits, else the head, then one child per
    line, indented one step more."""
    flat = _flat(sexp)
    fits = indent + len(prefix) + len(flat) + tail <= WIDTH
    if isinstance(sexp, str) or fits or len(sexp) < 2:
        return prefix + flat
    head, *rest = sexp
    # Keep a quantifier's variable list on the head's line: "(forall (?x - t)".
    if head in ("forall", "exists") and not isinstance(rest[0], str):
        head = f"{head} {_flat(rest[0])}"
        rest = rest[1:]
    inner = indent + len(INDENT)
    children = [
        "\n" + " " * inner + _render(child, inner, "", tail + 1 if last else 0)
        for last, child in ((i == len(rest) - 1, c) for i, c in enumerate(rest))
    ]
    return f"{prefix}({_flat(head)}" + "".join(children) + ")"
