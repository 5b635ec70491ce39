"""The closed loop, the paper's Algorithm 2: observe, plan, execute, observe again, re-plan.

From the test scene's start the controller decides a plan (SGN → belief → planner, for
the planning methods); the loop executes it in the simulator until an action is rejected
(its precondition is false in the scene: nothing happened) or the plan ends, observes the
new state, and asks again.  The episode ends when

- ``done``: the controller has nothing left to do (an empty plan: it believes the goal
  reached; the policy chose STOP);
- ``no-plan``: the planner returned no plan: SP found none (an invalid discretised state
  or goal, or the expansion limit), CP found no attempt that brings the belief closer to
  the goal distribution (the belief search's "unsolved");
- ``iterations``: ``max_iterations`` plans were made (controllers that decide once per
  action, the policy, are bounded by the action budget instead);
- ``budget``: ``max_actions`` actions were executed (rejected attempts count).

Success is judged afterwards by the simulator's ground truth (``Protocol.success``), never
by the controller's belief; the loop never peeks at it to stop early.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from probplan.experiment.methods import Observation
from probplan.experiment.protocol import Protocol, TestInstance

MAX_ITERATIONS = 10


@dataclass(frozen=True)
class Episode:
    reached: bool
    strict: bool
    stop: str  # done, no-plan, iterations, budget
    iterations: int  # decisions made
    executed: int  # actions attempted in the scene
    rejected: int  # attempts whose precondition the scene found false
    plan_seconds: float  # in the controller (SGN reading and planning)
    seconds: float  # the whole episode, simulation included


def truth_vector(env: Any, vocabulary: tuple[str, ...]) -> np.ndarray:
    symbols = env.symbols()
    return np.fromiter((a in symbols for a in vocabulary), dtype=np.float64, count=len(vocabulary))


def run_episode(
    env: Any,
    protocol: Protocol,
    instance: TestInstance,
    control: Any,
    vocabulary: tuple[str, ...],
    *,
    max_iterations: int = MAX_ITERATIONS,
    max_actions: int | None = None,
) -> Episode:
    """One episode of ``control`` on ``instance``'s test scene; ``env`` is reset here."""
    start = time.perf_counter()
    budget = protocol.max_actions if max_actions is None else max_actions
    state = env.reset(instance.demo.task, seed=instance.scene_seed, **instance.scene_options)
    failed: list[str] = []
    iterations = executed = rejected = 0
    plan_seconds = 0.0
    stop = "iterations"
    while control.per_step or iterations < max_iterations:
        if executed >= budget:
            stop = "budget"
            break
        clock = time.perf_counter()
        decision = control.decide(Observation(state, truth_vector(env, vocabulary), tuple(failed)))
        plan_seconds += time.perf_counter() - clock
        iterations += 1
        if decision.actions is None:
            stop = "no-plan"
            break
        if not decision.actions:
            stop = "done"
            break
        for action in decision.actions:
            if executed >= budget:
                break
            outcome = env.execute(action)
            executed += 1
            state = outcome.state
            if not outcome.succeeded:
                rejected += 1
                failed.append(outcome.action)
                break
            failed.clear()
    success = protocol.success(env, instance.demo.task)
    return Episode(
        reached=success.reached,
        strict=success.strict,
        stop=stop,
        iterations=iterations,
        executed=executed,
        rejected=rejected,
        plan_seconds=plan_seconds,
        seconds=time.perf_counter() - start,
    )
