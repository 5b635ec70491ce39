"""Recording demonstrations: plan from the scene's ground truth to the goal, execute, record.

The plan comes from the project's discrete planner on the problem the geometry defines
(the atoms read off the scene, the task's goal), optimal by default.  Execution checks
every step against the domain's prediction; if the scene diverges (a noisy placement
missed its target), the rest is planned again from the atoms the scene now shows, at most
``max_replans`` times.
"""

from __future__ import annotations

import time
from dataclasses import asdict
from typing import Any

import numpy as np

from probplan.errors import ProbplanError
from probplan.outcome import Limits, Status
from probplan_sim import symbolic
from probplan_sim.dataset import Demonstration
from probplan_sim.env import TabletopEnv

# Optimal plans, as an expert demonstrates: A* with LM-cut takes ~0.13 s on an NTP task,
# greedy search with h_FF ~0.04 s but adds ~4.5 needless actions per task (benchmarks/sim.py).
DEFAULT_SEARCH = "astar"
DEFAULT_HEURISTIC = "lmcut"


class DemoError(ProbplanError):
    """A task the planner could not solve from the scene, or an execution that kept failing."""

    exit_code = 12


def plan_actions(
    env: TabletopEnv,
    *,
    search: str = DEFAULT_SEARCH,
    heuristic: str = DEFAULT_HEURISTIC,
    time_limit: float | None = 60.0,
) -> tuple[str, ...]:
    """A plan, as action strings, from the scene's current atoms to the task's goal."""
    from probplan.ground import ground
    from probplan.search import plan

    task = ground(symbolic.load_domain(env.domain_name), env.problem())
    result = plan(task, search, heuristic, Limits.from_seconds(time_limit))
    if result.status is not Status.SOLVED or result.plan is None:
        raise DemoError(f"the planner ended with status {result.status.value} on {env.task.name}")
    return tuple(task.actions[i].name for i in result.plan)


def record(
    env: TabletopEnv,
    task: Any = None,
    *,
    seed: int = 0,
    images: bool = False,
    max_replans: int = 3,
    search: str = DEFAULT_SEARCH,
    heuristic: str = DEFAULT_HEURISTIC,
    **options: Any,
) -> Demonstration:
    """Reset ``env`` to ``task`` (drawn from ``seed`` when None) and demonstrate it."""
    seconds = {"plan": 0.0, "execute": 0.0, "render": 0.0}
    vocabulary = env.domain.vocabulary()
    column = {atom: j for j, atom in enumerate(vocabulary)}
    states: list[np.ndarray] = []
    truth: list[np.ndarray] = []
    frames: list[np.ndarray] = []

    def snapshot(state: np.ndarray, atoms: frozenset[str]) -> None:
        states.append(state)
        row = np.zeros(len(vocabulary), dtype=bool)
        row[[column[a] for a in atoms]] = True
        truth.append(row)
        if images:
            start = time.perf_counter()
            frames.append(env.render())
            seconds["render"] += time.perf_counter() - start

    snapshot(env.reset(task, seed=seed, **options), env.symbols())
    actions: list[str] = []
    plans = 0
    while not env.goal() <= env.symbols() and plans <= max_replans:
        plans += 1
        start = time.perf_counter()
        plan = plan_actions(env, search=search, heuristic=heuristic)
        seconds["plan"] += time.perf_counter() - start
        for action in plan:
            start = time.perf_counter()
            before = env.symbols()
            outcome = env.execute(action)
            seconds["execute"] += time.perf_counter() - start
            if not outcome.succeeded:  # the plan was made for this scene: a bug if it happens
                raise DemoError(f"{action} failed in the scene it was planned for: {outcome.reason}")
            actions.append(outcome.action)
            snapshot(outcome.state, outcome.symbols)
            if outcome.symbols != env.domain.successor(action, before):
                break  # the scene diverged from the plan's prediction: plan again
    return Demonstration(
        domain=env.domain_name,
        task={**asdict(env.task), "goal": sorted(env.goal())},
        seed=seed,
        options=dict(options),
        states=np.array(states),
        truth=np.array(truth),
        actions=tuple(actions),
        reached_goal=env.goal() <= env.symbols(),
        images=np.array(frames) if images else None,
        replans=max(plans - 1, 0),
        seconds={k: round(v, 6) for k, v in seconds.items()},
    )
