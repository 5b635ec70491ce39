"""Strongly connected components: the one graph algorithm two layers need, the SAS+
variable order (probplan/sas_order.py, over the causal graph) and the goal agenda
(probplan/search/agenda.py, over goal orderings)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping


def strongly_connected_components(count: int, successors: Mapping[int, Iterable[int]]) -> list[list[int]]:
    """The components of the graph on nodes ``0 .. count - 1``, each sorted, sources first
    (no edge leads from a later component to an earlier one).  Tarjan's algorithm,
    iterative: chains can be longer than Python's recursion limit."""
    index: dict[int, int] = {}
    low: dict[int, int] = {}
    on_stack: set[int] = set()
    stack: list[int] = []
    found: list[list[int]] = []
    for root in range(count):
        if root in index:
            continue
        work = [(root, iter(sorted(successors.get(root, ()))))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, pending = work[-1]
            advanced = False
            for nxt in pending:
                if nxt not in index:
                    index[nxt] = low[nxt] = len(index)
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(sorted(successors.get(nxt, ())))))
                    advanced = True
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            if advanced:
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                found.append(sorted(component))
    found.reverse()  # Tarjan finds sinks first
    return found
