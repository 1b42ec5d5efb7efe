"""The twist problem (Sec. III): clamp regions, their rotation, the necked state's hold and release."""

from __future__ import annotations

import numpy as np
import pytest

from ringchain_ida import Constraints, Problem, SteadySolver, ring_chain
from ringchain_ida.experiments.states import start_state
from ringchain_ida.model import RingChain
from ringchain_ida.model.geometry import clamp_mask, clamp_positions
from ringchain_ida.model.theory import twist_release_angle

N = 160


def test_clamp_regions_are_centred_and_mirror_symmetric() -> None:
    for n in (160, 1000, 1024):
        m = np.flatnonzero(clamp_mask(n))
        top, bottom = m[m < n // 2], m[m >= n // 2]
        # strictly inside 3n/16 < m < 5n/16 and 11n/16 < m < 13n/16
        assert np.all(16 * top > 3 * n) and np.all(16 * top < 5 * n)
        assert np.all(16 * bottom > 11 * n) and np.all(16 * bottom < 13 * n)
        assert top.mean() == pytest.approx(n / 4) and bottom.mean() == pytest.approx(3 * n / 4)
        mask = clamp_mask(n)
        idx = np.arange(n)
        assert np.array_equal(mask, mask[(n - idx) % n])  # S1: i -> N + 2 - i
        assert np.array_equal(mask, mask[(n // 2 - idx) % n])  # S2: i -> N/2 + 2 - i


def test_clamp_rotation_is_eq7() -> None:
    rng = np.random.default_rng(3)
    r0 = rng.standard_normal((N, 3))
    r0[:, 2] = 0.0
    phi0 = 0.7
    r = clamp_positions(r0, phi0)
    top = np.arange(N) < N // 2
    assert np.allclose(r[:, 0], r0[:, 0] * np.cos(phi0))
    assert np.allclose(r[top, 2], r0[top, 0] * np.sin(phi0))
    assert np.allclose(r[~top, 2], -r0[~top, 0] * np.sin(phi0))
    assert np.allclose(r[:, 1], r0[:, 1])
    assert np.allclose(np.hypot(r[:, 0], r[:, 2]), np.abs(r0[:, 0]))


def _twist(phi0: float = 0.0) -> tuple[RingChain, np.ndarray, Constraints, SteadySolver]:
    model = ring_chain(N=N, K=64, P=0.01, K_prime=64, phi0=phi0, twist=True)
    sol = SteadySolver()
    r0, c = start_state(model, sol, "quarter")
    return model, r0, c, sol


def test_clamped_coordinates_follow_phi0_in_every_state() -> None:
    model, r0, c, _ = _twist(1.1)
    pb = Problem(model, c)
    y = np.random.default_rng(0).standard_normal(pb.dofs.n)
    r = pb.full(y)
    cm = clamp_mask(N)
    assert np.allclose(r[cm], clamp_positions(r0, 1.1)[cm], atol=1e-14)


def test_held_branch_is_a_rigid_rotation_of_the_untwisted_cells() -> None:
    """On the hold the cells touch only on the axis; the force field is invariant under rotations about y."""
    model, r0, c, sol = _twist()
    held0 = sol.polish_only(model, r0, c.with_(fixed_X=0.0))
    phi0 = 1.9
    held = sol.polish_only(model.with_(phi0=phi0), held0.r, c.with_(fixed_X=0.0))
    top = np.arange(N) < N // 2

    def rot(r: np.ndarray, a: float) -> np.ndarray:
        out = r.copy()
        out[:, 0] = r[:, 0] * np.cos(a) - r[:, 2] * np.sin(a)
        out[:, 2] = r[:, 0] * np.sin(a) + r[:, 2] * np.cos(a)
        return out

    expected = np.where(top[:, None], rot(held0.r, phi0), rot(held0.r, -phi0))
    assert np.abs(held.r - expected).max() < 1e-8 * model.circle_radius


def test_necked_state_held_above_and_released_below_the_threshold() -> None:
    """Both sides of the closed-form release angle, 0.03 rad away (the branches are ~0.5 rad apart)."""
    model, r0, c, sol = _twist()
    held0 = sol.polish_only(model, r0, c.with_(fixed_X=0.0))
    p_rel = twist_release_angle(model.K, model.P, float(held0.r[1, 0]), float(held0.r[1, 1]))
    assert 1.5 < p_rel < 1.7

    def held_at(phi0: float) -> np.ndarray:  # the necked state at phi0 (the hold as a fixed-X state)
        return sol.polish_only(model.with_(phi0=phi0), held0.r, c.with_(fixed_X=0.0)).r

    above = sol.solve(model.with_(phi0=p_rel + 0.03), held_at(p_rel + 0.03), c.with_(hold=True))
    assert above.held and above.X == 0.0 and above.pair_force <= 0.0
    below = sol.solve(model.with_(phi0=p_rel - 0.03), held_at(p_rel - 0.03), c.with_(hold=True))
    assert not below.held and below.X > 0.1 * model.circle_radius
    assert any(s["stage"] == "release" for s in below.stages)
