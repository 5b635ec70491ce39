"""The environments against the planner's semantics: actions, failures, stability, seeds."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from probplan.ground import ground
from probplan_sim import symbolic
from probplan_sim.env import StateLayout
from probplan_sim.sorting import ObjectSortingEnv
from probplan_sim.stacking import BlockStackingEnv
from probplan_sim.symbolic import ActionError
from probplan_sim.tasks import StackingTask

ACTIONS_PER_DOMAIN = 200
BOTH_DOMAINS = pytest.mark.parametrize(
    "make_env, options",
    [(BlockStackingEnv, {"towers": True}), (ObjectSortingEnv, {"preplaced": 4})],
    ids=["stacking", "sorting"],
)
RESET_EVERY = 25


def full_task(env):
    """The planner's task from the scene, every reachable action kept (no relevance pruning)."""
    return ground(symbolic.load_domain(env.domain_name), env.problem(), prune_irrelevant=False)


def observed(env, task):
    """The scene's atoms as a state of the planner's task."""
    atoms = env.symbols()
    assert atoms <= task.atom_index.keys(), f"atoms outside the task: {atoms - task.atom_index.keys()}"
    return task.derive(task.atom_index[a] for a in atoms)


def random_walk_agreement(env, reset_options, seed):
    """Execute random applicable actions; compare the scene's atoms with the planner's successor.

    The planner's task is grounded (without relevance pruning) from each fresh scene; its
    ``Task.successor`` of the atoms read before an action is the prediction for after it.
    """
    rng = np.random.default_rng(seed)
    agreed, mismatches = 0, []
    for episode in range(ACTIONS_PER_DOMAIN // RESET_EVERY):
        env.reset(seed=seed * 1000 + episode, **reset_options[episode % len(reset_options)])
        task = full_task(env)
        for _ in range(RESET_EVERY):
            before = observed(env, task)
            applicable = [a for a in task.actions if task.applicable(before, a)]
            action = applicable[rng.integers(len(applicable))]
            outcome = env.execute(action.name)
            assert outcome.succeeded, (action.name, outcome.reason)
            predicted, after = task.successor(before, action), observed(env, task)
            if predicted == after:
                agreed += 1
            else:
                mismatches.append(
                    (
                        action.name,
                        sorted(task.atoms[i] for i in predicted - after),
                        sorted(task.atoms[i] for i in after - predicted),
                    )
                )
    return agreed, mismatches


@pytest.mark.parametrize(
    "make_env, reset_options",
    [
        (BlockStackingEnv, [{"towers": False}, {"towers": True}]),
        (ObjectSortingEnv, [{"preplaced": 0}, {"preplaced": 4}, {"preplaced": 8}]),
    ],
    ids=["stacking", "sorting"],
)
@pytest.mark.parametrize("noise", [0.0, 0.005], ids=["exact", "noise-5mm"])
def test_geometry_agrees_with_the_planners_prediction_after_random_actions(make_env, reset_options, noise):
    with make_env(placement_noise=noise) as env:
        agreed, mismatches = random_walk_agreement(env, reset_options, seed=7)
    total = agreed + len(mismatches)
    print(f"{env.domain_name}, noise {noise}: {agreed}/{total} as predicted; mismatches: {mismatches}")
    assert total == ACTIONS_PER_DOMAIN
    assert agreed >= 0.99 * total, mismatches


def build(env, actions):
    for action in actions:
        outcome = env.execute(action)
        assert outcome.succeeded, (action, outcome.reason)


TWO_TOWERS_OF_FOUR = StackingTask(
    "two-fours",
    (
        ("cube_1", "cube_0"),
        ("cube_2", "cube_1"),
        ("cube_3", "cube_2"),
        ("cube_5", "cube_4"),
        ("cube_6", "cube_5"),
        ("cube_7", "cube_6"),
    ),
)


def stack_actions(task):
    return [
        a
        for tower in task.towers()
        for upper in tower[1:]
        for a in (f"(pick-up {upper})", f"(stack {upper} {tower[tower.index(upper) - 1]})")
    ]


def test_towers_of_the_task_sets_height_stay_standing():
    with BlockStackingEnv() as env:
        env.reset(TWO_TOWERS_OF_FOUR, seed=3)
        build(env, stack_actions(TWO_TOWERS_OF_FOUR))
        assert env.goal() <= env.symbols()
        atoms, state = env.symbols(), env.state()
        for _ in range(5 * 240):  # five more simulated seconds
            p.stepSimulation(physicsClientId=env.world.client)
        assert env.symbols() == atoms
        positions = np.array([state[env.layout.pose(c)][:3] for c in env.names])
        now = np.array([env.state()[env.layout.pose(c)][:3] for c in env.names])
        assert np.abs(now - positions).max() < 0.002  # metres


def test_initial_towers_stand_and_are_what_the_symbols_say():
    with BlockStackingEnv() as env:
        for seed in range(5):
            env.reset(seed=seed, towers=True)
            atoms = env.symbols()
            for _ in range(240):
                p.stepSimulation(physicsClientId=env.world.client)
            assert env.symbols() == atoms
            on = [a for a in atoms if a.startswith("(on ")]
            ontable = [a for a in atoms if a.startswith("(ontable ")]
            assert len(on) + len(ontable) == len(env.names)  # every cube rests on exactly one thing


@BOTH_DOMAINS
def test_same_seed_same_states_in_two_environments_of_one_process(make_env, options):
    first, second = make_env(), make_env()
    try:
        trajectories = []
        for env in (first, second):
            env.reset(seed=11, **options)
            task = full_task(env)
            rng = np.random.default_rng(5)
            states = [env.state()]
            for _ in range(12):
                now = observed(env, task)
                choices = [a for a in task.actions if task.applicable(now, a)]
                states.append(env.execute(choices[rng.integers(len(choices))].name).state)
            trajectories.append(np.array(states))
        assert np.array_equal(trajectories[0], trajectories[1])
        # and a reset after all that history gives the same scene again
        assert np.array_equal(first.reset(seed=11, **options), trajectories[0][0])
    finally:
        first.close()
        second.close()


def test_different_seeds_give_different_scenes():
    with BlockStackingEnv() as env:
        assert not np.array_equal(env.reset(seed=1), env.reset(seed=2))


@BOTH_DOMAINS
def test_an_action_whose_precondition_is_false_changes_nothing(make_env, options):
    with make_env() as env:
        failures = 0
        for seed in range(4):
            env.reset(seed=seed, **options)
            task = full_task(env)
            rng = np.random.default_rng(seed)
            for _ in range(10):
                now = observed(env, task)
                inapplicable = [a for a in task.actions if not task.applicable(now, a)]
                applicable = [a for a in task.actions if task.applicable(now, a)]
                state, atoms = env.state(), env.symbols()
                action = inapplicable[rng.integers(len(inapplicable))]
                outcome = env.execute(action.name)
                assert not outcome.succeeded and outcome.reason.startswith("precondition false:")
                assert np.array_equal(outcome.state, state) and np.array_equal(env.state(), state)
                assert env.symbols() == atoms == outcome.symbols
                failures += 1
                env.execute(applicable[rng.integers(len(applicable))].name)  # move on
        assert failures == 40


def test_failure_reason_names_the_false_literals():
    with BlockStackingEnv() as env:
        env.reset(seed=0)
        build(env, ["(pick-up cube_1)", "(stack cube_1 cube_0)"])
        outcome = env.execute("(unstack cube_0 cube_1)")
        assert not outcome.succeeded
        assert outcome.reason == "precondition false: (on cube_0 cube_1) (clear cube_0)"  # domain order


@pytest.mark.parametrize(
    "action, message",
    [
        ("(fly cube_0)", "no action 'fly'"),
        ("(stack cube_0)", "takes 2 arguments"),
        ("(pick-up cube_9)", "unknown object 'cube_9'"),
        ("pick-up cube_0", "expected an action"),
        ("()", "expected an action"),
    ],
)
def test_malformed_actions_are_errors_not_failures(action, message):
    with BlockStackingEnv() as env:
        env.reset(seed=0)
        with pytest.raises(ActionError, match=message):
            env.execute(action)


def test_wrongly_typed_argument_is_an_error():
    with ObjectSortingEnv() as env:
        env.reset(seed=0)
        with pytest.raises(ActionError, match="container_0 is a container"):
            env.execute("(pick-from-table container_0)")


def test_actions_are_case_insensitive_and_reported_in_lower_case():
    with BlockStackingEnv() as env:
        env.reset(seed=0)
        outcome = env.execute("(PICK-UP Cube_3)")
        assert outcome.succeeded and outcome.action == "(pick-up cube_3)"
        assert "(holding cube_3)" in env.symbols()


def test_state_layout_and_gripper_entries():
    with BlockStackingEnv(blocks=3) as env:
        state = env.reset(seed=0)
        layout = env.layout
        assert layout == StateLayout(("cube_0", "cube_1", "cube_2"))
        assert state.shape == (layout.size,) == (3 * 7 + 4,) and state.dtype == np.float64
        assert layout.labels()[layout.pose("cube_1")][0] == "cube_1.x"
        assert state[layout.gripper][3] == 0.0
        held = env.execute("(pick-up cube_1)").state
        assert held[layout.gripper][3] == 1.0
        assert held[layout.pose("cube_1")][2] > 0.625 + 0.2  # lifted to the carry height
        quaternions = state[: 3 * 7].reshape(3, 7)[:, 3:]
        assert np.allclose(np.linalg.norm(quaternions, axis=1), 1.0)


def test_preplaced_items_start_in_right_and_in_wrong_containers():
    right = wrong = 0
    with ObjectSortingEnv() as env:
        for seed in range(8):
            env.reset(seed=seed, preplaced=5)
            atoms = env.symbols()
            inside = [a for a in atoms if a.startswith("(in ")]
            assert len(inside) == 5
            assert len([a for a in atoms if a.startswith("(ontable ")]) == 3
            right += sum(a in env.goal() for a in inside)
            wrong += sum(a not in env.goal() for a in inside)
    # a wrong one needs pick-from-container, a right one no action: unlike a demo from the table
    assert right > 0 and wrong > 0


def test_placement_noise_moves_placements_and_stays_deterministic():
    def run(noise):
        with BlockStackingEnv(placement_noise=noise) as env:
            env.reset(seed=0)
            build(env, ["(pick-up cube_1)", "(stack cube_1 cube_0)"])
            return env.state()

    exact, noisy, again = run(0.0), run(0.01), run(0.01)
    assert np.array_equal(noisy, again)
    layout = StateLayout(tuple(f"cube_{i}" for i in range(8)))
    offset = np.abs(noisy[layout.pose("cube_1")][:2] - exact[layout.pose("cube_1")][:2]).max()
    assert 1e-4 < offset < 0.05


@pytest.mark.parametrize(
    "make_env",
    [
        lambda: BlockStackingEnv(blocks=1),
        lambda: BlockStackingEnv(blocks=12),
        lambda: ObjectSortingEnv(items=4),
    ],
    ids=["1-cube", "12-cubes", "4-items"],
)
def test_other_scene_sizes_start_at_rest_and_execute_as_predicted(make_env):
    with make_env() as env:
        env.reset(seed=2)
        atoms = env.symbols()
        if env.domain_name == "blocksworld":
            assert atoms == {"(handempty)"} | {f"({p} {c})" for c in env.names for p in ("ontable", "clear")}
        else:
            assert atoms == {"(handempty)"} | {f"(ontable {i})" for i in env.item_names}
        task = full_task(env)
        rng = np.random.default_rng(0)
        for _ in range(20):
            before = observed(env, task)
            choices = [a for a in task.actions if task.applicable(before, a)]
            action = choices[rng.integers(len(choices))]
            assert env.execute(action.name).succeeded
            assert observed(env, task) == task.successor(before, action), action.name


def test_placements_come_to_rest_before_the_step_budget():
    steps = []
    with ObjectSortingEnv() as env:
        settle = env.world.settle

        def counted(*args, **kwargs):
            steps.append(settle(*args, **kwargs))
            return steps[-1]

        env.world.settle = counted
        for seed in (1, 8, 9, 13):  # scenes where a resting pyramid once kept "moving"
            env.reset(seed=seed)
            for i in range(8):
                target = f"container_{env.task.target(i)}"
                for action in (f"(pick-from-table item_{i})", f"(put-in item_{i} {target})"):
                    env.execute(action)
        assert max(steps) < env.world.physics.settle_max_steps, sorted(steps)[-5:]


def test_convex_shapes_carry_their_mass_at_the_centroid():
    from probplan_sim.shapes import ConvexMesh

    assert np.allclose(ConvexMesh.pyramid(0.04, 0.04).centre_of_mass, (0.0, 0.0, -0.01))  # a quarter up
    assert np.allclose(ConvexMesh.prism(3, 0.025, 0.04).centre_of_mass, (0.0, 0.0, 0.0), atol=1e-12)
