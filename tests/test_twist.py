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


def _gaps_by_definition(geo, r: np.ndarray, dth: np.ndarray, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The contact gaps of ``AxisGeometry`` and the carried turns, written out: sigma x at the sites, and
    pi - |t| with t = dth + wrap(d - dth), d the azimuth turned along each candidate bond (an end on the
    axis takes its force's direction)."""
    from ringchain_ida.model.twist import wrap

    def az(s: np.ndarray) -> np.ndarray:
        out = np.arctan2(r[s, 2], r[s, 0])
        on = r[s, 0] ** 2 + r[s, 2] ** 2 <= (1e-12 * geo.model.length_scale) ** 2
        f = geo.model.forces(r, s)
        return np.where(on, np.arctan2(f[:, 2], f[:, 0]), out)

    a, b = geo.bonds, (geo.bonds + 1) % geo.N
    t = dth + wrap(wrap(az(b) - az(a)) - dth)
    return np.r_[sigma * r[geo.sites, 0], np.pi - np.abs(t)], t


@pytest.mark.parametrize("symmetry", ["quarter", "none"])
def test_compiled_axis_gaps_and_memory_follow_their_definition(symmetry: str) -> None:
    """``AxisGeometry.gaps``/``accept`` (one compiled pass, ``kernels.axis_gaps``) against the formula, on a
    twisted state, after turns of a full revolution (the memory unwraps) and with a bond end on the axis."""
    from ringchain_ida.model.twist import AxisGeometry

    m = ring_chain(twist=True, N=N, K=64.0, P=0.01, K_prime=64.0, phi0=1.0)
    r0, c = start_state(m, SteadySolver(), symmetry)
    geo = AxisGeometry(m, c)
    assert geo.bonds.size > 10
    rng = np.random.default_rng(3)
    r = r0 + 0.05 * m.length_scale * rng.standard_normal(r0.shape)
    geo.gaps(r)  # starts the memory
    for case in range(3):
        r = r + 0.05 * m.length_scale * rng.standard_normal(r.shape)
        if case == 2:  # an end of a candidate bond on the axis: the force's direction
            r[geo.bonds[3], [0, 2]] = 0.0
        dth, sigma = geo.dth.copy(), geo.sigma.copy()
        geo.dth = dth + 2 * np.pi * rng.integers(-2, 3, dth.size)  # turns unwrapped by whole revolutions
        want, t = _gaps_by_definition(geo, r, geo.dth, sigma)
        np.testing.assert_allclose(geo.gaps(r), want, rtol=0, atol=1e-12)
        geo.accept(r)
        np.testing.assert_allclose(geo.dth, t, rtol=0, atol=1e-12)
        x = r[geo.sites, 0]
        np.testing.assert_array_equal(geo.sigma, np.where(np.abs(x) > 1e-12 * m.length_scale, np.sign(x), sigma))


def test_clamp_pins_follow_the_reference_array_and_phi0() -> None:
    """The clamps' pin values (cached per reference array) follow Eq. (7) for a new phi0 and for a new
    reference, also one made after another reference was freed (an id may be reused)."""
    model, r0, c, _ = _twist(0.3)
    cm = clamp_mask(N)
    top = np.arange(N) < N // 2
    for k in range(4):
        ref = r0 * (1.0 + 0.1 * k) if k else r0  # a new array each round (the old one freed)
        ck = c.with_(clamp_ref=ref)
        for phi0 in (0.3, 1.2):
            _, vals = model.with_(phi0=phi0).pins(ck)  # a cache keyed on N alone would fail here
            want = np.c_[ref[:, 0] * np.cos(phi0), ref[:, 1], np.where(top, 1.0, -1.0) * ref[:, 0] * np.sin(phi0)]
            np.testing.assert_array_equal(vals[cm], want[cm])
            assert not vals[~cm].any()
