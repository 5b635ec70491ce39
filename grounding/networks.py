"""The networks: the modular SGN of the paper (section IV-B) and a non-modular ablation.

Modular: an object module g_b per object, a predicate module f_p per predicate, all MLPs;

    P(p(b1, ..., bk) | s) = sigmoid(f_p(cat(g_b1(s), ..., g_bk(s)))).

A predicate module serves every ground atom of its predicate — one gather of embeddings and
one MLP call per predicate, never a loop over atoms.  A nullary predicate (``handempty``)
has no arguments to concatenate; its module reads the mean of all object embeddings, a
summary that is the same whichever way the objects are ordered.

The object module g_b reads the whole state as b sees it (:class:`ObjectViews`): b's own
pose, the gripper relative to b, b's type, and a summary of every other object relative
to b — a sum over the others of a small *context* MLP of (its position relative to b, its
orientation, its type), so that b's embedding can say "something rests on me", which
``clear`` needs and b's own pose cannot tell.  With ``shared_objects`` (the default) one
object network, context MLP included, serves every object, so what it learns about one
cube holds for all; otherwise each object has its own weights (the paper's wording, "an
object module per object"), run as one stacked MLP — a batched product per layer for all
objects at once.  benchmarks/sgn.py measures both: separate weights fail to generalise
from a few tasks, since each g_b then learns its own coordinate frame from its own few poses.

Non-modular (``flat``): one MLP from the whole state to every atom's logit, the ablation
that measures what modularity buys.

Both standardise the state first, per *field* (every object's ``x`` with the same mean and
deviation, :func:`field_statistics`; deviations floored at ``MIN_SCALE`` so that an entry
that never varied in training, such as an upright cube's quaternion x, is not blown up by
a tiny deviation later).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from probplan_grounding.signature import Signature

KINDS = ("modular", "flat")
MIN_SCALE = 0.05
POSITION = slice(0, 3)  # of an object's seven pose entries


@dataclass(frozen=True)
class NetworkConfig:
    kind: str = "modular"  # "modular" (the SGN) or "flat" (the ablation)
    hidden: int = 128  # units per hidden layer, every MLP
    layers: int = 2  # hidden layers per MLP
    embedding: int = 64  # width of an object embedding and of the context summary (modular)
    shared_objects: bool = True  # one object network for all objects (modular)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"network kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        if min(self.hidden, self.layers, self.embedding) < 1:
            raise ValueError("hidden, layers and embedding must be positive")


def build(config: NetworkConfig, signature: Signature, mean: np.ndarray, std: np.ndarray) -> nn.Module:
    """A freshly initialised network (from torch's current random state)."""
    standardise = Standardise(mean, std)
    if config.kind == "modular":
        return ModularSGN(signature, config, standardise)
    return FlatSGN(signature, config, standardise)


def field_statistics(signature: Signature, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per state entry, the mean and standard deviation of its *field* over all objects.

    Pooled by field (every ``.x`` together, the gripper's too; every ``.qz`` together ...),
    not per entry: a position must read the same whichever object is there, and positions
    relative to each other must stay differences of positions.
    """
    fields = [label.partition(".")[2] for label in signature.labels]
    mean = np.empty(len(fields))
    std = np.empty(len(fields))
    for field in set(fields):
        columns = [k for k, f in enumerate(fields) if f == field]
        mean[columns] = states[:, columns].mean()
        std[columns] = states[:, columns].std()
    return mean, std


class Standardise(nn.Module):
    def __init__(self, mean: np.ndarray, std: np.ndarray) -> None:
        super().__init__()
        self.register_buffer("mean", torch.as_tensor(mean, dtype=torch.float32))
        self.register_buffer("scale", torch.as_tensor(np.maximum(std, MIN_SCALE), dtype=torch.float32))

    def forward(self, states: torch.Tensor) -> torch.Tensor:
        return (states - self.mean) / self.scale


def mlp(sizes: list[int]) -> nn.Sequential:
    """Linear layers of these sizes with ReLU between them (none after the last)."""
    layers: list[nn.Module] = []
    for k in range(len(sizes) - 1):
        if k:
            layers.append(nn.ReLU())
        layers.append(nn.Linear(sizes[k], sizes[k + 1]))
    return nn.Sequential(*layers)


class StackedMLP(nn.Module):
    """``copies`` MLPs of one shape with separate weights, all evaluated by one product per layer.

    Input (..., copies, in), output (..., copies, out): copy c reads row c of the copies
    axis.  Initialised as ``nn.Linear`` is: uniform in ±1/sqrt(fan_in).
    """

    def __init__(self, copies: int, sizes: list[int]) -> None:
        super().__init__()
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for fan_in, fan_out in zip(sizes[:-1], sizes[1:], strict=True):
            bound = 1.0 / math.sqrt(fan_in)
            self.weights.append(nn.Parameter(torch.empty(copies, fan_in, fan_out).uniform_(-bound, bound)))
            self.biases.append(nn.Parameter(torch.empty(copies, fan_out).uniform_(-bound, bound)))

    def forward(self, inputs: torch.Tensor) -> torch.Tensor:
        x = inputs
        for layer, (weight, bias) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = torch.einsum("...ci,cio->...co", torch.relu(x) if layer else x, weight) + bias
        return x


def per_object_mlp(copies: int, sizes: list[int], shared: bool) -> nn.Module:
    """An MLP applied to each row of a (..., copies, in) input: one for all, or one per row."""
    return mlp(sizes) if shared else StackedMLP(copies, sizes)


class ObjectViews(nn.Module):
    """Each object's view of a standardised state, and each ordered pair's relation.

    Returns ``own`` (batch, objects, 7 + 4 + types): the object's pose, the gripper's
    position relative to it and the gripper's closed flag, its type (one-hot); and
    ``others`` (batch, objects, objects, 3 + 4 + types): for object b and object c, c's
    position relative to b, c's orientation and c's type.
    """

    def __init__(self, signature: Signature) -> None:
        super().__init__()
        self.kinds = len(set(signature.types))
        types = nn.functional.one_hot(torch.as_tensor(signature.type_codes), self.kinds).float()
        self.register_buffer("types", types, persistent=False)
        self.register_buffer("poses", torch.as_tensor(signature.pose_columns), persistent=False)
        self.register_buffer("gripper", torch.as_tensor(signature.gripper_columns), persistent=False)

    @property
    def own_width(self) -> int:
        return 7 + 4 + self.kinds

    @property
    def pair_width(self) -> int:
        return 3 + 4 + self.kinds

    def forward(self, states: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        poses = states[:, self.poses]  # (batch, objects, 7)
        gripper = states[:, self.gripper]  # (batch, 4)
        positions = poses[..., POSITION]
        batch, count = poses.shape[:2]
        own = torch.cat(
            [
                poses,
                gripper[:, None, :3] - positions,
                gripper[:, None, 3:].expand(batch, count, 1),
                self.types.expand(batch, count, self.kinds),
            ],
            dim=-1,
        )
        others = torch.cat(  # [:, b, c]: c's position minus b's, c's orientation, c's type
            [
                positions[:, None, :, :] - positions[:, :, None, :],
                poses[:, None, :, 3:].expand(batch, count, count, 4),
                self.types.expand(batch, count, count, self.kinds),
            ],
            dim=-1,
        )
        return own, others


class ModularSGN(nn.Module):
    def __init__(self, signature: Signature, config: NetworkConfig, standardise: Standardise) -> None:
        super().__init__()
        self.standardise = standardise
        self.views = ObjectViews(signature)
        hidden = [config.hidden] * config.layers
        count, shared = len(signature.objects), config.shared_objects
        # one hidden layer: it runs on every ordered pair of objects, and its input is small
        self.context = per_object_mlp(count, [self.views.pair_width, config.hidden, config.embedding], shared)
        self.objects = per_object_mlp(
            count, [self.views.own_width + config.embedding, *hidden, config.embedding], shared
        )
        self.predicates = nn.ModuleList()  # f_p, in the order of signature.predicates
        self._arguments: list[str] = []
        for predicate in signature.predicates:
            width = config.embedding * max(predicate.arity, 1)
            self.predicates.append(mlp([width, *hidden, 1]))
            buffer = f"arguments_{len(self._arguments)}"
            self.register_buffer(buffer, torch.as_tensor(predicate.arguments), persistent=False)
            self._arguments.append(buffer)
        grouped = np.concatenate([p.columns for p in signature.predicates])
        self.register_buffer("order", torch.as_tensor(np.argsort(grouped)), persistent=False)
        self.register_buffer("not_self", 1.0 - torch.eye(count)[None, :, :, None], persistent=False)

    def embeddings(self, states: torch.Tensor) -> torch.Tensor:
        """(batch, objects, embedding): g_b(s) for every object b."""
        own, others = self.views(self.standardise(states))
        # others[:, b, c] is c seen from b; b's context network reads it (copies axis: b)
        context = self.context(others.transpose(1, 2)).transpose(1, 2)
        summary = (context * self.not_self).sum(dim=2)
        return self.objects(torch.cat([own, summary], dim=-1))

    def forward(self, states: torch.Tensor) -> torch.Tensor:
        """Logits (batch, atoms) in vocabulary order."""
        embeddings = self.embeddings(states)
        parts = [
            _predicate_logits(module, embeddings, getattr(self, buffer))
            for module, buffer in zip(self.predicates, self._arguments, strict=True)
        ]
        return torch.cat(parts, dim=1)[:, self.order]


def _predicate_logits(
    module: nn.Sequential, embeddings: torch.Tensor, arguments: torch.Tensor
) -> torch.Tensor:
    """f_p(cat(g_b1(s), ..., g_bk(s))) for every atom of p: (batch, atoms of p).

    The first layer of f_p on a concatenation is a sum of one product per argument,
    W·cat(e1, e2) = W1·e1 + W2·e2, so each product is taken once per object and gathered per
    atom: the same function as ``module(cat(...))``, without the per-atom cost of the
    first layer (objects² atoms for a binary predicate, objects products).
    """
    first, rest = module[0], module[1:]
    if arguments.shape[1] == 0:
        return rest(first(embeddings.mean(dim=1, keepdim=True))).squeeze(-1)
    width = embeddings.shape[-1]
    hidden = first.bias
    for position, weight in enumerate(first.weight.split(width, dim=1)):
        hidden = hidden + (embeddings @ weight.T)[:, arguments[:, position]]
    return rest(hidden).squeeze(-1)


class FlatSGN(nn.Module):
    def __init__(self, signature: Signature, config: NetworkConfig, standardise: Standardise) -> None:
        super().__init__()
        self.standardise = standardise
        self.network = mlp(
            [signature.state_size, *[config.hidden] * config.layers, len(signature.vocabulary)]
        )

    def forward(self, states: torch.Tensor) -> torch.Tensor:
        return self.network(self.standardise(states))
