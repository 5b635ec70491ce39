"""SGN data: small recorded datasets for the SGN tests, and Algorithm 1's labels checked on them.

The datasets are recorded once per test process (``small_dataset`` is cached) in scenes
with few objects, so the SGN tests train in seconds.  Algorithm 1 computes the symbolic
state of every step from the initial state and the annotated actions through the compiled
task; on noise-free demonstrations that must be exactly what the simulator's geometry says.
"""

from __future__ import annotations

import dataclasses
from functools import cache

import numpy as np
import pytest
import torch

from probplan.errors import InputError
from probplan_grounding.labels import AnnotationError, SymbolicStates, dataset_labels
from probplan_grounding.signature import Signature, layout_objects
from probplan_sim.dataset import Dataset

torch.set_num_threads(1)


@cache
def small_dataset(domain: str, count: int = 4) -> Dataset:
    """``count`` demonstrations: 4 cubes (some starting in towers) or 4 items (2 preplaced)."""
    from probplan_sim import BlockStackingEnv, ObjectSortingEnv, record

    if domain == "stacking":
        with BlockStackingEnv(4) as env:
            demos = [record(env, seed=seed, towers=seed % 2 == 1) for seed in range(count)]
            return Dataset.of(env, demos)
    with ObjectSortingEnv(4) as env:
        demos = [record(env, seed=seed, preplaced=2) for seed in range(count)]
        return Dataset.of(env, demos)


@pytest.mark.parametrize("domain", ["stacking", "sorting"])
def test_algorithm_1_labels_equal_the_simulators_ground_truth(domain):
    dataset = small_dataset(domain)
    labels = dataset_labels(dataset, Signature.of(dataset))
    truth = np.concatenate([demo.truth for demo in dataset.demos])
    assert labels.shape == truth.shape
    assert np.array_equal(labels, truth)
    assert labels.any(axis=0).sum() > len(dataset.vocabulary) // 4  # many atoms change


def test_the_towers_demonstrations_unstack():
    """Otherwise the label test would never apply unstack (its labels start from towers)."""
    actions = [a for demo in small_dataset("stacking").demos for a in demo.actions]
    assert any(a.startswith("(unstack") for a in actions)
    assert any(
        a.startswith("(pick-from-container") for d in small_dataset("sorting").demos for a in d.actions
    )


def test_labels_cover_atoms_the_task_would_compile_away():
    """(on a a) can never hold and (handempty) may never change: both stay labelled atoms."""
    signature = Signature.of(small_dataset("stacking"))
    states = SymbolicStates.of(signature)
    assert set(states.task.atoms) == set(signature.vocabulary)
    rows = states(frozenset({"(ontable cube_0)", "(clear cube_0)", "(handempty)"}), ())
    assert rows.shape == (1, len(signature.vocabulary))
    true = {signature.vocabulary[j] for j in np.nonzero(rows[0])[0]}
    assert true == {"(ontable cube_0)", "(clear cube_0)", "(handempty)"}


def test_an_action_that_does_not_apply_is_an_annotation_error():
    states = SymbolicStates.of(Signature.of(small_dataset("stacking")))
    start = frozenset(
        {"(ontable cube_0)", "(clear cube_0)", "(ontable cube_1)", "(clear cube_1)", "(handempty)"}
    )
    rows = states(start, ["(pick-up cube_0)", "(stack cube_0 cube_1)"])
    assert rows.shape[0] == 3
    with pytest.raises(
        AnnotationError, match=r"step 2: \(stack cube_1 cube_0\) does not apply.*holding cube_1"
    ):
        states(start, ["(pick-up cube_0)", "(stack cube_1 cube_0)"], "demo 7")
    with pytest.raises(AnnotationError, match="step 1: .*no action"):
        states(start, ["(fly cube_0)"])
    with pytest.raises(AnnotationError, match="outside the vocabulary"):
        states(start | {"(on cube_0 cube_9)"}, [])


def test_a_demonstration_whose_actions_do_not_fit_its_states_is_reported():
    dataset = small_dataset("stacking")
    demo = dataset.demos[0]
    broken = dataclasses.replace(demo, actions=(demo.actions[1], *demo.actions[1:]))
    with pytest.raises(AnnotationError, match=r"demonstration 0 .*step 1"):
        dataset_labels(dataclasses.replace(dataset, demos=(broken,)), Signature.of(dataset))


def test_signature_reads_objects_and_types_off_the_dataset():
    signature = Signature.of(small_dataset("sorting"))
    assert signature.domain == "sorting"
    assert signature.typed_objects == {
        **{f"item_{i}": "item" for i in range(4)},
        **{f"container_{i}": "container" for i in range(4)},
    }
    assert [p.name for p in signature.predicates] == ["handempty", "holding", "in", "ontable"]
    inside = signature.predicates[2]
    for column, (item, container) in zip(inside.columns, inside.arguments, strict=True):
        assert (
            signature.vocabulary[column] == f"(in {signature.objects[item]} {signature.objects[container]})"
        )
    with pytest.raises(InputError, match="not contiguous"):
        layout_objects(("a.x", "b.x", "a.y"))
