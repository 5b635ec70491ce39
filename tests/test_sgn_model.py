"""The SGN networks, training and inference: overfitting, seeds, parameter sharing, files, goals."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from test_sgn_data import small_dataset

from probplan.errors import InputError
from probplan_grounding.goal import AtomDynamics, recognise_goal
from probplan_grounding.grounder import SymbolGrounder
from probplan_grounding.networks import NetworkConfig, StackedMLP, build, field_statistics
from probplan_grounding.signature import Signature
from probplan_grounding.training import TrainingConfig, split_demos

torch.set_num_threads(1)

TINY = NetworkConfig(hidden=32, embedding=16)
QUICK = TrainingConfig(epochs=5, min_steps=0, validation=0.0)


def one_demo(domain: str):
    dataset = small_dataset(domain)
    return dataclasses.replace(dataset, demos=dataset.demos[:1])


@pytest.mark.parametrize("kind", ["modular", "flat"])
def test_a_small_model_overfits_a_tiny_dataset(kind):
    dataset = one_demo("stacking")
    grounder = SymbolGrounder.fit(dataset, dataclasses.replace(TINY, kind=kind))  # 1000 updates
    truth = dataset.demos[0].truth
    assert ((grounder.predict(dataset.demos[0].states) >= 0.5) == truth).all()
    assert grounder.report.train_errors == 0.0 and grounder.validation_demos == ()


def test_the_same_seed_gives_the_same_weights_and_another_seed_others():
    dataset = one_demo("sorting")
    first, second, other = (
        SymbolGrounder.fit(dataset, TINY, dataclasses.replace(QUICK, seed=seed)) for seed in (3, 3, 4)
    )
    weights = [g.network.state_dict() for g in (first, second, other)]
    assert weights[0].keys() == weights[1].keys()
    assert all(torch.equal(weights[0][k], weights[1][k]) for k in weights[0])
    assert not all(torch.equal(weights[0][k], weights[2][k]) for k in weights[0])


def test_fitting_leaves_torchs_global_random_state_and_threads_alone():
    torch.manual_seed(11)
    expected = torch.rand(3)
    torch.manual_seed(11)
    SymbolGrounder.fit(one_demo("sorting"), TINY, dataclasses.replace(QUICK, epochs=1, threads=2))
    assert torch.equal(torch.rand(3), expected)
    assert torch.get_num_threads() == 1


def modular_network(domain: str, **config):
    dataset = small_dataset(domain)
    signature = Signature.of(dataset)
    states = np.concatenate([d.states for d in dataset.demos])
    torch.manual_seed(0)
    network = build(dataclasses.replace(TINY, **config), signature, *field_statistics(signature, states))
    return signature, network.eval(), torch.as_tensor(states, dtype=torch.float32)


@pytest.mark.parametrize("domain", ["stacking", "sorting"])
def test_one_predicate_module_serves_every_atom_of_its_predicate(domain):
    """Each atom's logit is f_p(cat(g_b1, ..., g_bk)), computed here atom by atom."""
    signature, network, states = modular_network(domain)
    assert len(network.predicates) == len(signature.predicates)
    with torch.no_grad():
        logits = network(states)
        embeddings = network.embeddings(states)
        for module, predicate in zip(network.predicates, signature.predicates, strict=True):
            for column, arguments in zip(predicate.columns, predicate.arguments, strict=True):
                if len(arguments):
                    inputs = torch.cat([embeddings[:, b] for b in arguments], dim=1)
                else:
                    inputs = embeddings.mean(dim=1)
                expected = module(inputs).squeeze(-1)
                torch.testing.assert_close(logits[:, column], expected, rtol=1e-4, atol=1e-4)


def test_changing_one_predicate_module_changes_exactly_that_predicates_atoms():
    signature, network, states = modular_network("stacking")
    with torch.no_grad():
        before = network(states)
        on = [p.name for p in signature.predicates].index("on")
        network.predicates[on][-1].bias += 1.0
        after = network(states)
    changed = (after != before).any(dim=0).numpy()
    is_on = np.array([a.startswith("(on ") for a in signature.vocabulary])
    assert changed[is_on].all() and not changed[~is_on].any()


@settings(max_examples=10, deadline=None)
@given(st.permutations(range(4)))
def test_the_shared_modular_network_is_equivariant_to_renaming_objects(permutation):
    """Swapping the cubes' poses in the state swaps their atoms' probabilities alike."""
    signature, network, states = modular_network("stacking")
    moved = states.clone()
    for new, old in enumerate(permutation):
        moved[:, signature.pose_columns[new]] = states[:, signature.pose_columns[old]]
    rename = {signature.objects[old]: signature.objects[new] for new, old in enumerate(permutation)}
    column = {atom: j for j, atom in enumerate(signature.vocabulary)}
    renamed = [column[_rename(atom, rename)] for atom in signature.vocabulary]
    with torch.no_grad():
        torch.testing.assert_close(network(moved)[:, renamed], network(states), rtol=1e-4, atol=1e-4)


def _rename(atom: str, names: dict[str, str]) -> str:
    words = atom[1:-1].split()
    return "(" + " ".join([words[0], *(names[w] for w in words[1:])]) + ")"


def test_stacked_mlps_equal_their_copies_run_one_by_one():
    torch.manual_seed(0)
    stacked = StackedMLP(3, [5, 7, 2])
    inputs = torch.randn(4, 6, 3, 5)
    outputs = stacked(inputs)
    for c in range(3):
        x = inputs[..., c, :] @ stacked.weights[0][c] + stacked.biases[0][c]
        x = torch.relu(x) @ stacked.weights[1][c] + stacked.biases[1][c]
        torch.testing.assert_close(outputs[..., c, :], x)


def test_separate_object_networks_train_too():
    grounder = SymbolGrounder.fit(
        one_demo("stacking"), dataclasses.replace(TINY, shared_objects=False), QUICK
    )
    assert grounder.predict(one_demo("stacking").demos[0].states).shape[1] == len(
        grounder.signature.vocabulary
    )


def test_validation_holds_out_whole_demonstrations():
    assert split_demos(9, 0.2, 0) == (tuple(range(9)), ())
    train, held_out = split_demos(10, 0.2, 5)
    assert len(held_out) == 2 and sorted(train + held_out) == list(range(10))
    grounder = SymbolGrounder.fit(
        small_dataset("sorting"), TINY, TrainingConfig(epochs=3, min_steps=0, validation=0.5, patience=1)
    )
    assert len(grounder.validation_demos) == 2 and len(grounder.train_demos) == 2
    assert grounder.report.validation_errors is not None and grounder.report.epochs <= 3


@pytest.fixture(scope="module")
def grounder():
    return SymbolGrounder.fit(small_dataset("stacking"), TINY, TrainingConfig(epochs=20, min_steps=0))


def test_predictions_come_in_vocabulary_order_as_probabilities(grounder):
    states = small_dataset("stacking").demos[1].states
    probabilities = grounder.predict(states)
    assert probabilities.shape == (len(states), len(grounder.signature.vocabulary))
    assert ((probabilities >= 0) & (probabilities <= 1)).all()
    np.testing.assert_allclose(grounder.predict(states[2]), probabilities[2], rtol=1e-6)
    belief = grounder.belief(states[2])
    assert list(belief) == list(grounder.signature.vocabulary)
    with pytest.raises(InputError, match="has 32 entries"):
        grounder.predict(states[:, :-1])
    with pytest.raises(InputError, match="not finite"):
        grounder.predict(np.full(states.shape[1], np.nan))


def test_a_saved_model_loads_back_with_the_same_predictions(grounder, tmp_path):
    states = small_dataset("stacking").demos[0].states
    loaded = SymbolGrounder.load(grounder.save(tmp_path / "sgn.pt"))
    assert loaded.signature == grounder.signature and loaded.config == grounder.config
    assert loaded.report == grounder.report and loaded.training == grounder.training
    np.testing.assert_array_equal(loaded.predict(states), grounder.predict(states))
    np.testing.assert_array_equal(loaded.dynamics.stay_true, grounder.dynamics.stay_true)


def test_bad_model_files_are_input_errors(tmp_path):
    with pytest.raises(InputError, match="no such model file"):
        SymbolGrounder.load(tmp_path / "missing.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a model at all")
    with pytest.raises(InputError, match="not a model file"):
        SymbolGrounder.load(tmp_path / "junk.pt")
    torch.save({"format": "something-else"}, tmp_path / "other.pt")
    with pytest.raises(InputError, match="not a probplan-sgn/1 model file"):
        SymbolGrounder.load(tmp_path / "other.pt")
    torch.save({"format": "probplan-sgn/1", "signature": {}}, tmp_path / "damaged.pt")
    with pytest.raises(InputError, match="damaged"):
        SymbolGrounder.load(tmp_path / "damaged.pt")


def test_the_final_state_goal_is_the_reading_of_the_last_state(grounder):
    demo = small_dataset("stacking").demos[2]
    goal = grounder.goal_from_demo(demo, "final")
    # the demonstration is read as one batch, the last state alone: float32 matrix products
    # of different batch sizes may round differently (1e-8 seen on one CPU), nothing more
    np.testing.assert_allclose(
        np.array(list(goal.values())), grounder.predict(demo.states[-1]), rtol=1e-6, atol=1e-7
    )
    whole = grounder.goal_from_demo(demo.states, "whole")
    assert list(whole) == list(goal)
    with pytest.raises(ValueError, match="goal method"):
        grounder.goal_from_demo(demo, "first")


def hmm_by_enumeration(dynamics: AtomDynamics, readings: np.ndarray) -> np.ndarray:
    """P(x_T | readings) summed over every path of truth values, atom by atom."""
    steps, atoms = readings.shape
    result = np.zeros(atoms)
    for j in range(atoms):
        prior, stay, rise = dynamics.prior[j], dynamics.stay_true[j], dynamics.become_true[j]
        weight = {0: 0.0, 1: 0.0}
        for path in itertools.product((0, 1), repeat=steps):
            p = prior if path[0] else 1 - prior
            for a, b in itertools.pairwise(path):
                up = stay if a else rise
                p *= up if b else 1 - up
            for t, x in enumerate(path):  # the reading is a posterior under the prior
                r = readings[t, j]
                p *= r / prior if x else (1 - r) / (1 - prior)
            weight[path[-1]] += p
        result[j] = weight[1] / (weight[0] + weight[1])
    return result


probability = st.floats(0.02, 0.98)


@settings(max_examples=40, deadline=None)
@given(
    st.integers(1, 5).flatmap(
        lambda steps: st.tuples(
            st.lists(st.lists(probability, min_size=steps, max_size=steps), min_size=3, max_size=3),
            st.lists(st.tuples(probability, probability, probability), min_size=3, max_size=3),
        )
    )
)
def test_whole_demonstration_goals_are_the_exact_hmm_filter(case):
    readings, parameters = case
    readings = np.array(readings).T  # (steps, atoms)
    prior, stay, rise = (np.array(values) for values in zip(*parameters, strict=True))
    dynamics = AtomDynamics(prior, stay, rise)
    np.testing.assert_allclose(
        recognise_goal(readings, "whole", dynamics), hmm_by_enumeration(dynamics, readings), rtol=1e-6
    )


def test_atom_dynamics_count_each_predicates_transitions():
    labels = np.array([[1, 0, 0], [1, 1, 0], [0, 1, 1], [0, 0, 0]], dtype=bool)  # one demo
    dynamics = AtomDynamics.of(labels, np.array([0, 4]), np.array([0, 0, 1]))
    # predicate 0 (atoms 0 and 1): true in 4 of 8 readings; of 4 steps from true 2 stayed
    # true, of 2 steps from false 1 became true
    np.testing.assert_allclose(dynamics.prior[:2], (4 + 1) / (8 + 2))
    np.testing.assert_allclose(dynamics.stay_true[:2], (2 + 1) / (4 + 2))
    np.testing.assert_allclose(dynamics.become_true[:2], (1 + 1) / (2 + 2))
    np.testing.assert_allclose(dynamics.prior[2], (1 + 1) / (4 + 2))
