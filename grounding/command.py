"""``probplan sgn train|predict``: train a Symbol Grounding Network, read a state into a belief.

    probplan sgn train --domain stacking --demos DIR --out sgn.pt
    probplan sgn predict sgn.pt scene.npy --goal-from demo.npz --goal whole > problem.json
    probplan solve domains/blocksworld/domain.pddl problem.json

``train`` reads the datasets of ``probplan demo`` (a ``.npz`` file, or a directory of them),
labels every step by Algorithm 1, trains and writes one model file.  ``predict`` writes a
JSON problem (docs/belief.md): the objects, the belief of STATE as ``init`` and, with
``--goal-from``, the goal recognised from a demonstration.  STATE is a ``.npy`` file of one
state vector, a ``.json`` list of numbers, or a dataset with ``--demo``/``--step`` picking
the state.  Missing files, files of the wrong kind and data that does not fit the model are
input errors (exit 31).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from probplan.errors import InputError

DOMAINS = {"stacking": "blocksworld", "sorting": "sorting"}  # --domain: the PDDL domain's name


def configure(parser: argparse.ArgumentParser) -> None:
    from probplan_grounding.goal import GOAL_METHODS
    from probplan_grounding.networks import KINDS, NetworkConfig
    from probplan_grounding.training import TrainingConfig

    network, training = NetworkConfig(), TrainingConfig()
    commands = parser.add_subparsers(dest="action", required=True, metavar="{train,predict}")
    train = commands.add_parser("train", help="train a model on demonstrations")
    train.add_argument("--domain", required=True, choices=sorted(DOMAINS), help="the demonstrations' domain")
    train.add_argument(
        "--demos", required=True, metavar="DIR", help="a dataset (.npz) or a directory of them"
    )
    train.add_argument("--out", required=True, metavar="MODEL", help="the model file to write")
    train.add_argument("--tasks", type=_positive, help="train on the first N demonstrations only")
    train.add_argument("--network", choices=KINDS, default=network.kind, help="modular SGN or flat ablation")
    train.add_argument(
        "--separate-objects",
        action="store_true",
        help="one object network per object instead of a shared one",
    )
    train.add_argument("--hidden", type=_positive, default=network.hidden, help="units per hidden layer")
    train.add_argument("--layers", type=_positive, default=network.layers, help="hidden layers per MLP")
    train.add_argument(
        "--embedding", type=_positive, default=network.embedding, help="object embedding width"
    )
    train.add_argument("--epochs", type=_positive, default=training.epochs, help="epochs at most")
    train.add_argument(
        "--min-steps", type=int, default=training.min_steps, help="more epochs until this many updates"
    )
    train.add_argument(
        "--patience", type=_positive, default=training.patience, help="epochs without improvement"
    )
    train.add_argument(
        "--learning-rate", type=float, default=training.learning_rate, help="Adam's, at the start"
    )
    train.add_argument("--batch-size", type=_positive, default=training.batch_size)
    train.add_argument("--weight-decay", type=float, default=training.weight_decay)
    train.add_argument(
        "--validation", type=float, default=training.validation, help="fraction of demonstrations held out"
    )
    train.add_argument(
        "--seed", type=int, default=training.seed, help="initial weights, split and batch order"
    )
    train.add_argument("--threads", type=_positive, default=training.threads, help="torch threads")
    train.add_argument("--checkpoint", metavar="PATH", help="save the best model so far here while training")
    train.add_argument("--quiet", action="store_true", help="no progress bar")

    predict = commands.add_parser("predict", help="a JSON problem from a state (and a demonstration)")
    predict.add_argument("model", metavar="MODEL", help="a model file of `probplan sgn train`")
    predict.add_argument("state", metavar="STATE", help="a .npy state, a .json list of numbers, or a dataset")
    predict.add_argument("--demo", type=int, default=0, help="STATE is a dataset: which demonstration")
    predict.add_argument("--step", type=int, default=0, help="STATE is a dataset: which step (-1: the last)")
    predict.add_argument("--goal-from", metavar="DATASET", help="recognise the goal from a demonstration")
    predict.add_argument("--goal-demo", type=int, default=0, help="which demonstration of --goal-from")
    predict.add_argument(
        "--goal", choices=GOAL_METHODS, default="final", help="from the final state or the whole demo"
    )
    predict.add_argument(
        "--goal-predicates", nargs="+", metavar="P", help="keep only these predicates in the goal"
    )
    predict.add_argument("--name", default="sgn", help="the problem's name")
    predict.add_argument("--out", metavar="FILE", help="write the JSON here instead of stdout")


def run(args: argparse.Namespace) -> int:
    return _train(args) if args.action == "train" else _predict(args)


# --- train ------------------------------------------------------------------------------


def _train(args: argparse.Namespace) -> int:
    from probplan_grounding.data import load_dataset
    from probplan_grounding.grounder import SymbolGrounder
    from probplan_grounding.networks import NetworkConfig
    from probplan_grounding.progress import ProgressBar
    from probplan_grounding.training import TrainingConfig

    out = Path(args.out)
    if not out.parent.is_dir():
        raise InputError(f"--out {out}: the directory {out.parent} does not exist")
    try:
        network = NetworkConfig(
            kind=args.network,
            hidden=args.hidden,
            layers=args.layers,
            embedding=args.embedding,
            shared_objects=not args.separate_objects,
        )
        training = TrainingConfig(
            epochs=args.epochs,
            min_steps=args.min_steps,
            patience=args.patience,
            learning_rate=args.learning_rate,
            batch_size=args.batch_size,
            weight_decay=args.weight_decay,
            validation=args.validation,
            seed=args.seed,
            threads=args.threads,
        )
    except ValueError as error:
        raise InputError(str(error)) from None
    dataset = load_dataset(args.demos)
    if dataset.domain != DOMAINS[args.domain]:
        named = next((k for k, v in DOMAINS.items() if v == dataset.domain), dataset.domain)
        raise InputError(f"--demos {args.demos}: these are {named} demonstrations, not {args.domain}")
    if args.tasks is not None:
        if args.tasks > len(dataset.demos):
            raise InputError(
                f"--tasks {args.tasks}: {args.demos} has only {len(dataset.demos)} demonstrations"
            )
        dataset = dataclasses.replace(dataset, demos=dataset.demos[: args.tasks])
    bar = None if args.quiet else ProgressBar(sys.stderr)
    try:
        grounder = SymbolGrounder.fit(dataset, network, training, progress=bar, checkpoint=args.checkpoint)
    finally:
        if bar is not None:
            bar.close()
    grounder.save(out)
    report = grounder.report
    assert report is not None  # a finished fit always has its report
    validation = (
        f", validated on {len(grounder.validation_demos)} (wrong atoms "
        f"{100 * report.validation_errors:.2f} %)"
        if report.validation_errors is not None
        else ", no validation split"
    )
    print(
        f"trained a {network.kind} SGN on {len(grounder.train_demos)} demonstrations "
        f"({report.steps} states){validation}: {report.epochs} epochs, kept epoch {report.best_epoch}, "
        f"wrong training atoms {100 * report.train_errors:.2f} %, {report.seconds:.1f} s"
    )
    print(f"  wrote {out}")
    return 0


# --- predict ----------------------------------------------------------------------------


def _predict(args: argparse.Namespace) -> int:
    from probplan_grounding.grounder import SymbolGrounder
    from probplan_sim.symbolic import split_atom

    grounder = SymbolGrounder.load(args.model)
    state = _read_state(grounder, Path(args.state), args.demo, args.step)
    goal = None
    if args.goal_from is not None:
        demo = _demonstration(grounder, Path(args.goal_from), args.goal_demo, "--goal-demo")
        goal = grounder.goal_from_demo(demo, args.goal)
        if args.goal_predicates:
            predicates = {p.lower() for p in args.goal_predicates}
            known = {p.name for p in grounder.signature.predicates}
            unknown = sorted(predicates - known)
            if unknown:
                raise InputError(
                    f"--goal-predicates: {', '.join(unknown)} not among the domain's "
                    f"({', '.join(sorted(known))})"
                )
            goal = {atom: p for atom, p in goal.items() if split_atom(atom)[0] in predicates}
    elif args.goal_predicates:
        raise InputError("--goal-predicates filters the goal of --goal-from; give a demonstration too")
    problem = grounder.problem(state, goal, name=args.name)
    _write_json(problem, args.out)
    return 0


def _read_state(grounder: Any, path: Path, demo: int, step: int) -> np.ndarray:
    if not path.is_file():
        raise InputError(f"no such state file: {path}")
    suffix = path.suffix.lower()
    if suffix == ".npz":
        states = _demonstration(grounder, path, demo, "--demo").states
        if not -len(states) <= step < len(states):
            raise InputError(f"--step {step}: demonstration {demo} of {path} has {len(states)} states")
        return states[step]
    if suffix == ".npy":
        try:
            state = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as error:
            raise InputError(f"{path}: not a numpy array file ({error})") from None
    elif suffix == ".json":
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
            raise InputError(f"{path}: not a JSON file ({error})") from None
        if not isinstance(data, list) or not all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in data
        ):
            raise InputError(f"{path}: expected a JSON list of numbers (a state vector)")
        state = np.array(data, dtype=np.float64)
    else:
        raise InputError(f"{path}: a state is a .npy, .json or dataset .npz file")
    size = grounder.signature.state_size
    if state.shape not in ((size,), (1, size)):
        raise InputError(
            f"{path}: the model reads states of {size} numbers ({grounder.signature.labels[0]} … "
            f"{grounder.signature.labels[-1]}); this one has shape {state.shape}"
        )
    return state.reshape(size)


def _demonstration(grounder: Any, path: Path, index: int, option: str):
    from probplan_grounding.data import load_dataset
    from probplan_grounding.signature import Signature

    dataset = load_dataset(path)
    mismatch = grounder.signature.mismatch(Signature.of(dataset))
    if mismatch is not None:
        raise InputError(f"{path} does not fit the model: {mismatch}")
    if not -len(dataset.demos) <= index < len(dataset.demos):
        raise InputError(f"{option} {index}: {path} has {len(dataset.demos)} demonstrations")
    return dataset.demos[index]


def _write_json(problem: dict[str, Any], out: str | None) -> None:
    text = json.dumps(problem, indent=2) + "\n"
    if out is None:
        sys.stdout.write(text)
        return
    try:
        Path(out).write_text(text, encoding="utf-8")
    except OSError as error:
        raise InputError(f"--out {out}: cannot write ({error.strerror})") from None


def _positive(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text}")
    return value
