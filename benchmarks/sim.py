"""Simulation figures: time per executed action, per demonstration, demos per second, agreement.

    .venv/bin/python benchmarks/sim.py                   # both domains, the default sizes
    .venv/bin/python benchmarks/sim.py --all-ntp         # demonstrate all 2000 NTP tasks
    .venv/bin/python benchmarks/sim.py --noise 0 0.005 0.01 --walk 2000

Timings are wall-clock on whatever else the machine is doing: medians of many runs.
The agreement figure is the share of executed random actions after which the atoms read
off the scene equal the planner's prediction (``Task.successor``); every mismatch is listed.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections import Counter
from pathlib import Path

# Run as a script, this file's folder comes first on sys.path and "import sim" would find
# this very file instead of the package.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np  # noqa: E402

from probplan.ground import ground  # noqa: E402
from probplan_sim import symbolic  # noqa: E402
from probplan_sim.demo import record  # noqa: E402
from probplan_sim.sorting import ObjectSortingEnv  # noqa: E402
from probplan_sim.stacking import BlockStackingEnv  # noqa: E402
from probplan_sim.tasks import NTP_SHAPES, NTP_TASK_FILE, load_ntp_tasks, shape_distribution  # noqa: E402

DOMAINS = {
    "stacking": (BlockStackingEnv, [{"towers": False}, {"towers": True}]),
    "sorting": (ObjectSortingEnv, [{"preplaced": 0}, {"preplaced": 4}]),
}


def random_walk(make_env, options, actions: int, noise: float, seed: int = 0):
    """Per-action wall times and the agreement of the scene with the planner's prediction."""
    rng = np.random.default_rng(seed)
    times: dict[str, list[float]] = {}
    agreed, mismatches, episode = 0, [], 0
    with make_env(placement_noise=noise) as env:
        done = 0
        while done < actions:
            env.reset(seed=episode, **options[episode % len(options)])
            episode += 1
            task = ground(symbolic.load_domain(env.domain_name), env.problem(), prune_irrelevant=False)
            index = task.atom_index
            for _ in range(min(25, actions - done)):
                before = task.derive(index[a] for a in env.symbols())
                choices = [a for a in task.actions if task.applicable(before, a)]
                if not choices:  # a noisy scene can leave atoms no action accepts
                    break
                action = choices[rng.integers(len(choices))]
                start = time.perf_counter()
                outcome = env.execute(action.name)
                times.setdefault(action.name.split()[0][1:], []).append(time.perf_counter() - start)
                after = task.derive(index[a] for a in outcome.symbols if a in index)
                predicted = task.successor(before, action)
                done += 1
                if predicted == after:
                    agreed += 1
                else:
                    mismatches.append(
                        (
                            episode - 1,
                            action.name,
                            sorted(task.atoms[i] for i in predicted - after),
                            sorted(task.atoms[i] for i in after - predicted),
                        )
                    )
    return times, agreed, done, mismatches


def demos(make_env, options, count: int, images: bool, tasks=None):
    """Wall time of whole demonstrations (reset, plan, execute, record)."""
    walls, seconds, lengths, reached = [], Counter(), [], 0
    with make_env() as env:
        start_all = time.perf_counter()
        for k in range(count):
            task = None if tasks is None else tasks[k % len(tasks)]
            start = time.perf_counter()
            demo = record(env, task, seed=k, images=images, **options[k % len(options)])
            walls.append(time.perf_counter() - start)
            seconds.update(demo.seconds)
            lengths.append(len(demo.actions))
            reached += demo.reached_goal
        total = time.perf_counter() - start_all
    return walls, seconds, lengths, reached, total


def ms(values) -> str:
    median, mean = 1000 * statistics.median(values), 1000 * statistics.fmean(values)
    return f"median {median:.2f} ms, mean {mean:.2f} ms"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--walk", type=int, default=1000, help="random actions per domain")
    parser.add_argument("--noise", type=float, nargs="*", default=[0.0], help="placement noise (m)")
    parser.add_argument("--demos", type=int, default=40, help="demonstrations per domain")
    parser.add_argument("--images", action="store_true", help="render frames in the demos too")
    parser.add_argument("--ntp", type=Path, default=NTP_TASK_FILE)
    parser.add_argument("--all-ntp", action="store_true", help="demonstrate every NTP task")
    args = parser.parse_args()

    ntp = load_ntp_tasks(args.ntp) if args.ntp.exists() else None
    if ntp is not None:
        recomputed = shape_distribution(ntp)
        verdict = "matches" if recomputed == NTP_SHAPES else f"DIFFERS: {recomputed}"
        print(f"NTP tasks: {len(ntp)} from {args.ntp}; sim.tasks.NTP_SHAPES {verdict}")

    for name, (make_env, options) in DOMAINS.items():
        print(f"\n== {name}")
        for noise in args.noise:
            start = time.perf_counter()
            times, agreed, done, mismatches = random_walk(make_env, options, args.walk, noise)
            wall = time.perf_counter() - start
            every = [t for ts in times.values() for t in ts]
            print(f"random walk, noise {noise} m: {done} actions in {wall:.2f} s; per action {ms(every)}")
            for action, ts in sorted(times.items()):
                print(f"  {action:<20} {len(ts):5d} actions, {ms(ts)}")
            print(f"  agreement with the planner: {agreed}/{done} = {100 * agreed / done:.2f}%")
            for mismatch in mismatches[:10]:
                print(
                    f"  mismatch in episode {mismatch[0]} after {mismatch[1]}: "
                    f"predicted but missing {mismatch[2]}, unpredicted {mismatch[3]}"
                )
            if len(mismatches) > 10:
                print(f"  ... and {len(mismatches) - 10} more")
        tasks = ntp if name == "stacking" and ntp is not None else None
        walls, seconds, lengths, reached, total = demos(make_env, options[:1], args.demos, args.images, tasks)
        source = "NTP tasks" if tasks else "generated tasks"
        print(
            f"demonstrations ({source}{', with images' if args.images else ''}): "
            f"{reached}/{len(walls)} reached the goal; per demo {ms(walls)}, max "
            f"{1000 * max(walls):.1f} ms; {len(walls) / total:.1f} demos/s; "
            f"{statistics.fmean(lengths):.1f} actions on average"
        )
        split = ", ".join(f"{k} {1000 * v / len(walls):.2f} ms" for k, v in seconds.items())
        print(f"  per demo, in: {split}")

    if args.all_ntp:
        if ntp is None:
            raise SystemExit(f"--all-ntp needs the NTP task file ({args.ntp})")
        walls, _, lengths, reached, total = demos(BlockStackingEnv, [{}], len(ntp), False, ntp)
        print(
            f"\n== all {len(ntp)} NTP tasks: {reached} reached the goal in {total:.1f} s; "
            f"per demo {ms(walls)}, max {1000 * max(walls):.1f} ms; "
            f"plan lengths {min(lengths)}..{max(lengths)}"
        )


if __name__ == "__main__":
    main()
