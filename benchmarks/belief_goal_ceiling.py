"""How often the most probable valid goal is the true one, per cell of the noise benchmark.

In benchmarks/belief_noise.py the goal distribution is drawn once per episode and never
observed again, so a method that plans towards one reading of it cannot succeed when that
reading gets a success relation wrong, whatever its re-plans do.  This prints, on the same
tasks and goal draws, the share of episodes whose decoded goal (probplan.belief.decode,
the Bayes-optimal reading under a uniform prior over valid states: scaling every logit
alike, as a different noise level would, changes no argmax) holds every true success
relation (`on` for stacking, `in` for sorting: a plan that reaches the reading succeeds),
and how often it has a cycle of `on` atoms (invalid, though no invariant says so).

    python benchmarks/belief_goal_ceiling.py --tasks 100 --cells sigma-2 sigma-3 sigma-4
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import belief_noise as noise  # noqa: E402  (the benchmark's cells, tasks and draws)

from probplan.belief.decode import Decoder  # noqa: E402


def cyclic(relations: set[str]) -> bool:
    below = dict(tuple(r[4:-1].split()) for r in relations if r.startswith("(on "))
    for block in below:
        seen, current = set(), block
        while current in below:
            if current in seen:
                return True
            seen.add(current)
            current = below[current]
    return False


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tasks", type=int, default=100)
    parser.add_argument("--domains", nargs="+", default=["stacking", "sorting"])
    parser.add_argument("--cells", nargs="+", default=list(noise.CELLS))
    args = parser.parse_args()
    print("| domain | cell | tasks | decoded goal holds every success relation % | decoded goal cyclic % |")
    print("|---|---|---:|---:|---:|")
    for domain in args.domains:
        scene = noise.Scene.of(domain)
        problems = noise.problems(domain, args.tasks)
        vocabulary = scene.vocabulary
        for name in args.cells:
            cell = noise.CELLS[name]
            right = cycles = 0
            for problem in problems:
                goal = noise.noisy_goal(scene, problem, cell)
                start = noise.noisy(
                    scene.truth(problem.start), cell, noise.noise_rng(domain, cell, problem.index, 1)
                )
                distribution = vocabulary.goal(goal)
                reading = Decoder(vocabulary.task, vocabulary.belief(start), distribution).best()
                kind = "(on " if domain == "stacking" else "(in "
                decoded = {distribution.atoms[j] for j in np.flatnonzero(reading.goal)}
                decoded = {a for a in decoded if a.startswith(kind)}
                truth = set(problem.success)
                right += truth <= decoded  # a plan that reaches the reading succeeds
                cycles += cyclic(decoded)
            n = len(problems)
            print(f"| {domain} | {name} | {n} | {100 * right / n:.0f} | {100 * cycles / n:.0f} |")


if __name__ == "__main__":
    main()
