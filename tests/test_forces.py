"""The force field of Eqs. (1), (4), (6), (8) and its analytic Jacobian.

Jacobians are checked against central finite differences (FD), term by term and
all together.  Central FD of a smooth f has error  h^2 f'''/6 + O(eps |f| / h):
with h = 1e-6 and |r| ~ 1 that is ~1e-10 relative, so an exact Jacobian gives a
relative error far below 1e-7, and for the nonlinear (pressure) terms the error
must drop by 100x when h drops by 10x (in the truncation-dominated range
h = 1e-2 -> 1e-3).  A wrong Jacobian leaves an O(1), h-independent error.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ringchain_ida.model import geometry, ring_chain
from ringchain_ida.model.dofs import full_jacobian
from ringchain_ida.model.problem import Constraints, Problem
from ringchain_ida.model.twist import pressure_sign

# --- helpers ---------------------------------------------------------------------


def random_state(rng: np.random.Generator, N: int, z0: float = 0.6) -> np.ndarray:
    """A perturbed unit circle lifted to z ~ z0 (3D; rho = hypot(x, z) >= ~0.3 everywhere).

    The perturbation is large enough (10 % radial, 20 % of a lattice step in angle,
    0.15 in z) that no term is evaluated at a special, symmetric configuration.
    """
    m = np.arange(N)
    th = 2.0 * np.pi * (m + 0.2 * rng.standard_normal(N)) / N
    rad = 1.0 + 0.1 * rng.standard_normal(N)
    z = z0 + 0.15 * rng.standard_normal(N)
    return np.stack([rad * np.cos(th), rad * np.sin(th), z], axis=1)


def fd_jacobian(fun, x: np.ndarray, h: float) -> np.ndarray:
    """Dense central-difference Jacobian of fun: R^n -> R^k (both flattened)."""
    x = np.asarray(x, float)
    flat = x.reshape(-1)
    cols = []
    for j in range(flat.size):
        xp = flat.copy()
        xm = flat.copy()
        xp[j] += h
        xm[j] -= h
        cols.append((np.ravel(fun(xp.reshape(x.shape))) - np.ravel(fun(xm.reshape(x.shape)))) / (2 * h))
    return np.stack(cols, axis=1)


# Each term, switched on alone on top of the springs (K must be > 0), and the
# parameters of the springs-only base model it is compared against.  K = 1 and
# P = 0.5 make spring and pressure Jacobian entries of the same size on |r| ~ 1;
# K' = 25 gives K'' = 4 K' sin^2(pi/N) ~ 1 at N = 16..32.
BASE = dict(K=1.0, P=0.0, K_prime=0.0, F=0.0)
TERMS = {
    "springs": dict(),
    "pressure_planar": dict(P=0.5),
    "pressure_twist": dict(P=0.5, twist=True),
    "squeeze": dict(K_prime=25.0),
    "constriction": dict(F=0.7),
}
NONLINEAR = {"pressure_planar", "pressure_twist"}


def term_parts(term: str, N: int):
    """(model with the term, f_term(r), J_term(r)): the term isolated by subtracting the springs."""
    base = ring_chain(N=N, **BASE)
    model = ring_chain(N=N, **{**BASE, **TERMS[term]})
    if term == "springs":

        def f_term(r):
            return model.forces(r)

        def j_term(r):
            return full_jacobian(model, r).toarray()
    else:

        def f_term(r):
            return model.forces(r) - base.forces(r)

        def j_term(r):
            return full_jacobian(model, r).toarray() - full_jacobian(base, r).toarray()

    return model, f_term, j_term


def rel_err(model, r, f, j, h):
    """max |J_fd - J| / max |J_model| (the whole model's Jacobian as the scale)."""
    scale = np.abs(full_jacobian(model, r).toarray()).max()
    return np.abs(fd_jacobian(f, r, h) - j(r)).max() / scale


# --- Jacobian vs finite differences ---------------------------------------------


@pytest.mark.parametrize("N", [16, 32])
@pytest.mark.parametrize("term", list(TERMS))
def test_term_jacobian_matches_fd(term, N, rng):
    model, f, j = term_parts(term, N)
    for _ in range(2):
        r = random_state(rng, N)
        # Exactness: 1e-7 is >= 100x the expected FD error (~1e-10) at h = 1e-6.
        assert rel_err(model, r, f, j, 1e-6) < 1e-7
        if term in NONLINEAR:
            # Truncation error ~ h^2: 10x smaller h -> 100x smaller error.  The ratio
            # is 100 (1 + O(h^2)); [70, 130] leaves room for the max over entries
            # and the O(h^4) terms, and excludes any h-independent error (ratio ~ 1).
            e2, e3 = (rel_err(model, r, f, j, h) for h in (1e-2, 1e-3))
            assert 70.0 < e2 / e3 < 130.0, (e2, e3)
        else:
            # A linear (or constant) term has no truncation error at all: even at
            # h = 1e-2 only roundoff eps |f| / h ~ 1e-14 remains.
            assert rel_err(model, r, f, j, 1e-2) < 1e-11


def test_constriction_has_zero_jacobian(rng):
    """F is a constant force: it must not change the Jacobian at all."""
    r = random_state(rng, 16)
    J0 = full_jacobian(ring_chain(N=16, K=1.0, P=0.5), r).toarray()
    JF = full_jacobian(ring_chain(N=16, K=1.0, P=0.5, F=0.7), r).toarray()
    assert np.array_equal(J0, JF)


@pytest.mark.parametrize("N", [16, 32])
@pytest.mark.parametrize("twist", [False, True])
def test_total_jacobian_matches_fd(N, twist, rng):
    model = ring_chain(N=N, K=1.0, P=0.5, K_prime=25.0, F=0.7, twist=twist)

    def f(r):
        return model.forces(r)

    def j(r):
        return full_jacobian(model, r).toarray()

    r = random_state(rng, N)
    assert rel_err(model, r, f, j, 1e-6) < 1e-7  # as in test_term_jacobian_matches_fd
    e2, e3 = (rel_err(model, r, f, j, h) for h in (1e-2, 1e-3))
    assert 70.0 < e2 / e3 < 130.0, (e2, e3)


def test_blocks_layout(rng):
    """B[0] = df_m/dr_m, B[1] = df_m/dr_{m+1}, B[2] = df_m/dr_{m-1}, read off the FD Jacobian."""
    N = 16
    model = ring_chain(N=N, K=1.0, P=0.5, K_prime=25.0, twist=True)
    r = random_state(rng, N)
    Jfd = fd_jacobian(lambda s: model.forces(s), r, 1e-6)
    B = model.jacobian_blocks(r)
    scale = np.abs(B).max()
    for m in range(N):
        for k, nb in enumerate((m, (m + 1) % N, (m - 1) % N)):
            blk = Jfd[3 * m : 3 * m + 3, 3 * nb : 3 * nb + 3]
            assert np.abs(blk - B[k, m]).max() < 1e-7 * scale


# --- the reduced Jacobian S J A of Problem ------------------------------------------

N_RED = 32


def _squashed_circle(N: int) -> np.ndarray:
    """The clamp reference: a circle squashed in x (a stand-in for the F = 0 spheroid)."""
    r = geometry.circle(N, 1.0)
    r[:, 0] *= 0.6
    return r


def _reduced_problem(symmetry: str, twist: bool, kind: str) -> Problem:
    ref = _squashed_circle(N_RED)
    model = ring_chain(
        N=N_RED, K=1.0, P=0.5, K_prime=25.0, F=0.4 if not twist else 0.0, phi0=0.9 if twist else 0.0, twist=twist
    )
    c = Constraints(symmetry=symmetry, clamp_ref=ref if twist else None)
    if kind == "hold":
        c = c.with_(hold=True)
    elif kind == "fixed_X":
        c = c.with_(fixed_X=0.45)
    return Problem(model, c)


@pytest.mark.parametrize("kind", ["free", "hold", "fixed_X"])
@pytest.mark.parametrize("twist", [False, True])
@pytest.mark.parametrize("symmetry", ["quarter", "half", "none"])
def test_reduced_jacobian_matches_fd_of_rhs(symmetry, twist, kind, rng):
    problem = _reduced_problem(symmetry, twist, kind)
    base = _squashed_circle(N_RED)
    if twist:
        base[:, 2] = 0.3  # off the z = 0 plane; the symmetry images get -0.3 where they must
    y = problem.free(base) + 0.05 * rng.standard_normal(problem.dofs.n)
    Jfd = fd_jacobian(problem.rhs, y, 1e-6)
    J = problem.jac_matrix(y).toarray()
    assert J.shape == (problem.dofs.n, problem.dofs.n)
    # Same bound as for the full Jacobian: S and A are exact 0/+-1 maps, so a correct
    # reduction keeps the FD error (~1e-10); a wrong sign or index gives O(1).
    assert np.abs(Jfd - J).max() < 1e-7 * np.abs(J).max()


# --- the forces themselves ---------------------------------------------------------


@pytest.mark.parametrize("N", [16, 64, 1000])
@pytest.mark.parametrize("P", [0.002, 0.01, 0.3])
def test_circle_is_exact_equilibrium(N, P):
    """Eq. (3): on the circle of radius P / (4 K sin^2(pi/N)) springs and pressure cancel."""
    model = ring_chain(N=N, K=64.0, P=P)
    R = P / (4.0 * 64.0 * math.sin(math.pi / N) ** 2)
    assert model.circle_radius == pytest.approx(R, rel=1e-14)
    f = model.forces(geometry.circle(N, R))
    # Only roundoff remains: eps |r| K ~ eps K R per term against force_scale = 2 pi K R / N,
    # i.e. ~ eps N ~ 1e-15 (N = 16) .. 3e-13 (N = 1000).  The continuum radius
    # P N^2 / (4 K pi^2) instead would leave P (pi/N)^2 / 3, i.e. 2 pi^3 / (3 N^3) = 2e-8 at N = 1000.
    assert np.abs(f).max() / model.force_scale < 1e-12
    # ... and the test can fail: on the circle of radius 1.01 R the net inward force
    # is 4 K sin^2(pi/N) 1.01 R - P = 0.01 P, exactly radial.
    f_off = model.forces(geometry.circle(N, 1.01 * R))
    assert np.linalg.norm(f_off, axis=1) == pytest.approx(0.01 * P, rel=1e-8)


def test_force_scale_is_spring_tension():
    """force_scale = K 2 pi R / N; on the circle the spring tension is K |r_{i+1} - r_i| = 2 K R sin(pi/N)."""
    model = ring_chain(N=1000, K=64.0, P=0.01)
    R = model.circle_radius
    assert model.force_scale == pytest.approx(2 * 64.0 * R * math.sin(math.pi / 1000), rel=1e-5)


def _half_step_circle(rng, N: int) -> np.ndarray:
    """A planar (z = 0) perturbed circle rotated by half a lattice step.

    Then no particle sits on the y axis, the right half (m < N/4 or m >= 3N/4,
    s = +1) has x > 0 and the left half (s = -1) has x < 0, so e_t of Eq. (8) is
    e_z everywhere.
    """
    m = np.arange(N)
    th = 2.0 * np.pi * (m + 0.5 + 0.1 * rng.standard_normal(N)) / N
    rad = 1.0 + 0.05 * rng.standard_normal(N)
    return np.stack([rad * np.cos(th), rad * np.sin(th), np.zeros(N)], axis=1)


def test_pressure_sign_matches_paper():
    """Eq. (8): + for i <= N/4 and i >= 3N/4 + 1, - for N/4 + 1 <= i <= 3N/4 (1-based)."""
    N = 32
    i = np.arange(1, N + 1)
    expected = np.where((i <= N // 4) | (i >= 3 * N // 4 + 1), 1.0, -1.0)
    assert np.array_equal(pressure_sign(N), expected)


@pytest.mark.parametrize("K_prime", [0.0, 25.0])
def test_twist_pressure_reduces_to_planar_in_plane(K_prime, rng):
    """Eq. (8) in the z = 0 plane is Eq. (6): e_t = e_z on both halves."""
    N = 32
    r = _half_step_circle(rng, N)
    planar = ring_chain(N=N, K=1.0, P=0.5, K_prime=K_prime)
    twist = ring_chain(twist=True, N=N, K=planar.K, P=planar.P, K_prime=planar.K_prime)
    # Same floating-point operations up to the sign of e: agreement to roundoff.
    assert np.abs(twist.forces(r) - planar.forces(r)).max() < 1e-14


def test_twist_pressure_on_axis_reduces_to_planar(rng):
    """The contact hold puts i = 1 and i = N/2 + 1 on the axis (x = z = 0).

    In the z = 0 plane, e_t -> e_z as either particle approaches the axis from its
    own half (x > 0 for i = 1, s = +1; x < 0 for i = N/2 + 1, s = -1), and only
    that value keeps the forces mirror-symmetric (S2 maps row 0 to row N/2), so the
    twist forces must still equal the planar ones on those rows.
    """
    N = 32
    r = _half_step_circle(rng, N)
    r[0, 0] = 0.0
    r[N // 2, 0] = 0.0
    planar = ring_chain(N=N, K=1.0, P=0.5)
    twist = ring_chain(twist=True, N=N, K=planar.K, P=planar.P, K_prime=planar.K_prime)
    ft, fp = twist.forces(r), planar.forces(r)
    for row in (0, N // 2):
        assert np.abs(ft[row] - fp[row]).max() < 1e-14, (row, ft[row], fp[row])


def _quarter_images(N: int):
    """The symmetry group of the default unknowns, written out from the DofMap docstring."""
    m = np.arange(N)
    return [
        ((N - m) % N, np.array([1.0, -1.0, -1.0])),  # S1: i -> N + 2 - i
        ((N // 2 - m) % N, np.array([-1.0, 1.0, -1.0])),  # S2: i -> N/2 + 2 - i
        ((N // 2 + m) % N, np.array([-1.0, -1.0, 1.0])),  # S1 S2
    ]


def _symmetrize(r: np.ndarray) -> np.ndarray:
    N = r.shape[0]
    out = r.copy()
    for img, sgn in _quarter_images(N):
        out[img] += r * sgn
    return out / 4.0


@pytest.mark.parametrize("twist", [False, True])
def test_forces_are_mirror_equivariant(twist, rng):
    """A state with both mirror symmetries has forces with both symmetries (what S f relies on)."""
    N = 32
    r = _symmetrize(_half_step_circle(rng, N))
    if twist:
        r[:, 2] = 0.2 * rng.standard_normal(N)
        r = _symmetrize(r)
    model = ring_chain(N=N, K=1.0, P=0.5, K_prime=25.0, F=0.4, twist=twist)
    f = model.forces(r)
    # S2 puts the top and bottom particles (rows N/4, 3N/4) on the y axis, where e_t
    # is undefined; every twist problem clamps them (Eq. 7), so their rows are never
    # used and are left out here.  All other rows must map exactly.
    rows = np.ones(N, bool)
    if twist:
        rows[[N // 4, 3 * N // 4]] = False
    for img, sgn in _quarter_images(N):
        assert np.abs(f[img] - f * sgn)[rows].max() < 1e-13


def test_constriction_acts_on_forced_pair_only(rng):
    """Eq. (4): -F e_x on i = 1 (row 0), +F e_x on i = N/2 + 1 (row N/2), nothing else."""
    N = 32
    F = 0.7
    r = random_state(rng, N)
    for twist in (False, True):
        m0 = ring_chain(N=N, K=1.0, P=0.5, K_prime=25.0, twist=twist)
        d = m0.with_(F=F).forces(r) - m0.forces(r)
        expected = np.zeros((N, 3))
        expected[0, 0] = -F
        expected[N // 2, 0] = +F
        assert np.abs(d - expected).max() < 1e-14


def test_translation_invariance_and_squeeze(rng):
    """Springs, pressure and F depend only on differences; the squeeze -K'' (x, 0, z) does not."""
    N = 32
    r = random_state(rng, N)
    shift = np.array([0.37, -0.21, 0.14])
    for twist in (False,):  # e_t of Eq. (8) depends on (x, z) itself, so only the planar model
        model = ring_chain(N=N, K=1.0, P=0.5, F=0.7, twist=twist)
        assert np.abs(model.forces(r + shift) - model.forces(r)).max() < 1e-13
        sq = model.with_(K_prime=25.0)
        d = sq.forces(r + shift) - sq.forces(r)
        expected = -sq.K2 * np.array([shift[0], 0.0, shift[2]])
        assert sq.K2 > 0.9
        assert np.abs(d - expected[None, :]).max() < 1e-13
    # The twist pressure is still invariant under a shift along y (the twist axis).
    tw = ring_chain(N=N, K=1.0, P=0.5, F=0.7, twist=True)
    sy = np.array([0.0, 0.83, 0.0])
    assert np.abs(tw.forces(r + sy) - tw.forces(r)).max() < 1e-13


def test_planar_forces_rotation_equivariant(rng):
    """Without F and K'', the planar forces commute with rotations about z."""
    N = 32
    r = _half_step_circle(rng, N)
    a = 0.7
    Q = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
    model = ring_chain(N=N, K=1.0, P=0.5)
    assert np.abs(model.forces(r @ Q.T) - model.forces(r) @ Q.T).max() < 1e-13
