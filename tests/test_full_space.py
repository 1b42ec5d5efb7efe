"""Full-space loops: the perturbed sweep, the full_space panel and its configs (N = 248, as tests/test_contacts.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ringchain_ida.experiments.dynamics import prepare
from ringchain_ida.experiments.full_space import full_space_study
from ringchain_ida.experiments.sweep import Perturbation, grid, run_leg
from ringchain_ida.model import make_model
from ringchain_ida.runner.config import load_config
from ringchain_ida.solvers.steady import SteadySolver

N = 248
TWIST = make_model("twist", N=N, K=64.0, P=0.01, K_prime=64.0)
CONFIGS = Path(__file__).resolve().parent.parent / "configs"


@pytest.fixture(scope="module")
def start():
    return prepare(TWIST, "phi0", 1.5, SteadySolver(symmetry="none"), "none", step=0.1)


def test_perturbation_decays_on_a_stable_branch_and_is_reproducible(start):
    solver = SteadySolver(symmetry="none")
    values = grid(1.5, 1.6, 0.05)
    plain = run_leg(TWIST, "phi0", values, start, solver, accelerate=False, keep_states=True)
    noisy = [
        run_leg(TWIST, "phi0", values, start, solver, accelerate=False, keep_states=True, perturb=Perturbation(3, 1e-3))
        for _ in range(2)
    ]
    for a, b in zip(noisy[0].states, noisy[1].states, strict=True):
        np.testing.assert_array_equal(a, b)  # the seed fixes everything
    for a, b in zip(plain.states, noisy[0].states, strict=True):
        assert np.abs(a - b).max() < 1e-8 * TWIST.length_scale  # the stable branch: the same states


def test_perturbed_full_space_leg_leaves_the_symmetric_branch_past_the_onset(start):
    solver = SteadySolver(symmetry="none")
    leg = run_leg(
        TWIST,
        "phi0",
        grid(1.74, 1.80, 0.02),
        run_leg(TWIST, "phi0", grid(1.55, 1.74, 0.05), start, solver).last,
        solver,
        perturb=Perturbation(1, 1e-4),
    )
    (jump,) = leg.jumps
    assert jump["kind"] == "contact" and jump["from"] == pytest.approx(1.76) and jump["to"] == pytest.approx(1.78)
    assert len(jump["necks_after"]) == 2 and all(0.4 < abs(y) / TWIST.length_scale < 0.8 for y in jump["necks_after"])
    assert jump["holds_after"] == ["site (33,)", "site (93,)"]


def test_full_space_study_coarse():
    out = full_space_study(
        TWIST, "phi0", 1.5, 2.3, 0.1, 1.3, SteadySolver(), "quarter", seed=1, amplitude=1e-4, rates_at=[1.9]
    )
    r = out.results
    assert r["symmetric_loop"]["upper_critical_phi0"] == pytest.approx(2.0)
    assert 1.7 < r["full_space_onset_phi0"] < 1.8
    assert r["full_space_upper_critical_phi0"] == pytest.approx(1.7)
    assert r["full_space_rate"]["1.9"] == pytest.approx(0.149 * TWIST.rate_scale, rel=0.02)
    assert np.allclose(r["full_space_winding_end"], [2.6, -2.6])  # the axis was never passed
    names = {t.name for t in out.tables}
    assert {"symmetric_up", "symmetric_down", "full_up", "full_down", "landing_profiles"} <= names
    assert out.plot_data["landing"] and out.plot_data["landing"][0]["necks"]


@pytest.mark.parametrize("name", ["twist_full_space", "constriction_full_space", "movie_escape"])
def test_full_space_configs_are_valid(name: str) -> None:
    c = load_config(CONFIGS / f"{name}.yaml")
    assert c.expect and c.panels
