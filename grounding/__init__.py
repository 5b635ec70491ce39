"""Symbol Grounding Networks (torch): continuous simulator states to atom probabilities.

The paper's SGN (Huang et al., IROS 2019, section IV-B), trained on demonstrations labelled
by Algorithm 1, read into beliefs in the JSON problem format of the belief planner.
See docs/sgn.md.  The modules, in the order data flows through them:

- ``signature``: what a model is built for — domain, state layout, objects, atom vocabulary;
- ``labels``: Algorithm 1's symbolic states, by the compiled task's semantics;
- ``networks``: the modular SGN and the non-modular ablation;
- ``training``: cross-entropy, Adam, early stopping on held-out demonstrations;
- ``goal``: goal recognition from a demonstration's final state or all of it;
- ``grounder``: the API (:class:`SymbolGrounder`: fit, predict, belief, problem, save, load);
- ``policy``: the experiments' policy baseline, a demonstration-conditioned network built
  from the SGN's object modules (docs/experiments.md);
- ``validity``: the invalid-state check of the benchmarks (mutex invariants);
- ``data``, ``progress``, ``command``: datasets, the progress bar, ``probplan sgn``.
"""

from probplan_grounding.grounder import SymbolGrounder
from probplan_grounding.networks import NetworkConfig
from probplan_grounding.training import TrainingConfig

__all__ = ["NetworkConfig", "SymbolGrounder", "TrainingConfig"]
