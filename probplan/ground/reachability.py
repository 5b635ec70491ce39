"""Relaxed reachability: a fixpoint over possibly-true facts, with compiled joins.

The rules are positive Datalog rules (the relaxed conditions of probplan/ground/normalize.py):
``head(vars) :- atom_1, ..., atom_k, filters``.  Evaluation is fact-at-a-time: every new
fact, when taken from the queue, is inserted into the indices and then joined, in every
rule where it can match, with the facts taken before it.  A binding is therefore found
exactly when the last of its facts is processed, and never twice for one trigger.

For speed each (rule, triggering atom) pair is compiled once into a Python function of
nested loops over hash indices, with the join order chosen by selectivity: atoms whose
arguments are all bound first (pure lookups), then those with the most bound arguments,
smaller static relations before larger ones.  An atom whose arguments are all bound is a
membership test, not a loop.  Filters (equality, negated static atoms) run as soon as their
variables are bound.  CPython compiles at most 20 nested blocks in a function, so a join
of more loops than ``_LOOPS_PER_FUNCTION`` continues in a generated helper function that
receives the bound variables (IPC domains have actions of 20 and more precondition atoms).
Facts and indices keep insertion order, so the exploration order — and with it the
numbering of the task — is the same on every run.
"""

from __future__ import annotations

import heapq
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

from probplan.ground.normalize import Literal
from probplan.pddl.syntax import EQUALITY

Fact = tuple[str, ...]
_COMPILED: dict[str, object] = {}  # generated join source -> compiled code, for every grounding
Handler = Callable[[tuple[str, ...]], None]
# Nested loops per generated function: CPython refuses more than 20 nested blocks
# ("too many statically nested blocks"); a longer join goes on in a helper function,
# which costs one call per partial binding that reaches it.
_LOOPS_PER_FUNCTION = 16


@dataclass(frozen=True)
class CompiledRule:
    atoms: tuple[Literal, ...]
    filters: tuple[Literal, ...]
    head: tuple[str, ...]  # the variables whose binding the handler receives, in order
    handler: Handler


class Exploration:
    """The fact store, its join indices and the queue of facts not yet processed."""

    def __init__(self, static_sizes: dict[str, int], certain: dict[str, set[Fact]]) -> None:
        self.facts: dict[str, dict[Fact, None]] = {}
        self.indices: dict[tuple[str, tuple[int, ...]], dict] = {}
        self._index_positions: dict[str, list[tuple[int, ...]]] = {}
        self._triggers: dict[str, list[Callable[[Fact], None]]] = {}
        self._initial_joins: list[Callable[[], None]] = []
        self._queue: deque[tuple[str, Fact]] = deque()
        self._static_sizes = static_sizes
        self._certain = certain  # for negated static filters: facts certainly true

    # --- facts ---------------------------------------------------------------------

    def add(self, predicate: str, fact: Fact) -> None:
        """A fact becomes reachable; it is joined once it is taken from the queue."""
        known = self.facts.setdefault(predicate, {})
        if fact not in known:
            known[fact] = None
            self._queue.append((predicate, fact))

    def holds(self, predicate: str, fact: Fact) -> bool:
        return fact in self.facts.get(predicate, ())

    def _index(self, predicate: str, positions: tuple[int, ...]) -> dict:
        key = (predicate, positions)
        index = self.indices.get(key)
        if index is None:
            index = {}
            self.indices[key] = index
            self._index_positions.setdefault(predicate, []).append(positions)
        return index

    def _insert(self, predicate: str, fact: Fact) -> None:
        for positions in self._index_positions.get(predicate, ()):
            index = self.indices[(predicate, positions)]
            if len(positions) == 1:
                key: object = fact[positions[0]]
            else:
                key = tuple(fact[p] for p in positions)
            bucket = index.get(key)
            if bucket is None:
                index[key] = [fact]
            else:
                bucket.append(fact)

    # --- rules ---------------------------------------------------------------------

    def add_rule(self, rule: CompiledRule) -> None:
        """Compile the rule's joins; call before :meth:`run`."""
        if not rule.atoms:
            self._initial_joins.append(self._compile(rule, None))
            return
        for i, atom in enumerate(rule.atoms):
            self._triggers.setdefault(atom.predicate, []).append(self._compile(rule, i))
        driver = min(
            range(len(rule.atoms)),
            key=lambda i: self._static_sizes.get(rule.atoms[i].predicate, 1 << 30),
        )
        trigger = self._compile(rule, driver)
        processed = self._index(rule.atoms[driver].predicate, ())

        def initial_join() -> None:
            for fact in list(processed.get((), ())):
                trigger(fact)

        self._initial_joins.append(initial_join)

    def run(self) -> None:
        """Process every queued fact until nothing new is reachable."""
        queue = self._queue
        initial = list(queue)
        queue.clear()
        for predicate, fact in initial:  # the initial facts are joined all at once
            self._insert(predicate, fact)
        for join in self._initial_joins:
            join()
        triggers = self._triggers
        while queue:
            predicate, fact = queue.popleft()
            self._insert(predicate, fact)
            for trigger in triggers.get(predicate, ()):
                trigger(fact)

    # --- the join compiler ---------------------------------------------------------

    def _compile(self, rule: CompiledRule, first: int | None) -> Callable:
        """Generate ``trigger(fact)`` (or ``join()`` for a rule without atoms)."""
        namespace: dict[str, object] = {"handler": rule.handler}
        lines: list[str] = []
        bound: dict[str, str] = {}  # variable -> Python local name
        pending = list(rule.filters)
        indent = "    "

        def local(var: str) -> str:
            name = f"v{len(bound)}"
            bound[var] = name
            return name

        def constant(value: str) -> str:
            name = f"c{len(namespace)}"
            namespace[name] = value
            return name

        def term(arg: str) -> str:
            return bound[arg] if arg in bound else constant(arg)

        def emit_filters() -> None:
            nonlocal pending
            still = []
            for lit in pending:
                if not all(a in bound for a in lit.args if a.startswith("?")):
                    still.append(lit)
                    continue
                args = [term(a) if a.startswith("?") else constant(a) for a in lit.args]
                if lit.predicate == EQUALITY:
                    op = "!=" if lit.negated else "=="
                    lines.append(f"{indent * depth}if not ({args[0]} {op} {args[1]}): {skip}")
                else:  # a negated static atom: false if it is certainly true
                    name = constant_set(lit.predicate)
                    tup = "(" + "".join(f"{a}, " for a in args) + ")"
                    lines.append(f"{indent * depth}if {tup} in {name}: {skip}")
            pending = still

        def constant_set(predicate: str) -> str:
            name = f"s{len(namespace)}"
            namespace[name] = self._certain.get(predicate, set())
            return name

        order = self._join_order(rule, first)
        if first is None:
            lines.append("def join():")
        else:
            lines.append("def trigger(fact):")
        depth = 1
        loops = 0  # in the function being generated
        skip = "return"
        for step, i in enumerate(order):
            atom = rule.atoms[i]
            key_positions: tuple[int, ...] = ()
            if step == 0 and first is not None:
                fact_name = "fact"
            else:
                key_positions = tuple(
                    j for j, a in enumerate(atom.args) if not a.startswith("?") or a in bound
                )
                index_name = f"i{len(namespace)}"
                namespace[index_name] = self._index(atom.predicate, key_positions)
                keys = [term(atom.args[j]) for j in key_positions]
                key = keys[0] if len(keys) == 1 else "(" + "".join(f"{k}, " for k in keys) + ")"
                if len(key_positions) == len(atom.args):  # facts are unique: at most one matches
                    lines.append(f"{indent * depth}if {key} not in {index_name}: {skip}")
                    emit_filters()
                    continue
                if loops == _LOOPS_PER_FUNCTION:
                    helper = f"join{len(namespace)}"
                    namespace[helper] = None  # reserves the name; exec defines it
                    variables = ", ".join(bound.values())
                    lines.append(f"{indent * depth}{helper}({variables})")
                    lines.append(f"def {helper}({variables}):")
                    depth, loops, skip = 1, 0, "return"
                fact_name = f"f{step}"
                lines.append(f"{indent * depth}for {fact_name} in {index_name}.get({key}, ()):")
                depth += 1
                loops += 1
                skip = "continue"
            checks = []
            for j, arg in enumerate(atom.args):
                if j in key_positions:
                    continue
                value = f"{fact_name}[{j}]"
                if not arg.startswith("?"):
                    checks.append(f"{value} != {constant(arg)}")
                elif arg in bound:  # a variable repeated within the atom, or the trigger's
                    checks.append(f"{value} != {bound[arg]}")
                else:
                    lines.append(f"{indent * depth}{local(arg)} = {value}")
            for check in checks:
                lines.append(f"{indent * depth}if {check}: {skip}")
            emit_filters()
        emit_filters()
        head = "(" + "".join(f"{bound[v]}, " for v in rule.head) + ")"
        lines.append(f"{indent * depth}handler({head})")
        source = "\n".join(lines)
        code = _COMPILED.get(source)
        if code is None:  # rules of one shape (e.g. many conditional effects) share the code
            code = _COMPILED[source] = compile(source, f"<join {len(_COMPILED)}>", "exec")
        exec(code, namespace)
        return namespace["join" if first is None else "trigger"]  # type: ignore[return-value]

    def _join_order(self, rule: CompiledRule, first: int | None) -> list[int]:
        """The atoms in join order, each time the cheapest of the rest: fewest free variables
        first (none: a lookup), then the most bound arguments, the smaller static relation.

        A heap of the atoms' costs, updated as their variables become bound, so that a rule
        of n atoms costs n log n rather than n² per trigger (an action of 100 precondition
        atoms spent 8 s here).  Keys only decrease, so an outdated entry is skipped on pop.
        """
        atoms = rule.atoms
        sizes = [self._static_sizes.get(atom.predicate, 1 << 30) for atom in atoms]
        free = [{a for a in atom.args if a.startswith("?")} for atom in atoms]
        readers: dict[str, list[int]] = {}
        for i, variables in enumerate(free):
            for variable in variables:
                readers.setdefault(variable, []).append(i)

        def cost(i: int) -> tuple[bool, int, int, int]:
            return (len(free[i]) > 0, len(free[i]) - len(atoms[i].args), sizes[i], i)

        order: list[int] = []
        joined = [False] * len(atoms)
        heap: list[tuple[bool, int, int, int]] = []

        def join(i: int) -> None:
            joined[i] = True
            order.append(i)
            for variable in free[i]:
                for j in readers[variable]:
                    if j != i and not joined[j]:
                        free[j].discard(variable)
                        heapq.heappush(heap, cost(j))
            free[i] = set()

        if first is not None:
            join(first)
        heap.extend(cost(i) for i in range(len(atoms)) if not joined[i])
        heapq.heapify(heap)
        while heap:
            entry = heapq.heappop(heap)
            i = entry[3]
            if not joined[i] and entry == cost(i):
                join(i)
        return order
