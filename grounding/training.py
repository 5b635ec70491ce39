"""Training (Algorithm 1): cross-entropy on every atom of every step, Adam, early stopping.

The validation split holds out whole demonstrations, never single steps: the steps of one
demonstration share most object poses, so a step-level split would validate on near
copies of training states and stop far too late.  When the split would hold out fewer than
two demonstrations there is none (every demonstration is precious at 1–9 tasks, and one
held-out demonstration is too noisy to stop on), and every epoch runs.

Runs are reproducible: the initial weights and the batch order come from ``seed`` (torch's
global random state is left as it was), and torch runs on ``threads`` threads during the
call (one by default: the matrices are small and the machine has 2 shared cores, where
oversubscribed threads make every step an order of magnitude slower).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

# One thread: these matrices are small, and on the shared 2-core machine a training step took
# 1–3 ms on one thread and 26–39 ms on two (/tmp timing of a 60-128-128-89 MLP, batch 64).
DEFAULT_THREADS = 1
MIN_IMPROVEMENT = 1e-4  # relative: a loss must fall by this fraction to count as better
CHECKPOINT_EVERY = 50  # epochs between checkpoints, at least
# One held-out demonstration is too few to stop on: 8 stacking tasks split 7 + 1 read held-out
# tasks with 2.48 wrong atoms per state, 8 + 0 with 2.02 (benchmarks/sgn.py, 3 seeds).
MIN_VALIDATION_DEMOS = 2


@dataclass(frozen=True)
class TrainingConfig:
    epochs: int = 100  # at most; the learning rate decays to 0 over them (cosine)
    min_steps: int = 1000  # more epochs for small datasets, so that every fit gets this many updates
    patience: int = 25  # epochs without improvement before stopping
    learning_rate: float = 3e-3
    batch_size: int = 16
    weight_decay: float = 0.0
    validation: float = 0.2  # fraction of the demonstrations held out for early stopping
    seed: int = 0
    threads: int = DEFAULT_THREADS

    def __post_init__(self) -> None:
        if min(self.epochs, self.patience, self.batch_size, self.threads) < 1 or self.min_steps < 0:
            raise ValueError(
                "epochs, patience, batch_size and threads must be positive, min_steps not negative"
            )
        if not 0.0 <= self.validation < 1.0:
            raise ValueError(f"validation must be a fraction in [0, 1), got {self.validation}")
        if self.learning_rate <= 0 or self.weight_decay < 0:
            raise ValueError("learning_rate must be positive and weight_decay not negative")


@dataclass(frozen=True)
class EpochReport:
    epoch: int  # 1-based
    epochs: int  # the maximum: the configured one, or more to make min_steps
    train_loss: float  # mean over the epoch's batches
    validation_loss: float | None  # None without a validation split
    validation_errors: float | None  # the fraction of wrong validation atoms
    best_epoch: int
    seconds: float


@dataclass(frozen=True)
class TrainingReport:
    epochs: int  # epochs run
    best_epoch: int  # whose weights were kept
    train_loss: float  # of the kept weights, on the training steps
    train_errors: float  # the fraction of wrong training atoms
    validation_loss: float | None
    validation_errors: float | None
    steps: int  # training states
    seconds: float


def split_demos(count: int, fraction: float, seed: int) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """(training, validation) demonstration indices: ⌊fraction · count⌋ held out, or none if
    that is fewer than ``MIN_VALIDATION_DEMOS``."""
    held_out = int(fraction * count)
    if held_out < MIN_VALIDATION_DEMOS:
        held_out = 0
    order = np.random.default_rng(seed).permutation(count)
    return tuple(sorted(order[held_out:].tolist())), tuple(sorted(order[:held_out].tolist()))


@contextmanager
def torch_threads(threads: int) -> Iterator[None]:
    previous = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        yield
    finally:
        torch.set_num_threads(previous)


def train(
    network: nn.Module,
    training: tuple[np.ndarray, np.ndarray],
    validation: tuple[np.ndarray, np.ndarray] | None,
    config: TrainingConfig,
    *,
    progress: Callable[[EpochReport], None] | None = None,
    checkpoint: Callable[[EpochReport], None] | None = None,
) -> TrainingReport:
    """Fit ``network`` to (states, labels) in place; it ends with the kept epoch's weights.

    With a validation set the kept epoch is the one with the fewest wrong validation atoms
    (ties: the lower cross-entropy), and training stops ``patience`` epochs after it.
    Cross-entropy alone would stop far too early: it rises as soon as a few held-out atoms
    are confidently wrong, while the count of wrong atoms still falls for many epochs.
    Without one, every epoch runs and the last is kept (the learning rate has decayed to 0).
    ``checkpoint`` is called, with the network holding the kept weights so far, when they
    changed (at most once per ``CHECKPOINT_EVERY`` epochs) and at the end.
    """
    clock = time.perf_counter()
    x_train, y_train = (torch.as_tensor(a, dtype=torch.float32) for a in training)
    held_out = (
        None if validation is None else tuple(torch.as_tensor(a, dtype=torch.float32) for a in validation)
    )
    loss_of = nn.BCEWithLogitsLoss()
    generator = torch.Generator().manual_seed(config.seed)
    best: Score | None = None
    best_epoch, best_weights = 0, _copy(network)
    saved_best = last_save = 0
    epochs = max(config.epochs, math.ceil(config.min_steps / math.ceil(len(x_train) / config.batch_size)))
    with torch_threads(config.threads):
        optimiser = torch.optim.Adam(
            network.parameters(), lr=config.learning_rate, weight_decay=config.weight_decay, fused=True
        )
        schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, epochs)
        epoch = 0
        for epoch in range(1, epochs + 1):
            network.train()
            order = torch.randperm(len(x_train), generator=generator)
            total = 0.0
            for batch in order.split(config.batch_size):
                loss = loss_of(network(x_train[batch]), y_train[batch])
                optimiser.zero_grad(set_to_none=True)
                loss.backward()
                optimiser.step()
                total += loss.item() * len(batch)
            schedule.step()
            score = None if held_out is None else _score(network, *held_out)
            if score is None or best is None or score.better_than(best):
                best, best_epoch = score, epoch
                best_weights = _copy(network)
            report = EpochReport(
                epoch=epoch,
                epochs=epochs,
                train_loss=total / len(x_train),
                validation_loss=None if score is None else score.loss,
                validation_errors=None if score is None else score.errors,
                best_epoch=best_epoch,
                seconds=time.perf_counter() - clock,
            )
            if progress is not None:
                progress(report)
            if checkpoint is not None and best_epoch > saved_best and epoch - last_save >= CHECKPOINT_EVERY:
                _checkpoint(network, best_weights, checkpoint, report)
                saved_best, last_save = best_epoch, epoch
            if epoch - best_epoch >= config.patience:
                break
        network.load_state_dict(best_weights)
        final = _score(network, x_train, y_train)
    if checkpoint is not None:
        checkpoint(report)
    return TrainingReport(
        epochs=epoch,
        best_epoch=best_epoch,
        train_loss=final.loss,
        train_errors=final.errors,
        validation_loss=None if best is None else best.loss,
        validation_errors=None if best is None else best.errors,
        steps=len(x_train),
        seconds=time.perf_counter() - clock,
    )


@dataclass(frozen=True)
class Score:
    errors: float  # the fraction of atoms on the wrong side of 0.5
    loss: float  # mean binary cross-entropy

    def better_than(self, other: Score) -> bool:
        if self.errors != other.errors:
            return self.errors < other.errors
        return self.loss < other.loss * (1 - MIN_IMPROVEMENT)


def _score(network: nn.Module, x: torch.Tensor, y: torch.Tensor) -> Score:
    network.eval()
    with torch.no_grad():
        logits = network(x)
        loss = float(nn.functional.binary_cross_entropy_with_logits(logits, y))
        errors = float(((logits > 0) != (y > 0.5)).float().mean())
    network.train()
    return Score(errors, loss)


def _checkpoint(
    network: nn.Module,
    best: dict[str, torch.Tensor],
    save: Callable[[EpochReport], None],
    report: EpochReport,
) -> None:
    """Save with the best weights in place, then carry on training from the current ones."""
    current = _copy(network)
    network.load_state_dict(best)
    save(report)
    network.load_state_dict(current)


def _copy(network: nn.Module) -> dict[str, torch.Tensor]:
    return {name: value.detach().clone() for name, value in network.state_dict().items()}
