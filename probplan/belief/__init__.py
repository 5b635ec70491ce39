"""The belief-state planner: the Continuous Planner of Huang et al. (IROS 2019), section IV-C.

A belief is a vector of independent atom probabilities over the task's fluent atoms
(docs/belief.md).  The modules, in the order data flows through them:

- ``model``: the task's actions compiled for attempts on beliefs (vectorised applicability,
  exact one-step marginals);
- ``goal``: the goal distribution, the distances to it and the goal test;
- ``search``: best-first and breadth-first search in belief space;
- ``methods``: the planners on a belief; ``sp`` is the paper's SP baseline (threshold, then search);
- ``command`` / ``command_simulate``: the ``probplan solve`` (``.json``) and ``probplan
  simulate`` front ends.
"""
