"""Symbol Grounding Networks: accuracy, invalid states and training time vs. training tasks.

    .venv/bin/python benchmarks/sgn.py                       # both domains, the paper's sizes
    .venv/bin/python benchmarks/sgn.py --domain sorting --sizes 1 4 15 --seeds 2

For every number of training tasks and every seed, a random subset of that many training
tasks (one demonstration each) trains each network kind; all are tested on the states of
held-out tasks' demonstrations.  Stacking uses NTP tasks (training: tasks 0–63, held out:
tasks 1000 on), sorting generated tasks (training: seeds 0–14, held out: seeds 1000 on).
Reported per (tasks, kind), as the mean over seeds:

- atom acc: atoms on the right side of 0.5, over all atoms of all held-out states;
- wrong/state: wrong atoms per held-out state; exact: states with every atom right;
- invalid: thresholded states that break a mutex invariant of the domain (grounding/validity.py:
  the paper's "On(a,b) with Clear(b)");
- goal final / goal whole: held-out demonstrations whose recognised goal (the final state,
  or the whole demonstration) has p ≥ 0.5 on every atom of the task's goal and p < 0.5 on
  every atom false at the end;
- fit s / cpu s: the median wall and CPU seconds of ``SymbolGrounder.fit`` (labels included).

Kinds: ``modular`` (the SGN, one object network for all objects), ``separate`` (the SGN with
a separate object network per object, the paper's wording), ``flat`` (the non-modular
ablation).  Demonstrations are recorded once and cached under ``--cache``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # run as a script from anywhere

from probplan_grounding.grounder import SymbolGrounder  # noqa: E402
from probplan_grounding.networks import NetworkConfig  # noqa: E402
from probplan_grounding.signature import Signature  # noqa: E402
from probplan_grounding.training import TrainingConfig  # noqa: E402
from probplan_grounding.validity import MutexCheck  # noqa: E402
from probplan_sim.dataset import Dataset  # noqa: E402

SIZES = {"stacking": [1, 2, 4, 8, 16, 32, 64], "sorting": [1, 2, 4, 8, 15]}
KINDS = {
    "modular": NetworkConfig(kind="modular"),
    "separate": NetworkConfig(kind="modular", shared_objects=False),
    "flat": NetworkConfig(kind="flat"),
}
HELD_OUT_START = 1000


def record_dataset(domain: str, indices: range, preplaced: int) -> Dataset:
    from probplan_sim import BlockStackingEnv, ObjectSortingEnv, load_ntp_tasks, record

    if domain == "stacking":
        tasks = load_ntp_tasks()
        with BlockStackingEnv() as env:
            return Dataset.of(env, [record(env, tasks[i], seed=i) for i in indices])
    with ObjectSortingEnv() as env:
        return Dataset.of(env, [record(env, seed=i, preplaced=preplaced) for i in indices])


def cached(path: Path, make) -> Dataset:
    if path.exists():
        return Dataset.load(path)
    dataset = make()
    path.parent.mkdir(parents=True, exist_ok=True)
    dataset.save(path)
    return dataset


@dataclasses.dataclass
class Result:
    accuracy: float
    wrong: float
    exact: float
    invalid: float
    goal_final: float
    goal_whole: float
    seconds: float
    cpu: float


def evaluate(grounder: SymbolGrounder, test: Dataset, check: MutexCheck) -> dict[str, float]:
    states = np.concatenate([d.states for d in test.demos])
    truth = np.concatenate([d.truth for d in test.demos])
    predicted = grounder.predict(states) >= 0.5
    wrong = predicted != truth
    vocabulary = np.array(test.vocabulary)
    goals = {"final": 0, "whole": 0}
    for demo in test.demos:
        wanted = np.isin(vocabulary, demo.task["goal"])
        final = demo.truth[-1]
        for method in goals:
            recognised = np.array(list(grounder.goal_from_demo(demo, method).values())) >= 0.5
            goals[method] += bool(recognised[wanted].all() and not recognised[~final].any())
    return {
        "accuracy": float(1 - wrong.mean()),
        "wrong": float(wrong.sum(axis=1).mean()),
        "exact": float((~wrong.any(axis=1)).mean()),
        "invalid": float(check.invalid(predicted).mean()),
        "goal_final": goals["final"] / len(test.demos),
        "goal_whole": goals["whole"] / len(test.demos),
    }


def run(domain: str, args: argparse.Namespace) -> None:
    train_count = max(SIZES[domain])  # the pool every subset is drawn from, whatever --sizes says
    if max(args.sizes or SIZES[domain]) > train_count:
        raise SystemExit(f"--sizes: {domain} has {train_count} training tasks")
    cache = Path(args.cache)
    pool = cached(
        cache / f"{domain}-train-{train_count}-p{args.preplaced}.npz",
        lambda: record_dataset(domain, range(train_count), args.preplaced),
    )
    test = cached(
        cache / f"{domain}-test-{args.test}-p{args.preplaced}.npz",
        lambda: record_dataset(domain, range(HELD_OUT_START, HELD_OUT_START + args.test), args.preplaced),
    )
    check = MutexCheck.of(Signature.of(test), test.demos[0].atoms(0, test.vocabulary))
    truth = np.concatenate([d.truth for d in test.demos])
    print(
        f"\n## {domain}: {len(test.demos)} held-out tasks, {len(truth)} states, "
        f"{len(test.vocabulary)} atoms; ground truth invalid: {check.invalid(truth).mean():.3f}"
    )
    print(
        "| tasks | kind | atom acc | wrong/state | exact | invalid | goal final | goal whole "
        "| fit s | cpu s |"
    )
    print("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    overrides = {k: v for k, v in (("epochs", args.epochs), ("validation", args.validation)) if v is not None}
    for size in args.sizes or SIZES[domain]:
        for kind in args.kinds:
            runs = []
            for seed in range(args.seeds):
                chosen = sorted(np.random.default_rng(seed).choice(train_count, size, replace=False))
                subset = dataclasses.replace(pool, demos=tuple(pool.demos[i] for i in chosen))
                training = TrainingConfig(seed=seed, **overrides)
                wall, cpu = time.perf_counter(), time.process_time()
                grounder = SymbolGrounder.fit(subset, KINDS[kind], training)
                seconds, cpu_seconds = time.perf_counter() - wall, time.process_time() - cpu
                runs.append(Result(**evaluate(grounder, test, check), seconds=seconds, cpu=cpu_seconds))
            mean = {
                f.name: statistics.fmean(getattr(r, f.name) for r in runs) for f in dataclasses.fields(Result)
            }
            print(
                f"| {size} | {kind} | {mean['accuracy']:.4f} | {mean['wrong']:.2f} | {mean['exact']:.2f} "
                f"| {mean['invalid']:.2f} | {mean['goal_final']:.2f} | {mean['goal_whole']:.2f} "
                f"| {statistics.median(r.seconds for r in runs):.1f} "
                f"| {statistics.median(r.cpu for r in runs):.1f} |",
                flush=True,
            )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--domain", nargs="+", choices=sorted(SIZES), default=sorted(SIZES, reverse=True))
    parser.add_argument(
        "--sizes", type=int, nargs="+", help="numbers of training tasks (default: the paper's)"
    )
    parser.add_argument("--kinds", nargs="+", choices=list(KINDS), default=["modular", "flat"])
    parser.add_argument("--seeds", type=int, default=3, help="training subsets and initialisations per size")
    parser.add_argument("--test", type=int, default=20, help="held-out tasks")
    parser.add_argument("--preplaced", type=int, default=2, help="sorting: items starting in containers")
    parser.add_argument("--epochs", type=int, help="override the training epochs")
    parser.add_argument("--validation", type=float, help="override the validation fraction")
    parser.add_argument("--cache", default=os.environ.get("TMPDIR", "/tmp") + "/probplan-sgn-benchmark")
    args = parser.parse_args()
    print(f"load average at start: {os.getloadavg()[0]:.1f} (2 cores)")
    for domain in args.domain:
        run(domain, args)


if __name__ == "__main__":
    main()
