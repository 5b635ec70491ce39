"""Demonstrations and datasets of them, saved as one ``.npz`` file (docs/sim.md, "Datasets").

A demonstration is the sequence of continuous states a task's execution passed through —
the state before the first action and after every action — with the action annotations
and the geometry-derived truth of every atom of the domain's vocabulary at each state:
exactly what the Symbol Grounding Network trains on (paper, Algorithm 1).

In the file, the states of all demonstrations are concatenated row-wise and ``starts``
says where each demonstration begins, so a dataset of a thousand demos loads with one
call and slices without copying.  Every array is plain numpy (strings as unicode arrays),
so ``np.load(path)`` reads it without this package; ``meta`` is a JSON string.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from probplan_sim.env import TabletopEnv

FORMAT = "probplan-sim-demos/1"


@dataclass(frozen=True)
class Demonstration:
    domain: str  # "blocksworld" or "sorting"
    task: dict[str, Any]  # the task, as JSON-able data (name, goal atoms, and its own fields)
    seed: int
    options: dict[str, Any]  # the scene options the environment was reset with
    states: np.ndarray  # (steps + 1, D) float64
    truth: np.ndarray  # (steps + 1, A) bool, column j = vocabulary[j]
    actions: tuple[str, ...]  # steps; actions[t] led from states[t] to states[t + 1]
    reached_goal: bool
    images: np.ndarray | None = None  # (steps + 1, H, W, 3) uint8
    replans: int = 0  # how often execution diverged from the plan and was planned again
    seconds: dict[str, float] = field(default_factory=dict)  # "plan", "execute", "render"

    def atoms(self, step: int, vocabulary: Sequence[str]) -> frozenset[str]:
        return frozenset(np.asarray(vocabulary)[self.truth[step]].tolist())


@dataclass(frozen=True)
class Dataset:
    domain: str
    labels: tuple[str, ...]  # a name per state entry (StateLayout.labels())
    vocabulary: tuple[str, ...]  # the atoms, a column of ``truth`` each
    demos: tuple[Demonstration, ...]

    @classmethod
    def of(cls, env: TabletopEnv, demos: Sequence[Demonstration]) -> Dataset:
        """Demonstrations recorded in ``env``, with its state labels and atom vocabulary."""
        return cls(env.domain_name, env.layout.labels(), env.domain.vocabulary(), tuple(demos))

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        for demo in self.demos:
            if demo.domain != self.domain or demo.states.shape[1] != len(self.labels):
                raise ValueError(f"demonstration of {demo.task.get('name')} does not fit the dataset")
        lengths = [len(d.states) for d in self.demos]
        starts = np.zeros(len(self.demos) + 1, dtype=np.int64)
        np.cumsum(lengths, out=starts[1:])
        step_actions = [a for d in self.demos for a in ("", *d.actions)]
        arrays: dict[str, np.ndarray] = {
            "states": _stack([d.states for d in self.demos], (0, len(self.labels)), np.float64),
            "truth": _stack([d.truth for d in self.demos], (0, len(self.vocabulary)), bool),
            "starts": starts,
            "actions": np.array(step_actions, dtype=str),
            "labels": np.array(self.labels, dtype=str),
            "vocabulary": np.array(self.vocabulary, dtype=str),
        }
        with_images = [d.images is not None for d in self.demos]
        if any(with_images):
            if not all(with_images):
                raise ValueError("either every demonstration of a dataset has images or none has")
            arrays["images"] = np.concatenate([d.images for d in self.demos])  # type: ignore[misc]
        meta = {
            "format": FORMAT,
            "domain": self.domain,
            "demos": [
                {
                    "task": d.task,
                    "seed": d.seed,
                    "options": d.options,
                    "reached_goal": d.reached_goal,
                    "replans": d.replans,
                    "seconds": d.seconds,
                }
                for d in self.demos
            ],
        }
        arrays["meta"] = np.array(json.dumps(meta))
        np.savez_compressed(path, **arrays)
        return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")

    @classmethod
    def load(cls, path: str | Path) -> Dataset:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            if meta.get("format") != FORMAT:
                raise ValueError(f"{path}: not a {FORMAT} file (format {meta.get('format')!r})")
            starts = data["starts"]
            states, truth, actions = data["states"], data["truth"], data["actions"]
            images = data["images"] if "images" in data else None
            demos = []
            for k, info in enumerate(meta["demos"]):
                rows = slice(int(starts[k]), int(starts[k + 1]))
                demos.append(
                    Demonstration(
                        domain=meta["domain"],
                        task=info["task"],
                        seed=info["seed"],
                        options=info["options"],
                        states=states[rows],
                        truth=truth[rows],
                        actions=tuple(actions[rows][1:].tolist()),
                        reached_goal=info["reached_goal"],
                        images=None if images is None else images[rows],
                        replans=info["replans"],
                        seconds=info["seconds"],
                    )
                )
            return cls(
                domain=meta["domain"],
                labels=tuple(data["labels"].tolist()),
                vocabulary=tuple(data["vocabulary"].tolist()),
                demos=tuple(demos),
            )


def _stack(blocks: list[np.ndarray], empty_shape: tuple[int, int], dtype: type) -> np.ndarray:
    return np.concatenate(blocks).astype(dtype) if blocks else np.zeros(empty_shape, dtype=dtype)
