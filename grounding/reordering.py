"""The observations of a demonstrated task executed in another valid order, composed from
the demonstration's own states — NTG's training along the complete graph's other paths.

A demonstration shows one order of its task's steps; a test scene often needs another (a
sorting scene with an item in a wrong container and others on the table: the expert of the
training demonstrations fixes wrong items first, so no training state has a wrong item left
once another item is placed).  NTG trains its execution engine by imitation along the task
graph, whose other orders a training task's annotation gives (grounding/task_graph.py,
``ValidOrders``); this module gives the observations along such an order without the
simulator, object by object, from the states the demonstration recorded:

- every action of our domains moves its first argument (a pick lifts it, a placement puts
  it down), and where it ends depends on the action and on its other arguments only (the
  container put into, the cube stacked on); so after an object's k-th move in the new order,
  its pose is its pose after its k-th move in the demonstration — provided that move is the
  same action and the other arguments have moved as often as they had there (else the order
  is not composed: a cube stacked on a cube standing elsewhere would float);
- an object not moved yet is where the demonstration's first state has it;
- the gripper is where the demonstration left it after the same action (its position and
  whether it holds something follow from that action alone);
- two objects the demonstration moves whose centres come closer than :data:`OVERLAP` (a
  placement the demonstration made into a slot another object still occupies in the new
  order) make the order not composable either.

The symbolic state of each composed observation is the one the domain's model predicts
along the order (``ValidOrders`` applies the actions), as the scene's geometry reads it:
each object's pose is one the scene had in the same relation to the same other objects.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

import numpy as np

from probplan_sim.env import StateLayout
from probplan_sim.symbolic import split_atom

# closer than this, two objects' centres overlap: items are about 4 cm, cubes 5 cm, a
# container's slots 4.8 cm apart
OVERLAP = 0.03


def reordered_states(
    layout: StateLayout, states: np.ndarray, actions: Sequence[str], order: Sequence[str]
) -> np.ndarray | None:
    """(len(order) + 1, state size): the observations before each action of ``order`` and
    after the last, composed from the demonstration's ``states`` and ``actions`` (the same
    actions as ``order``, in another order); None where the composition does not hold."""
    moves: dict[str, list[int]] = {}  # per object, the demonstration steps that moved it
    before: list[Counter] = []  # per demonstration step, how often each object had moved
    count: Counter = Counter()
    for t, action in enumerate(actions):
        before.append(count.copy())
        mover = split_atom(action)[1][0]
        moves.setdefault(mover, []).append(t)
        count[mover] += 1
    composed = np.repeat(states[:1], len(order) + 1, axis=0)
    count = Counter()
    movers = sorted(moves)
    for u, action in enumerate(order, start=1):
        mover, *others = split_atom(action)[1]
        if count[mover] >= len(moves.get(mover, ())):
            return None
        t = moves[mover][count[mover]]
        if actions[t] != action or any(count[o] != before[t][o] for o in others):
            return None
        count[mover] += 1
        composed[u] = composed[u - 1]
        composed[u, layout.pose(mover)] = states[t + 1, layout.pose(mover)]
        composed[u, layout.gripper] = states[t + 1, layout.gripper]
        if _overlapping(layout, composed[u], movers):
            return None
    return composed


def _overlapping(layout: StateLayout, state: np.ndarray, objects: Sequence[str]) -> bool:
    centres = np.array([state[layout.pose(o)][:3] for o in objects])
    gaps = np.linalg.norm(centres[:, None] - centres[None], axis=-1)
    return bool((gaps[np.triu_indices(len(objects), 1)] < OVERLAP).any())
