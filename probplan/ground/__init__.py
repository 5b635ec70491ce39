"""Grounding: from a parsed domain and problem to the compiled :class:`~probplan.task.Task`.

One subpackage for the grounder's stages, in the order data flows through them
(``pipeline`` drives them and says what each one does):

- ``normalize``: lifted schemas in normal form and their relaxed conditions;
- ``reachability``: the relaxed-reachability fixpoint with compiled joins;
- ``instantiate``: ground actions, statics decided, quantifiers expanded;
- ``invariants``: lifted mutex invariants, for pruning and the belief decoder;
- ``pipeline``: :func:`ground`, the stages in order, constants and relevance pruned, the
  task numbered.

    >>> from probplan.pddl.parser import load_domain, load_problem
    >>> domain = load_domain("domains/blocksworld/domain.pddl")
    >>> statistics = GroundingStatistics()
    >>> task = ground(domain, load_problem("domains/blocksworld/stack-3.pddl", domain), statistics=statistics)
    >>> len(task.actions), statistics.actions_before_relevance
    (18, 18)
"""

from probplan.ground.pipeline import GroundingStatistics, ground

__all__ = ["ground", "GroundingStatistics"]
