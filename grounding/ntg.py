"""Neural Task Graph networks (NTG; Huang et al., CVPR 2019, arXiv 1807.03480), the paper's
main baseline, adapted to the experiments' observations.

NTG turns the one demonstration of an unseen task into a *conjugate task graph* (nodes are
actions, edges the transitions allowed between them; grounding/task_graph.py), completes
that graph with a learned model, and executes it with a learned engine:

1. **Graph generation.**  NTG's demo interpreter reads the graph's nodes off a video; ours
   (:meth:`NTGNetwork.interpret`) reads each action off a pair of consecutive states of
   the demonstration — it scores every grounded action from the embeddings of its
   arguments before and after — trained on the annotated actions of the training
   demonstrations.  The test demonstration's annotation is never read: every method sees
   the test demonstration's states only (CP reads its goal off them), and the annotated
   action sequence of a stacking demonstration is a plan that also solves the test scene
   (every cube starts on the table in both), so reading it would replay the solution
   (it did: 93 and 100 % at 5 and 10 tasks, where CP has 26 and 58).  The path of the
   interpreted actions is the graph's (:meth:`TaskGraph.of_demonstration`), and a node's
   features are what its action is (its schema and arguments, one-hot), not the
   demonstration's states: a training demonstration is also the engine's imitation
   target, so features of its own states would let the localiser recognise a state it
   was shown exactly, which a test scene never is (it did, and failed on every test
   scene, when the nodes carried the embedding of the state after their action).
2. **Graph completion** (:meth:`NTGNetwork.complete`): a graph convolutional network
   propagates node embeddings along the demonstrated edges (successors and predecessors
   with weights of their own, NTG's GCN), then scores every pair of nodes; an edge is
   added where its probability exceeds one half.  It only adds edges between nodes of the
   graph.  Trained by binary cross-entropy against each training task's complete graph
   (task_graph.complete_edges: the edges of every valid order of its demonstrated nodes).
3. **The execution engine**, trained by imitation on every step of the training
   demonstrations: the **node localiser** (:meth:`NTGNetwork.localise`) reads the current
   observation into a distribution over the node the agent is at (the last one done;
   START before any), from the observation's embeddings of each node's arguments and the
   node's graph embedding; the **edge classifier** (:meth:`NTGNetwork.transitions`)
   scores each outgoing edge of that node, as the grounded actions of its target node (a pick node's
   grounded actions differ in where the object is picked from, which the classifier reads
   from the observation's embeddings of the action's arguments) or STOP for the END node.
   The action taken is the most probable under Σ_i P(node i | o) · P(action | i, o), as
   NTG marginalises over the localised node.

Observations are the scene's state vector, as for the SGN and the policy baseline: every
object is embedded by the SGN's object modules (grounding/networks.py, through the policy
baseline's ``object_encoder``), one encoder for observations and node states alike.  The
engine is trained on the complete graphs of the training tasks (so that the edge classifier
learns to choose among several outgoing edges), along each training demonstration and up to
``NTGConfig.reorderings`` other valid orders of its task (``ValidOrders.sample``; their
observations composed from the demonstration's own states, grounding/reordering.py): the
expert's order alone never shows a state that a test scene starting elsewhere reaches, such
as a wrong item left in its container once another is placed.  ``complete=False`` at test
time runs the engine on the demonstrated path alone, the ablation without graph completion.
Like the policy baseline, actions the scene rejected since the state last changed are masked.
"""

from __future__ import annotations

import math
import random
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import torch
from torch import nn

from probplan_grounding.labels import SymbolicStates
from probplan_grounding.networks import POSITION, field_statistics, mlp
from probplan_grounding.policy import STOP, PolicyConfig, imitate, load_network, object_encoder, save_network
from probplan_grounding.reordering import reordered_states
from probplan_grounding.signature import Signature
from probplan_grounding.task_graph import END, START, TaskGraph, ValidOrders, node_of
from probplan_grounding.training import torch_threads
from probplan_sim.env import StateLayout
from probplan_sim.symbolic import split_atom

if TYPE_CHECKING:
    from probplan_sim.dataset import Dataset, Demonstration

ARITY = 2  # the largest arity of the experiments' actions


@dataclass(frozen=True)
class NTGConfig:
    hidden: int = 128
    layers: int = 2
    embedding: int = 64
    propagation: int = 2  # graph convolution layers
    learning_rate: float = 1e-3
    demos_per_batch: int = 4
    steps: int = 600  # gradient steps in all (epochs: as many as that takes, at most max_epochs)
    max_epochs: int = 400
    threshold: float = 0.5  # an edge is added where completion gives it more
    reorderings: int = 16  # other valid orders per training demonstration the engine learns along
    seed: int = 0

    @property
    def schedule(self) -> PolicyConfig:
        """The networks and the training schedule in the policy baseline's terms (batches of
        demonstrations, not of steps), which its encoder and training loop read."""
        return PolicyConfig(
            hidden=self.hidden,
            layers=self.layers,
            embedding=self.embedding,
            learning_rate=self.learning_rate,
            batch_size=self.demos_per_batch,
            steps=self.steps,
            max_epochs=self.max_epochs,
            seed=self.seed,
        )


@dataclass(frozen=True)
class Candidates:
    """Edges of a graph as the engine scores them: for each, the node it leaves, the node it
    enters, and the grounded action (or STOP) that takes it, as operator and arguments."""

    names: tuple[str, ...]
    rows: torch.Tensor  # int64 (candidates, 5): source node, target node, operator, argument 1, argument 2


@dataclass(frozen=True, eq=False)
class Example:
    """One training demonstration, ready for the network (node and step numbers its own)."""

    graph: TaskGraph  # the demonstrated graph (completion's input)
    path: tuple[int, ...]  # the nodes of the order executed: the demonstrated one, or another valid one
    states: torch.Tensor  # (steps + 1, state size): the observations along that order
    features: torch.Tensor  # (nodes, node features): what each node's action is
    arguments: torch.Tensor  # int64 (nodes, ARITY), the padding object where none
    adjacency: torch.Tensor  # (nodes, nodes): 1 on the demonstrated edges
    pairs: torch.Tensor  # int64 (P, 2): every allowed edge i → j
    target: torch.Tensor  # (P,) 1 where the task's complete graph has the edge
    candidates: torch.Tensor  # int64 (C, 6): step, source, target, operator, argument 1, argument 2
    counts: list[int]  # candidates per step
    valid: torch.Tensor  # bool (C,): the candidates that continue a valid order of the task
    annotated: torch.Tensor  # int64 (steps,): each action of the order, an index into the network's


class NTGNetwork(nn.Module):
    def __init__(
        self,
        signature: Signature,
        actions: Sequence[str],
        config: NTGConfig,
        mean: np.ndarray,
        std: np.ndarray,
    ) -> None:
        super().__init__()
        self.objects = signature.objects
        self.actions = tuple(actions)
        self.operators = tuple(sorted({split_atom(a)[0] for a in self.actions})) + (STOP,)
        # what a node is: START, END, or a node schema ("pick", "stack", "put-in", ...)
        self.kinds = (START, END, *sorted({split_atom(node_of(a))[0] for a in self.actions}))
        self.encoder = object_encoder(signature, config.schedule, mean, std)
        width, hidden = config.embedding + 3, config.hidden  # 3: the position, see embed
        deep = [hidden] * config.layers
        self.node_input = nn.Linear(len(self.kinds) + ARITY * (len(self.objects) + 1), hidden)
        self.propagate = nn.ModuleList(
            nn.ModuleList(nn.Linear(hidden, hidden) for _ in range(3)) for _ in range(config.propagation)
        )
        self.edge = mlp([2 * hidden, *deep, 1])
        self.localiser = mlp([width * (1 + ARITY) + hidden + 1, *deep, 1])
        slots = ARITY * (len(self.objects) + 1)
        self.classifier = mlp([width * (1 + ARITY) + 2 * hidden + len(self.operators) + slots + 1, *deep, 1])
        self.interpreter = mlp([2 * width * (1 + ARITY) + len(self.operators) + slots + 3, hidden, 1])
        index = {name: k for k, name in enumerate(self.objects)}
        rows = []
        for action in self.actions:
            schema, args = split_atom(action)
            rows.append(
                [self.operators.index(schema), *[index[a] for a in args], *[len(index)] * (ARITY - len(args))]
            )
        self.register_buffer("action_rows", torch.as_tensor(rows, dtype=torch.int64), persistent=False)

    # --- the parts, each on index lists so that a batch of graphs is one call -------------

    def embed(self, states: torch.Tensor) -> torch.Tensor:
        """(states, objects + 1, embedding + 3): every object's embedding and its standardised
        position, then a zero padding row.  The position is there as itself so that a first
        layer reading two objects can take their difference — whether an item is in a
        container, a cube on a cube — linearly; the embedding alone would have to learn it."""
        positions = self.encoder.standardise(states)[:, self.encoder.views.poses][..., POSITION]
        embeddings = torch.cat([self.encoder.embeddings(states), positions], dim=-1)
        return torch.cat([embeddings, embeddings.new_zeros(len(states), 1, embeddings.shape[-1])], dim=1)

    def nodes(self, features: torch.Tensor, adjacency: torch.Tensor) -> torch.Tensor:
        """(nodes, hidden): node features (what the node's action is: its schema and its
        arguments, one-hot) propagated along the edges of ``adjacency`` (block-diagonal for a
        batch of graphs)."""
        h = torch.relu(self.node_input(features))
        successors = adjacency / adjacency.sum(dim=1, keepdim=True).clamp(min=1.0)
        predecessors = adjacency.T / adjacency.T.sum(dim=1, keepdim=True).clamp(min=1.0)
        for own, ahead, behind in self.propagate:
            h = torch.relu(own(h) + ahead(successors @ h) + behind(predecessors @ h))
        return h

    def complete(self, h: torch.Tensor, pairs: torch.Tensor) -> torch.Tensor:
        """(P,) logits of the edges ``pairs[p]`` = (i, j)."""
        return _gathered(self.edge, [(h, pairs[:, 0]), (h, pairs[:, 1])])

    def localise(
        self, observed: torch.Tensor, h: torch.Tensor, arguments: torch.Tensor, pairs: torch.Tensor
    ) -> torch.Tensor:
        """(P,) logits that observation ``pairs[p, 0]`` is at node ``pairs[p, 1]``, read from
        the observation's embeddings of the node's arguments (``arguments[node]``: are its
        effects there?) with the node's graph embedding (where is it in the task?)."""
        seen, node = pairs[:, 0], pairs[:, 1]
        slots = observed.shape[1]
        objects = observed.flatten(end_dim=1)  # row s * slots + b: object b in observation s
        return _gathered(
            self.localiser,
            [
                (observed[:, :-1].mean(dim=1), seen),
                *[(objects, seen * slots + arguments[node, k]) for k in range(ARITY)],
                (h, node),
                (_apart(observed, seen, arguments[node]), torch.arange(len(pairs))),
            ],
        )

    def transitions(self, observed: torch.Tensor, h: torch.Tensor, rows: torch.Tensor) -> torch.Tensor:
        """(C,) logits of candidate c = ``rows[c]``: (observation, source node, target node,
        operator, argument 1, argument 2), read from the observation's embeddings of the
        action's arguments and which objects they are (a pick's source container, say, to
        compare with where the graph puts the item)."""
        steps, slots = rows[:, 0], observed.shape[1]
        objects = observed.flatten(end_dim=1)  # row s * slots + b: object b in observation s
        return _gathered(
            self.classifier,
            [
                (observed[:, :-1].mean(dim=1), steps),
                (h, rows[:, 1]),
                (h, rows[:, 2]),
                *[(objects, steps * slots + rows[:, 4 + k]) for k in range(ARITY)],
                (torch.eye(len(self.operators)), rows[:, 3]),
                *[(torch.eye(slots), rows[:, 4 + k]) for k in range(ARITY)],
                (_apart(observed, steps, rows[:, 4:]), torch.arange(len(rows))),
            ],
        )

    def interpret(self, observed: torch.Tensor, transitions: torch.Tensor) -> torch.Tensor:
        """(transitions, actions) logits of the action that led from observation ``t`` to
        ``t + 1``, for each ``t`` in ``transitions``: every grounded action, read from the
        embeddings of its arguments in both observations and which objects they are."""
        count, actions = len(transitions), len(self.actions)
        before = transitions.repeat_interleave(actions)
        rows = self.action_rows.repeat(count, 1)
        slots = observed.shape[1]
        objects = observed.flatten(end_dim=1)
        summary = observed[:, :-1].mean(dim=1)
        logits = _gathered(
            self.interpreter,
            [
                (summary, before),
                (summary, before + 1),
                *[
                    (objects, when * slots + rows[:, 1 + k])
                    for when in (before, before + 1)
                    for k in range(ARITY)
                ],
                (torch.eye(len(self.operators)), rows[:, 0]),
                *[(torch.eye(slots), rows[:, 1 + k]) for k in range(ARITY)],
                (_moves(observed, before, rows[:, 1:]), torch.arange(len(rows))),
            ],
        )
        return logits.reshape(count, actions)

    # --- graphs as the engine sees them ---------------------------------------------------

    def node_tensors(self, graph: TaskGraph) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Each node's features (its kind and arguments, one-hot), its arguments (object
        indices, the padding row where none), and the graph's adjacency matrix."""
        index = {name: k for k, name in enumerate(self.objects)}
        kinds, arguments = [], []
        for node in graph.nodes:
            schema, args = (node, ()) if node in (START, END) else split_atom(node)
            kinds.append(self.kinds.index(schema))
            arguments.append([index[a] for a in args] + [len(index)] * (ARITY - len(args)))
        slots = torch.as_tensor(arguments)
        features = torch.cat(
            [
                nn.functional.one_hot(torch.as_tensor(kinds), len(self.kinds)).float(),
                nn.functional.one_hot(slots, len(index) + 1).float().flatten(start_dim=1),
            ],
            dim=1,
        )
        adjacency = torch.zeros(len(graph.nodes), len(graph.nodes))
        for i, j in graph.edges:
            adjacency[i, j] = 1.0
        return features, slots, adjacency

    def candidates(self, graph: TaskGraph) -> Candidates:
        """Every edge of ``graph`` as the grounded actions (or STOP) that take it."""
        index = {name: k for k, name in enumerate(self.objects)}
        grounded: dict[str, list[str]] = {}
        for action in self.actions:
            grounded.setdefault(node_of(action), []).append(action)
        names, rows = [], []
        for i, j in sorted(graph.edges):
            for name in [STOP] if j == graph.end else grounded.get(graph.nodes[j], []):
                schema, args = (STOP, ()) if name == STOP else split_atom(name)
                padded = [index[a] for a in args] + [len(index)] * (ARITY - len(args))
                names.append(name)
                rows.append([i, j, self.operators.index(schema), *padded])
        return Candidates(tuple(names), torch.as_tensor(rows, dtype=torch.int64).reshape(-1, 5))


@dataclass(frozen=True, eq=False)
class PreparedGraph:
    """A test task's graph, completed or not, with what the engine reads at every step."""

    graph: TaskGraph
    arguments: torch.Tensor
    h: torch.Tensor
    candidates: Candidates
    added: int  # edges completion added to the demonstrated ones


@dataclass(frozen=True, eq=False)
class NeuralTaskGraph:
    network: NTGNetwork
    config: NTGConfig

    @classmethod
    def fit(
        cls, dataset: Dataset, actions: Sequence[str], config: NTGConfig = NTGConfig()
    ) -> NeuralTaskGraph:
        """Graph completion and the execution engine, trained together on ``dataset``."""
        signature = Signature.of(dataset)
        labelling = SymbolicStates.of(signature)
        x = np.concatenate([d.states for d in dataset.demos])
        with torch.random.fork_rng(), torch_threads(1):
            torch.manual_seed(config.seed)
            network = NTGNetwork(signature, actions, config, *field_statistics(signature, x))
            layout, orders = StateLayout(signature.objects), random.Random(config.seed)
            examples = [
                example
                for demo in dataset.demos
                for example in _examples(network, labelling, layout, demo, config.reorderings, orders)
            ]
            imitate(
                network,
                len(examples),
                config.schedule,
                lambda batch: _loss(network, [examples[k] for k in batch.tolist()]),
            )
        return cls(network, config)

    def prepare(self, demo: Demonstration, complete: bool = True) -> PreparedGraph:
        """The graph of ``demo``'s task: the path of the actions the interpreter reads off its
        states (its annotation is not read), completed unless ``complete`` is false (the
        ablation)."""
        network = self.network
        with torch.no_grad(), torch_threads(1):
            observed = network.embed(torch.as_tensor(demo.states, dtype=torch.float32))
            steps = torch.arange(len(demo.states) - 1)
            read = network.interpret(observed, steps).argmax(dim=1).tolist()
            graph = TaskGraph.of_demonstration([network.actions[k] for k in read])
            features, arguments, adjacency = network.node_tensors(graph)
            h = network.nodes(features, adjacency)
            added = 0
            if complete:
                pairs = _allowed_pairs(graph)
                probability = torch.sigmoid(network.complete(h, pairs)).numpy()
                extra = [
                    (i, j)
                    for (i, j), p in zip(pairs.tolist(), probability, strict=True)
                    if p > self.config.threshold and (i, j) not in graph.edges
                ]
                graph = graph.with_edges(extra)
                added = len(extra)
        return PreparedGraph(graph, arguments, h, network.candidates(graph), added)

    def next_action(self, prepared: PreparedGraph, state: np.ndarray, excluded: Sequence[str] = ()) -> str:
        """The most probable next action (or ``STOP``) in ``state``, among those not ``excluded``:
        Σ_i P(node i | state) · P(action | node i, state)."""
        network, candidates = self.network, prepared.candidates
        with torch.no_grad(), torch_threads(1):
            observed = network.embed(torch.as_tensor(state[None], dtype=torch.float32))
            count = len(prepared.h)
            pairs = torch.stack([torch.zeros(count, dtype=torch.int64), torch.arange(count)], dim=1)
            at = torch.softmax(network.localise(observed, prepared.h, prepared.arguments, pairs), dim=0)
            rows = candidates.rows
            logits = network.transitions(observed, prepared.h, _at_step(rows, 0))
        source = rows[:, 0].numpy()
        logits = logits.numpy().astype(np.float64)
        probability = np.zeros(len(logits))
        for i in np.unique(source):
            own = source == i
            weights = np.exp(logits[own] - logits[own].max())
            probability[own] = at[int(i)].item() * weights / weights.sum()
        names = sorted(set(candidates.names))
        where = {name: k for k, name in enumerate(names)}
        total = np.zeros(len(names))
        np.add.at(total, [where[n] for n in candidates.names], probability)
        for name in excluded:
            if name in where:
                total[where[name]] = -1.0
        return names[int(np.argmax(total))]

    def save(self, path: str | Path) -> Path:
        return save_network(path, self.network, config=asdict(self.config))

    @classmethod
    def load(cls, path: str | Path, dataset: Dataset) -> NeuralTaskGraph:
        """Weights saved by :meth:`save`, for a model of ``dataset``'s signature."""

        def build(signature: Signature, content: dict, mean: np.ndarray, std: np.ndarray) -> nn.Module:
            return NTGNetwork(signature, content["actions"], NTGConfig(**content["config"]), mean, std)

        network, content = load_network(path, dataset, build)
        return cls(network, NTGConfig(**content["config"]))


def _gathered(module: nn.Sequential, parts: Sequence[tuple[torch.Tensor, torch.Tensor]]) -> torch.Tensor:
    """``module(cat([table[index] for table, index in parts]))``, one logit per row, computed
    as the SGN's predicate modules are (networks._predicate_logits): the first layer on a
    concatenation is a sum of one product per part, so each part's product is taken once
    per distinct input and gathered per row — most rows here share their parts."""
    first, rest = module[0], module[1:]
    hidden = first.bias
    weights = first.weight.split([table.shape[-1] for table, _ in parts], dim=1)
    for (table, index), weight in zip(parts, weights, strict=True):
        hidden = hidden + (table @ weight.T)[index]
    return rest(hidden).squeeze(-1)


def _apart(observed: torch.Tensor, steps: torch.Tensor, arguments: torch.Tensor) -> torch.Tensor:
    """(rows, 1): the distance between the two arguments' standardised positions in
    observation ``steps[r]``, 0 for an action of one argument.  The SGN's object views give
    each object the others' positions relative to it; the engine reads two given objects,
    whose relation (an item in a container, a cube on a cube) is their distance first."""
    positions = observed[..., -3:]
    first, second = positions[steps, arguments[:, 0]], positions[steps, arguments[:, 1]]
    present = arguments[:, 1] != observed.shape[1] - 1
    return ((first - second).norm(dim=-1) * present)[:, None]


def _moves(observed: torch.Tensor, before: torch.Tensor, arguments: torch.Tensor) -> torch.Tensor:
    """(rows, 3): what the interpreter reads of an action between observation ``before[r]``
    and the next: its arguments' distance before and after, and how far the first moved."""
    positions = observed[..., -3:]
    moved = (positions[before + 1, arguments[:, 0]] - positions[before, arguments[:, 0]]).norm(dim=-1)
    return torch.cat(
        [_apart(observed, before, arguments), _apart(observed, before + 1, arguments), moved[:, None]], 1
    )


def _allowed_pairs(graph: TaskGraph) -> torch.Tensor:
    """int64 (P, 2): every pair of nodes that could be an edge of ``graph``."""
    count = len(graph.nodes)
    pairs = [(i, j) for i in range(count) for j in range(count) if graph.allowed(i, j)]
    return torch.as_tensor(pairs, dtype=torch.int64).reshape(-1, 2)


def _at_step(rows: torch.Tensor, step: int) -> torch.Tensor:
    """Candidate rows with the observation they are scored in as a first column."""
    return torch.cat([torch.full((len(rows), 1), step, dtype=torch.int64), rows], dim=1)


def _examples(
    network: NTGNetwork,
    labelling: SymbolicStates,
    layout: StateLayout,
    demo: Demonstration,
    reorderings: int,
    rng: random.Random,
) -> list[Example]:
    """A training demonstration, as executed and along up to ``reorderings`` other valid
    orders of its task (drawn by ``rng``; grounding/reordering.py composes their
    observations from the demonstration's states): the engine then sees the states a test
    scene that starts elsewhere passes through — a wrong item left in its container once
    another is placed — which the expert's order never shows.  Each has the demonstrated
    graph (completion's input), the complete graph of the task (completion's target), and
    the candidates of every step."""
    task, index = labelling.task, labelling.task.atom_index
    graph = TaskGraph.of_demonstration(demo.actions)
    start = task.derive(index[a] for a in demo.atoms(0, labelling.vocabulary))
    goal = frozenset(index[a] for a in demo.task["goal"])
    orders = ValidOrders(graph, task, start, goal)
    executed = [(demo.actions, demo.states)]
    seen = {demo.actions}
    for _ in range(3 * reorderings):  # draws repeat, and some orders cannot be composed
        if len(executed) > reorderings or (order := orders.sample(rng)) is None:
            break
        states = None if order in seen else reordered_states(layout, demo.states, demo.actions, order)
        seen.add(order)
        if states is not None:
            executed.append((order, states))
    complete = graph.with_edges(orders.edges() - graph.edges)
    pairs = _allowed_pairs(graph)
    target = torch.as_tensor([float(tuple(p) in complete.edges) for p in pairs.tolist()])
    # the engine learns to choose among every edge the graph could have, not only the true
    # ones: at test time it chooses among the edges completion predicted, right or wrong
    every = network.candidates(graph.with_edges(map(tuple, pairs.tolist())))
    features, arguments, adjacency = network.node_tensors(graph)
    node = {name: k for k, name in enumerate(graph.nodes)}
    examples = []
    for actions, states in executed:
        blocks, counts, valid = [], [], []
        continuing = orders.next_actions(actions)
        path = (0, *[node[node_of(a)] for a in actions], graph.end)
        for step, here in enumerate(path[:-1]):
            mine = (every.rows[:, 0] == here).nonzero().squeeze(1)
            names = [every.names[k] for k in mine.tolist()]
            valid += [name in continuing[step] or (name == STOP and not continuing[step]) for name in names]
            blocks.append(_at_step(every.rows[mine], step))
            counts.append(len(mine))
        examples.append(
            Example(
                graph=graph,
                path=path,
                states=torch.as_tensor(states, dtype=torch.float32),
                features=features,
                arguments=arguments,
                adjacency=adjacency,
                pairs=pairs,
                target=target,
                candidates=torch.cat(blocks),
                counts=counts,
                valid=torch.as_tensor(valid),
                annotated=torch.as_tensor([network.actions.index(a) for a in actions], dtype=torch.int64),
            )
        )
    return examples


def _loss(network: NTGNetwork, batch: Sequence[Example]) -> torch.Tensor:
    """Interpretation (cross-entropy: the annotated action of each transition), completion
    (binary cross-entropy over the allowed pairs), localisation (cross-entropy: the
    demonstrated node) and edge classification (the probability the current node's
    outgoing edges give to the actions that continue a valid order — the demonstrated one
    and its alternatives of the complete graph: imitation of the expert alone never shows
    an item fixed after another, which a test scene needs), summed.  The batch's graphs
    are numbered one after the other, as one graph of disconnected parts."""
    observed = network.embed(torch.cat([e.states for e in batch]))
    first_state = np.cumsum([0] + [len(e.states) for e in batch])
    first_node = np.cumsum([0] + [len(e.graph.nodes) for e in batch])
    h = network.nodes(torch.cat([e.features for e in batch]), torch.block_diag(*[e.adjacency for e in batch]))
    completion = nn.functional.binary_cross_entropy_with_logits(
        network.complete(h, torch.cat([e.pairs + int(first_node[k]) for k, e in enumerate(batch)])),
        torch.cat([e.target for e in batch]),
    )
    located, at, sizes = [], [], []
    for k, example in enumerate(batch):
        steps, nodes = len(example.states), len(example.graph.nodes)
        grid = torch.cartesian_prod(torch.arange(steps), torch.arange(nodes))
        located.append(grid + torch.as_tensor([int(first_state[k]), int(first_node[k])]))
        at.append(grid[:, 1] == torch.as_tensor(example.path[:-1]).repeat_interleave(nodes))
        sizes += [nodes] * steps
    localisation = _segment_likelihood(
        network.localise(observed, h, torch.cat([e.arguments for e in batch]), torch.cat(located)),
        sizes,
        torch.cat(at),
    )
    shift = torch.as_tensor(
        [[int(first_state[k]), int(first_node[k]), int(first_node[k]), 0, 0, 0] for k in range(len(batch))]
    )
    rows = torch.cat([e.candidates + shift[k] for k, e in enumerate(batch)])
    classification = _segment_likelihood(
        network.transitions(observed, h, rows),
        [c for e in batch for c in e.counts],
        torch.cat([e.valid for e in batch]),
    )
    transitions = torch.cat(
        [torch.arange(len(e.annotated)) + int(first_state[k]) for k, e in enumerate(batch)]
    )
    interpretation = nn.functional.cross_entropy(
        network.interpret(observed, transitions), torch.cat([e.annotated for e in batch])
    )
    return interpretation + completion + localisation + classification


def _segment_likelihood(logits: torch.Tensor, sizes: Sequence[int], right: torch.Tensor) -> torch.Tensor:
    """Mean over consecutive segments of ``logits`` (of ``sizes``, each a softmax) of minus
    the log probability of the segment's ``right`` entries (bool, aligned with ``logits``)."""

    def padded(values: torch.Tensor) -> torch.Tensor:
        parts = list(values.split(list(sizes)))
        return nn.utils.rnn.pad_sequence(parts, batch_first=True, padding_value=-math.inf)

    every = padded(logits)
    return (every.logsumexp(dim=1) - padded(logits.masked_fill(~right, -math.inf)).logsumexp(dim=1)).mean()
