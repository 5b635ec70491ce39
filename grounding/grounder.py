"""The Python API: train a Symbol Grounding Network, read states into beliefs, save, load.

    grounder = SymbolGrounder.fit(Dataset.load("demos/demo.npz"))      # modular, seed 0
    grounder.predict(states)              # (N, atoms) P(atom | state), vocabulary order
    grounder.belief(state)                # {"(on cube_0 cube_1)": 0.97, ...}
    grounder.goal_from_demo(demo, "whole")   # or "final": the paper's SGN(d_T)
    grounder.problem(state, goal)         # a JSON problem for ``probplan solve``
    grounder.save("sgn.pt"); SymbolGrounder.load("sgn.pt")

A grounder is immutable once trained; ``fit`` is the only way weights change.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from torch import nn

from probplan.errors import InputError
from probplan_grounding.goal import AtomDynamics, recognise_goal
from probplan_grounding.labels import dataset_labels
from probplan_grounding.networks import NetworkConfig, build, field_statistics
from probplan_grounding.signature import Signature
from probplan_grounding.training import (
    EpochReport,
    TrainingConfig,
    TrainingReport,
    split_demos,
    torch_threads,
    train,
)

if TYPE_CHECKING:
    from probplan_sim.dataset import Dataset, Demonstration

FORMAT = "probplan-sgn/1"
DECIMALS = 6  # probabilities in JSON problems; an init atom that rounds to 0 is left out


@dataclass(frozen=True, eq=False)
class SymbolGrounder:
    signature: Signature
    config: NetworkConfig
    network: nn.Module
    dynamics: AtomDynamics  # for goal recognition from a whole demonstration
    training: TrainingConfig
    report: TrainingReport | None  # None: a checkpoint saved while training ran
    train_demos: tuple[int, ...]  # indices in the dataset it was fitted on
    validation_demos: tuple[int, ...]

    # --- training -----------------------------------------------------------------------

    @classmethod
    def fit(
        cls,
        dataset: Dataset,
        config: NetworkConfig = NetworkConfig(),
        training: TrainingConfig = TrainingConfig(),
        *,
        progress: Callable[[EpochReport], None] | None = None,
        checkpoint: str | Path | None = None,
    ) -> SymbolGrounder:
        """Train on every step of the dataset's demonstrations, labelled by Algorithm 1.

        ``checkpoint``: a path the best model so far is saved to while training runs.
        """
        if not dataset.demos:
            raise InputError("the dataset has no demonstrations to train on")
        signature = Signature.of(dataset)
        labels = dataset_labels(dataset, signature)
        states = np.concatenate([demo.states for demo in dataset.demos])
        starts = np.cumsum([0, *(len(demo.states) for demo in dataset.demos)])
        train_demos, validation_demos = split_demos(len(dataset.demos), training.validation, training.seed)

        def part(demos: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
            rows = np.concatenate([np.arange(starts[k], starts[k + 1]) for k in demos])
            return states[rows], labels[rows]

        x_train, y_train = part(train_demos)
        with torch.random.fork_rng():
            torch.manual_seed(training.seed)
            network = build(config, signature, *field_statistics(signature, x_train))
        train_starts = np.cumsum([0, *(starts[k + 1] - starts[k] for k in train_demos)])
        dynamics = AtomDynamics.of(y_train, train_starts, signature.predicate_of_column())

        def grounder(report: TrainingReport | None) -> SymbolGrounder:
            return cls(signature, config, network, dynamics, training, report, train_demos, validation_demos)

        save_checkpoint = None
        if checkpoint is not None:

            def save_checkpoint(_: EpochReport) -> None:
                grounder(None).save(checkpoint)

        report = train(
            network,
            (x_train, y_train),
            part(validation_demos) if validation_demos else None,
            training,
            progress=progress,
            checkpoint=save_checkpoint,
        )
        network.eval()
        return grounder(report)

    # --- inference ----------------------------------------------------------------------

    def predict(self, states: np.ndarray) -> np.ndarray:
        """P(atom | state): (N, atoms) float64 for states (N, D); (atoms,) for one state (D,)."""
        array = np.asarray(states, dtype=np.float32)
        if array.ndim not in (1, 2) or array.shape[-1] != self.signature.state_size:
            raise InputError(
                f"a state of this model has {self.signature.state_size} entries "
                f"({self.signature.labels[0]} … {self.signature.labels[-1]}); got shape {array.shape}"
            )
        if not np.isfinite(array).all():
            raise InputError("the state has entries that are not finite numbers")
        with torch.no_grad(), torch_threads(1):
            logits = self.network(torch.from_numpy(np.atleast_2d(array)))
        probabilities = torch.sigmoid(logits.double()).numpy()
        return probabilities[0] if array.ndim == 1 else probabilities

    def belief(self, state: np.ndarray) -> dict[str, float]:
        """{atom: P(atom | state)} over the whole vocabulary."""
        return dict(zip(self.signature.vocabulary, self.predict(state).tolist(), strict=True))

    def goal_from_demo(self, demo: Demonstration | np.ndarray, method: str = "final") -> dict[str, float]:
        """{atom: P(atom holds in the goal)} from a demonstration (or its states, (T, D)).

        ``final``: the SGN's reading of the final state, the paper's S_G = SGN(d_T).
        ``whole``: conditioned on every state of the demonstration (grounding/goal.py).
        """
        states = demo if isinstance(demo, np.ndarray) else demo.states
        if states.ndim != 2 or len(states) == 0:
            raise InputError(f"a demonstration is a (steps, state) array; got shape {states.shape}")
        goal = recognise_goal(self.predict(states), method, self.dynamics)
        return dict(zip(self.signature.vocabulary, goal.tolist(), strict=True))

    def problem(
        self, state: np.ndarray, goal: Mapping[str, float] | None = None, *, name: str = "sgn"
    ) -> dict[str, Any]:
        """A JSON problem (docs/belief.md, "JSON problems"): the objects, the belief of
        ``state`` as ``init``, and ``goal`` (e.g. from :meth:`goal_from_demo`; empty when None)."""
        init = {atom: round(p, DECIMALS) for atom, p in self.belief(state).items()}
        return {
            "problem": name,
            "domain": self.signature.domain,
            "objects": self.signature.typed_objects,
            "init": {atom: p for atom, p in init.items() if p > 0.0},
            "goal": {atom: round(float(p), DECIMALS) for atom, p in (goal or {}).items()},
        }

    # --- files --------------------------------------------------------------------------

    def save(self, path: str | Path) -> Path:
        """One torch file, loadable with ``torch.load(weights_only=True)``; written atomically."""
        path = Path(path)
        dynamics = {
            f.name: torch.as_tensor(getattr(self.dynamics, f.name)) for f in dataclasses.fields(AtomDynamics)
        }
        content = {
            "format": FORMAT,
            "signature": self.signature.to_json(),
            "config": dataclasses.asdict(self.config),
            "training": dataclasses.asdict(self.training),
            "report": None if self.report is None else dataclasses.asdict(self.report),
            "train_demos": list(self.train_demos),
            "validation_demos": list(self.validation_demos),
            "dynamics": dynamics,
            "weights": self.network.state_dict(),
        }
        temporary = path.with_name(path.name + ".tmp")
        torch.save(content, temporary)
        os.replace(temporary, path)
        return path

    @classmethod
    def load(cls, path: str | Path) -> SymbolGrounder:
        content = _read(Path(path))
        try:
            signature = Signature.from_json(content["signature"])
            config = NetworkConfig(**content["config"])
            network = build(config, signature, np.zeros(signature.state_size), np.ones(signature.state_size))
            network.load_state_dict(content["weights"])
            network.eval()
            dynamics = AtomDynamics(**{k: v.numpy() for k, v in content["dynamics"].items()})
            return cls(
                signature=signature,
                config=config,
                network=network,
                dynamics=dynamics,
                training=TrainingConfig(**content["training"]),
                report=None if content["report"] is None else TrainingReport(**content["report"]),
                train_demos=tuple(content["train_demos"]),
                validation_demos=tuple(content["validation_demos"]),
            )
        except (KeyError, TypeError, ValueError, RuntimeError) as error:
            raise InputError(f"{path}: a damaged {FORMAT} model file ({error})") from None


def _read(path: Path) -> dict[str, Any]:
    if not path.is_file():
        raise InputError(f"no such model file: {path}")
    try:
        content = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # torch raises many kinds for a file that is not its own
        raise InputError(
            f"{path}: not a model file of `probplan sgn train` ({type(error).__name__})"
        ) from None
    if not isinstance(content, dict) or content.get("format") != FORMAT:
        found = content.get("format") if isinstance(content, dict) else type(content).__name__
        raise InputError(f"{path}: not a {FORMAT} model file (found {found!r})")
    return content
