"""The one-shot imitation experiments of the paper's section V (``probplan experiment``).

Data flows one way: ``protocol`` (which tasks train and test, how success is judged) →
``cell`` (train the SGN and the policy baseline of one training size and seed, then run
every method) → ``loop`` (Algorithm 2, the closed loop, one episode) driving the
controllers of ``methods`` (which plan with ``planners`` and, for SP + heuristics,
``rectify``; or act with the policy network of ``probplan_grounding.policy``) →
``store`` (CSV fragments, resumable) → ``summary`` (tables, plots).  ``runner`` runs the
cells on a process pool or Dask; ``command`` is the CLI.  See docs/experiments.md.

Nothing here imports torch, pybullet, matplotlib, ``grounding`` or ``sim`` at module level
(tests/test_layers.py): the satellites are imported inside the functions that run an
episode, train a network or plot; docs/experiments.md ("Layers") says why this package
stays in the core rather than becoming a top-level one.
"""
