"""The belief-state planner: the Continuous Planner of Huang et al. (IROS 2019), section IV-C.

A belief is a vector of independent atom probabilities over the task's fluent atoms
(docs/belief.md).  The modules, in the order data flows through them:

- ``model``: the task's actions compiled for attempts on beliefs (vectorised applicability,
  exact one-step marginals);
- ``goal``: the goal distribution, the distances to it and the goal test;
- ``decode``: the most probable valid state and goal of a belief (an integer program);
- ``search``: best-first and breadth-first search in belief space;
- ``methods``: the planners on a belief; ``sp`` is the paper's SP baseline (threshold, then search);
- ``filter``: the posterior over the state across the looks of a closed loop.

Its command-line front ends are ``probplan.commands.solve_belief`` (``probplan solve`` on
a ``.json`` problem) and ``probplan.commands.simulate``.
"""
