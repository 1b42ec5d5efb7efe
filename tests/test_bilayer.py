"""The bilayer ring chain and the single-chain bending term (docs/bilayer.md).

Jacobians are checked against central finite differences (FD) as in test_forces: an exact Jacobian
leaves only the FD error (~1e-10 relative at h = 1e-6); for a nonlinear term the error must fall 100x
when h falls 10x; a linear term has no truncation error at all.  The spectra are computed at the
reference circle, where the Jacobian splits by angular mode number q (``fourier_blocks``), and
compared with the dense eigenvalues and with the lattice formulas of the docstrings.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import least_squares

from ringchain_ida.model import geometry, ring_chain
from ringchain_ida.model.base import MODELS, ParameterError, make_model
from ringchain_ida.model.bending import (
    bending_blocks,
    bending_energy,
    bending_forces,
    bending_neighbours,
    circle_radius,
    kappa_continuum,
    ring_mode_matrix,
    ring_static_stiffness,
)
from ringchain_ida.model.bilayer import (
    BilayerChain,
    bilayer_blocks,
    bilayer_energy,
    bilayer_forces,
    bilayer_neighbours,
    fourier_blocks,
    full_jacobian,
    kappa_rigid,
    ladder_bending_stiffness,
    ring_factor,
    static_radial_stiffness,
    two_circles,
)
from ringchain_ida.model.dofs import full_jacobian as chain_jacobian

N_FD = 64  # Jacobian checks: 6N = 384 unknowns


# --- helpers ---------------------------------------------------------------------


def fd_jacobian(fun, x: np.ndarray, h: float) -> np.ndarray:
    """Dense central-difference Jacobian of fun (flattened in and out)."""
    flat = np.asarray(x, float).reshape(-1)
    cols = []
    for j in range(flat.size):
        xp, xm = flat.copy(), flat.copy()
        xp[j] += h
        xm[j] -= h
        cols.append((np.ravel(fun(xp.reshape(x.shape))) - np.ravel(fun(xm.reshape(x.shape)))) / (2 * h))
    return np.stack(cols, axis=1)


def stencil_matrix(nbr: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Dense (3 n, 3 n) matrix of stencil blocks (duplicate slots summed)."""
    n = nbr.shape[1]
    J = np.zeros((3 * n, 3 * n))
    c = np.arange(3)
    rows = 3 * np.arange(n)[None, :, None, None] + c[None, None, :, None]
    cols = 3 * nbr[:, :, None, None] + c[None, None, None, :]
    np.add.at(J, (np.broadcast_to(rows, B.shape), np.broadcast_to(cols, B.shape)), B)
    return J


def random_bilayer(rng: np.random.Generator, N: int, z0: float = 0.6) -> np.ndarray:
    """Two perturbed circles (radii ~1 and ~0.8), lifted to z ~ z0 (rho >= ~0.3 for the twist field)."""
    m = np.arange(N)
    out = []
    for R in (1.0, 0.8):
        th = 2.0 * np.pi * (m + 0.2 * rng.standard_normal(N)) / N
        rad = R + 0.08 * rng.standard_normal(N)
        out.append(np.stack([rad * np.cos(th), rad * np.sin(th), z0 + 0.15 * rng.standard_normal(N)], 1))
    return np.concatenate(out)


def kernel_params(N: int, **terms) -> SimpleNamespace:
    """Kernel parameters with every term off except ``terms`` (rest lengths chosen freely)."""
    base = dict(N=N, K=0.0, K_h=0.0, h=0.2, diagonal_rest=0.25, P_outer=0.0, P_inner=0.0, K2=0.0, F=0.0, twist=False)
    return SimpleNamespace(**{**base, **terms})


# Each term alone (K = 1, P = 0.5, K_h = 1.3 keep the entries of the same size on |r| ~ 1).
TERMS = {
    "springs": dict(K=1.0),
    "coupling": dict(K_h=1.3),
    "coupling_zero_rest": dict(K_h=1.3, h=0.0, diagonal_rest=0.0),
    "pressure_outer_planar": dict(P_outer=0.5),
    "pressure_inner_planar": dict(P_inner=0.4),
    "pressure_outer_twist": dict(P_outer=0.5, twist=True),
    "pressure_inner_twist": dict(P_inner=0.4, twist=True),
    "squeeze": dict(K2=0.9),
    "constriction": dict(F=0.7),
}
NONLINEAR = {
    "coupling",
    "pressure_outer_planar",
    "pressure_inner_planar",
    "pressure_outer_twist",
    "pressure_inner_twist",
}


def rel_err(f, j, r, h):
    J = j(r)
    return np.abs(fd_jacobian(f, r, h) - J).max() / max(np.abs(J).max(), 1e-300)


# --- Jacobians vs finite differences -------------------------------------------------


@pytest.mark.parametrize("term", list(TERMS))
def test_term_jacobian_matches_fd(term, rng):
    p = kernel_params(N_FD, **TERMS[term])
    nbr = bilayer_neighbours(N_FD)

    def f(r):
        return bilayer_forces(p, r)

    def j(r):
        return stencil_matrix(nbr, bilayer_blocks(p, r))

    r = random_bilayer(rng, N_FD)
    if term == "constriction":
        assert not np.any(bilayer_blocks(p, r))  # a constant force
        return
    assert rel_err(f, j, r, 1e-6) < 1e-7  # >= 100x the FD error of an exact Jacobian
    if term in NONLINEAR:
        e2, e3 = rel_err(f, j, r, 1e-2), rel_err(f, j, r, 1e-3)
        assert 70.0 < e2 / e3 < 130.0, (e2, e3)  # truncation ~ h^2, no h-independent error
    else:
        assert rel_err(f, j, r, 1e-2) < 1e-11  # linear: only roundoff


@pytest.mark.parametrize("twist", [False, True])
def test_model_jacobian_matches_fd(twist, rng):
    """All terms together, through the Model contract (and on the contact pair on the axis)."""
    model = BilayerChain(N=N_FD, K=1.0, P=0.5, K_prime=25.0, F=0.7, K_h=1.3, h=0.3, twist=twist)
    r = random_bilayer(rng, N_FD)

    def j(s):
        return full_jacobian(model, s).toarray()

    assert rel_err(model.forces, j, r, 1e-6) < 1e-7
    e2, e3 = rel_err(model.forces, j, r, 1e-2), rel_err(model.forces, j, r, 1e-3)
    assert 70.0 < e2 / e3 < 130.0, (e2, e3)


def test_bending_jacobian_is_exact_and_constant(rng):
    N = N_FD
    r = random_bilayer(rng, N)[:N]
    kappa, a0 = 0.7, 0.11
    J = stencil_matrix(bending_neighbours(N), bending_blocks(r, kappa, a0))

    def f(s):
        return bending_forces(s, kappa, a0)

    scale = np.abs(J).max()
    assert np.abs(fd_jacobian(f, r, 1e-2) - J).max() < 1e-11 * scale  # linear: exact at any step
    # the force is minus the gradient of the energy (FD of E, quadratic: exact up to roundoff)
    g = fd_jacobian(lambda s: np.array([bending_energy(s, kappa, a0)]), r, 1e-3)[0]
    assert np.abs(g + f(r).ravel()).max() < 1e-8 * np.abs(f(r)).max()
    # slots [0, +1, -1, +2, -2] and the 4th-difference coefficients
    assert np.array_equal(bending_neighbours(N)[:, 5], [5, 6, 4, 7, 3])
    assert np.allclose(bending_blocks(r, kappa, a0)[:, 0, 1, 1], -(kappa / a0**3) * np.array([6, -4, -4, 1, 1]))


def test_rows_subsets(rng):
    model = BilayerChain(N=N_FD, K=1.0, P=0.5, K_prime=25.0, F=0.7, K_h=1.3, h=0.3, twist=True)
    r = random_bilayer(rng, N_FD)
    rows = np.array([0, 5, N_FD // 2, N_FD, N_FD + 7, 2 * N_FD - 1])
    assert np.array_equal(model.forces(r, rows), model.forces(r)[rows])
    assert np.array_equal(model.jacobian_blocks(r, rows), model.jacobian_blocks(r)[:, rows])
    assert np.array_equal(bending_forces(r[:N_FD], 0.7, 0.1, rows[:3]), bending_forces(r[:N_FD], 0.7, 0.1)[rows[:3]])


def test_conservative_forces_are_minus_grad_energy(rng):
    """Springs, coupling, squeeze and F derive from ``bilayer_energy`` (the pressure is not a gradient)."""
    p = kernel_params(N_FD, K=1.0, K_h=1.3, K2=0.9, F=0.7)
    r = random_bilayer(rng, N_FD)
    g = fd_jacobian(lambda s: np.array([bilayer_energy(p, s)]), r, 1e-5)[0]
    f = bilayer_forces(p, r)
    assert np.abs(g + f.ravel()).max() < 1e-7 * np.abs(f).max()


# --- the band ---------------------------------------------------------------------


@pytest.mark.parametrize("N", [64, 128, 256])
def test_band_of_the_interleaved_order(N, rng):
    """The 6N x 6N Jacobian permuted to the order of ``band_position`` has max |row - col| = 17.

    Outer m at 2 pos(m), inner m at 2 pos(m) + 1, pos the interleaved ring (|pos(m+1) - pos(m)| <= 2):
    the farthest partner (the diagonal to the other leaflet's m +/- 1) is 5 sites away: 3 * 5 + 2 = 17.
    The storage order (outer 0..N-1, inner N..2N-1) has 6N - 1, the full width.
    """
    model = BilayerChain(N=N, K=1.0, P=0.5, K_h=1.3, h=0.3, twist=True)
    pos = model.band_position()
    assert np.array_equal(np.sort(pos), np.arange(2 * N))
    J = full_jacobian(model, random_bilayer(rng, N)).tocoo()
    J.data[:] = 1.0  # the pattern: every stencil entry (blocks are dense 3x3 off the plane)
    unknown = (3 * pos[:, None] + np.arange(3)[None, :]).ravel()
    band = np.abs(unknown[J.row] - unknown[J.col]).max()
    assert band == 17
    assert np.abs(J.row - J.col).max() == 6 * N - 1


# --- equilibria and limits -------------------------------------------------------


@pytest.mark.parametrize("N", [64, 256, 1000])
@pytest.mark.parametrize("twist", [False, True])
def test_initial_state_is_exact_equilibrium(N, twist):
    """Balanced split: the two reference circles are force-free (F = 0, K'' = 0) and the coupling unstressed."""
    model = BilayerChain(
        N=N, K=64.0, P=0.01, K_h=20.0, h=0.1 * 0.01 / (4 * 64 * math.sin(math.pi / N) ** 2), twist=twist
    )
    r = model.initial_state()
    R_o, R_i = model.radii
    assert R_o - R_i == pytest.approx(model.h, rel=1e-12)
    # roundoff only: ~eps N relative to the spring tension (as in test_forces).  Twist: e_t of Eq. (8) is
    # undefined on the y axis (m = N/4, 3N/4 of both leaflets, where cos(theta) ~ 1e-17 picks a sign);
    # the clamps of Eq. (7) always hold those sites, so only the free rows count.
    free = ~np.tile(geometry.clamp_mask(N), 2) if twist else np.ones(2 * N, bool)
    assert np.abs(model.forces(r)[free]).max() / model.force_scale < 1e-11
    o, i = r[:N], r[N:]
    assert np.allclose(np.linalg.norm(o - i, axis=1), model.h, rtol=1e-12)
    assert np.allclose(np.linalg.norm(o - np.roll(i, -1, axis=0), axis=1), model.diagonal_rest, rtol=1e-12)
    # and the test can fail: 1 % larger circles are pulled back
    assert np.abs(model.forces(two_circles(N, 1.01 * R_o, 1.01 * R_i))).max() / model.force_scale > 1e-3


def test_outer_split_equilibrium_prestresses_the_rungs():
    model = BilayerChain(N=64, K=1.0, P=0.5, K_h=2.0, h=0.4, pressure_split="outer")
    r = model.initial_state()
    assert model.P_outer == model.P and model.P_inner == 0.0
    assert np.abs(model.forces(r)).max() / model.force_scale < 1e-12
    thickness = np.linalg.norm(r[0]) - np.linalg.norm(r[64])
    assert thickness > 1.01 * model.h  # the rungs now carry the inner leaflet's tension


@pytest.mark.parametrize("twist", [False, True])
@pytest.mark.parametrize("split", ["outer", "balanced"])
def test_uncoupled_leaflets_are_single_chains(split, twist, rng):
    """K_h = 0: each leaflet is the paper's ring chain (the outer one with F), with its pressure share."""
    N = N_FD
    model = BilayerChain(N=N, K=1.0, P=0.5, K_prime=25.0, F=0.7, K_h=0.0, h=0.3, twist=twist, pressure_split=split)
    r = random_bilayer(rng, N)
    f = model.forces(r)
    outer = ring_chain(N=N, K=1.0, P=model.P_outer, K_prime=25.0, F=0.7, twist=twist)
    assert np.abs(f[:N] - outer.forces(r[:N])).max() < 1e-14
    if split == "outer":
        assert model.P_outer == 0.5  # the same N, K, P, K' as the single chain
    else:
        inner = ring_chain(N=N, K=1.0, P=model.P_inner, K_prime=25.0, F=0.0, twist=twist)
        assert np.abs(f[N:] - inner.forces(r[N:])).max() < 1e-14


def test_thin_limit_is_the_single_chain_with_doubled_springs(rng):
    """h = 0, leaflets on top of each other (s = r): the pair's net force is the ring chain with 2K, 2K'
    and the same P, F, plus the diagonals, now bond springs of rest length a_ref (2 K_h each bond)."""
    N = N_FD
    model = BilayerChain(N=N, K=1.0, P=0.5, K_prime=25.0, F=0.7, K_h=1.3, h=0.0)
    r = random_bilayer(rng, N, z0=0.0)[:N]
    r[:, 2] = 0.0
    f = model.forces(np.concatenate([r, r]))
    pair = f[:N] + f[N:]
    single = ring_chain(N=N, K=2.0, P=0.5, K_prime=50.0, F=0.7).forces(r)
    b = np.roll(r, -1, axis=0) - r
    ell = np.linalg.norm(b, axis=1)
    t = 2.0 * model.K_h * (1.0 - model.diagonal_rest / ell)[:, None] * b  # tension of bond m, m+1
    assert model.diagonal_rest == pytest.approx(2 * model.radii[0] * math.sin(math.pi / N), rel=1e-12)
    assert np.abs(pair - (single + t - np.roll(t, 1, axis=0))).max() < 1e-13 * np.abs(pair).max()


# --- the model contract ---------------------------------------------------------------


def test_registered_and_validated():
    assert MODELS["bilayer"] is BilayerChain
    m = make_model("bilayer", N=64, K=1.0, P=0.5, K_h=1.0, h=0.3)
    assert isinstance(m, BilayerChain) and m.n_sites == 128 and m.neighbours().shape == (6, 128)
    assert m.parameters()["kind"] == "bilayer"
    assert m.reference_model() == m.with_(F=0.0, phi0=0.0, twist=False)
    R1 = 0.5 / (4 * math.sin(math.pi / 64) ** 2)
    for bad in (
        dict(h=R1),
        dict(P=0.0),
        dict(K_h=-1.0),
        dict(pressure_split="inner"),
        dict(N=62 + 1),
        dict(clamp_rule="odd"),
        dict(F=math.inf),
    ):
        with pytest.raises(ParameterError):
            m.with_(**bad)


def _symmetrize(model: BilayerChain, r: np.ndarray) -> np.ndarray:
    _, group = model.symmetry_group("quarter")
    out = np.zeros_like(r)
    for img, sgn, _ in group:
        out[img] += r * sgn
    return out / len(group)


@pytest.mark.parametrize("twist", [False, True])
def test_forces_are_mirror_equivariant(twist, rng):
    N = 32
    model = BilayerChain(N=N, K=1.0, P=0.5, K_prime=25.0, F=0.4, K_h=1.3, h=0.2, twist=twist)
    r = random_bilayer(rng, N, z0=0.0)
    if not twist:
        r[:, 2] = 0.0
    r = _symmetrize(model, r)
    f = model.forces(r)
    ok = np.ones(2 * N, bool)
    if twist:  # S2 puts m = N/4, 3N/4 on the y axis, where e_t is undefined; the clamps hold them
        ok[[N // 4, 3 * N // 4, N + N // 4, N + 3 * N // 4]] = False
    reps, group = model.symmetry_group("quarter")
    assert np.array_equal(reps, np.r_[0 : N // 4 + 1, N : N + N // 4 + 1])
    for img, sgn, _ in group:
        assert np.abs(f[img] - f * sgn)[ok].max() < 1e-13
    assert model.symmetry_group("half")[0].size == 2 * (N // 2 + 1) and len(model.symmetry_group("none")[1]) == 1


def test_pins():
    N = 32
    c = SimpleNamespace(hold=False, fixed_X=None, clamp_ref=None, symmetry="quarter", sector=(1, 1))
    planar = BilayerChain(N=N, K=1.0, P=0.5, K_h=1.0, h=0.2)
    mask, vals = planar.pins(c)
    assert mask[:, 2].all() and not mask[:, :2].any() and not vals.any()
    mask, vals = planar.pins(SimpleNamespace(**{**vars(c), "fixed_X": 0.3}))
    assert mask[[N, N + N // 2]].all() and vals[N, 0] == 0.3 and vals[N + N // 2, 0] == -0.3
    tw = planar.with_(twist=True, phi0=0.8)
    with pytest.raises(ParameterError):
        tw.pins(c)
    ref = planar.initial_state() * np.array([0.6, 1.0, 0.0])
    mask, vals = tw.pins(SimpleNamespace(**{**vars(c), "clamp_ref": ref, "hold": True}))
    cm = geometry.clamp_mask(N)
    assert np.array_equal(mask[:N].all(axis=1), cm) and np.array_equal(mask[N:].all(axis=1), cm)
    top = np.flatnonzero(cm[: N // 2])
    for rows in (top, N + top):  # both leaflets turned by +phi0 about y (Eq. 7)
        assert np.allclose(vals[rows, 0], ref[rows, 0] * math.cos(0.8))
        assert np.allclose(vals[rows, 2], ref[rows, 0] * math.sin(0.8))
    assert mask[[N, N + N // 2]][:, [0, 2]].all() and not mask[[N, N + N // 2], 1].any()  # the hold: x, z
    with pytest.raises(ParameterError):
        planar.pins(SimpleNamespace(**{**vars(c), "hold": True, "fixed_X": 0.1}))


def test_observables_and_dG_dF(rng):
    N = 64
    model = BilayerChain(N=N, K=1.0, P=0.5, K_h=1.3, h=0.3, F=0.6)
    r = model.initial_state()
    R_o, R_i = model.radii
    for obs in (model.neck_radius, model.half_distance, model.contact_gap):
        assert obs(r) == pytest.approx(R_i, rel=1e-12)  # the inner forced sites
    # F pushes on the outer pair only: at the F = 0 circles the inner pair feels nothing yet
    assert abs(model.pair_force(r)) < 1e-12 and abs(model.release_force(r)) < 1e-12
    assert model.force_scale == pytest.approx(2 * math.pi * model.mid_radius / N)
    assert model.rate_scale == pytest.approx(4 * math.sin(math.pi / N) ** 2)
    s = random_bilayer(rng, N)
    d = model.dG_dp("F", s)
    diff = (model.forces(s) - model.with_(F=0.0).forces(s)) / 0.6  # f is affine in F
    assert np.abs(diff - d).max() < 1e-13 * np.abs(model.forces(s)).max()
    assert d[0, 0] == -1.0 and d[N // 2, 0] == 1.0 and np.count_nonzero(d) == 2
    assert model.dG_dp("phi0", s) is None
    assert model.dG_dp("P", s) is None  # not affine (P moves the coupling's rest lengths): differenced
    s[N, 0], s[N + N // 2, 0] = 0.2, -0.5
    assert model.contact_gap(s) == 0.2
    f = model.forces(s)
    assert model.release_force(s) == pytest.approx(0.5 * (f[N, 0] - f[N + N // 2, 0]))


# --- spectra at the circle ---------------------------------------------------------

N_SPEC = 128
Q_FIT = np.arange(8, 21)  # q phi <= 0.98: the lattice factors matter; q >= 8: ring corrections <~ 1/q^2


def _mode_numbers(V: np.ndarray, N: int) -> np.ndarray:
    """|q| of each in-plane eigenvector (columns of V, components x, y per particle): its dominant harmonic."""
    th = 2 * np.pi * np.arange(N) / N
    vx, vy = V[0::2], V[1::2]
    rad = np.cos(th)[:, None] * vx + np.sin(th)[:, None] * vy
    tan = -np.sin(th)[:, None] * vx + np.cos(th)[:, None] * vy
    q = np.argmax(np.abs(np.fft.fft(rad, axis=0)) ** 2 + np.abs(np.fft.fft(tan, axis=0)) ** 2, axis=0)
    return np.minimum(q, N - q)


def test_single_chain_bending_spectrum():
    """Eigenvalues of springs + pressure + bending at the circle: the 2x2 formula, and kappa from them.

    The two rates of mode q sum to tr J(q) = t0(q) + kappa t1(q) (the bending is diagonal on the
    Cartesian modes q -/+ 1 with the lattice factor (2 sin(k/2))^4), so kappa follows by linear least
    squares from the dense eigenvalues.  With a0 = 0.8 a the modulus read off the spectrum in terms of
    the actual bond a is kappa_c = kappa (a/a0)^3.
    """
    N, K, P = N_SPEC, 1.0, 1.0
    s, phi = math.sin(math.pi / N), 2 * math.pi / N
    a0 = 0.8 * 2 * (P / (4 * K * s * s)) * s
    kappa = 0.4 * K * a0**3 / (4 * math.sin(10 * phi) ** 2)  # bending ~ 40 % of the springs' rate at q = 20
    R = circle_radius(N, K, P, kappa, a0)
    r = geometry.circle(N, R)
    assert np.abs(ring_chain(N=N, K=K, P=P).forces(r) + bending_forces(r, kappa, a0)).max() < 1e-12 * K * R * s
    J = chain_jacobian(ring_chain(N=N, K=K, P=P), r).toarray()
    J += stencil_matrix(bending_neighbours(N), bending_blocks(r, kappa, a0))
    keep = np.flatnonzero(np.arange(3 * N) % 3 != 2)
    ev, V = np.linalg.eig(J[np.ix_(keep, keep)])
    assert np.abs(ev.imag).max() < 1e-12 * np.abs(ev).max()
    th = np.concatenate([np.linalg.eigvals(ring_mode_matrix(N, K, q, kappa, a0)) for q in range(N)])
    assert np.abs(np.sort(ev.real) - np.sort(th.real)).max() < 1e-12 * np.abs(ev).max()
    qk = _mode_numbers(V, N)
    qs = np.arange(2, 21)
    sums = np.array([ev[qk == q].real.sum() / 2 for q in qs])  # each q is doubly degenerate
    cq = np.cos(qs * phi)
    mu = -4 * np.sin(np.stack([qs - 1, qs + 1]) * phi / 2) ** 2  # Laplacian eigenvalues of the modes q -/+ 1
    t0 = K * mu.sum(0) + 4 * K * s * s * cq
    a = 2 * R * s

    def fit(bend4):  # bend4: the 4th-power factor of the modes q -/+ 1
        t1 = (16 * s**4 * cq - bend4.sum(0)) / a**3
        return np.sum(t1 * (sums - t0)) / np.sum(t1 * t1)

    kc = fit(mu**2)
    assert kc == pytest.approx(kappa_continuum(kappa, a0, a), rel=1e-9)
    assert abs(kc / kappa - 1.0) > 0.5  # a0 != a: kappa_c = kappa (a/a0)^3 = 1.95 kappa
    # the continuum factor (k phi)^4 in place of (2 sin(k phi/2))^4 misreads kappa_c by 13 %
    kcont = fit((np.stack([qs - 1, qs + 1]) * phi) ** 4)
    assert 0.10 < abs(kcont / kc - 1.0) < 0.20


def test_bending_energy_of_a_circle_is_the_continuum_one():
    """E_b of the N-gon of radius R is (kappa_c / 2) 2 pi / R times N sin(pi/N) / pi (-> 1)."""
    N, R, a0, kappa = 1000, 3.0, 0.02, 0.5
    r = geometry.circle(N, R)
    a = 2 * R * math.sin(math.pi / N)
    cont = 0.5 * kappa_continuum(kappa, a0, a) * 2 * math.pi / R
    assert bending_energy(r, kappa, a0) / cont == pytest.approx(N * math.sin(math.pi / N) / math.pi, rel=1e-12)
    assert bending_energy(r, kappa, a0) / cont == pytest.approx(1.0, abs=2e-5)


def _bilayer_at_circle(N: int, h_over_a: float, K_h: float) -> tuple[BilayerChain, np.ndarray]:
    K, P = 1.0, 1.0
    a = 2 * (P / (8 * K * math.sin(math.pi / N) ** 2)) * math.sin(math.pi / N)  # mid bond of the reference
    model = BilayerChain(N=N, K=K, P=P, K_h=K_h, h=h_over_a * a)
    return model, model.initial_state()


def test_bilayer_fourier_blocks_are_the_spectrum():
    model, r = _bilayer_at_circle(N_SPEC, 2.0, 1.0)
    N = model.N
    J = full_jacobian(model, r).toarray()
    keep = np.flatnonzero(np.arange(6 * N) % 3 != 2)
    ev = np.linalg.eigvals(J[np.ix_(keep, keep)])
    Jq = fourier_blocks(model.neighbours(), model.jacobian_blocks(r), N, np.arange(N))
    evq = np.linalg.eigvals(Jq).ravel()
    scale = np.abs(ev).max()
    assert np.abs(np.sort_complex(ev) - np.sort_complex(evq)).max() < 1e-12 * scale
    assert np.abs(ev.imag).max() < 1e-10 * scale


@pytest.mark.parametrize("K_h", [1.0, 100.0])
def test_bilayer_rates_do_not_show_bending(K_h):
    """The slowest in-plane rate of mode q is the bare leaflet rate 4 K sin^2(q phi/2) (flat-ladder exact:
    the metric-normalised energy is (K sigma / 2) I + rank one, because zero-rest-length leaflets are
    isotropic), although the bending stiffness at these q is comparable to the tension's: the bending
    mode drags the leaflets' slip.  The ring corrections fall with q: < 2.5 % at q = 24, < 0.5 % at q = 40 (N = 256)."""
    model, r = _bilayer_at_circle(256, 2.0, K_h)
    N, phi = model.N, 2 * math.pi / model.N
    qs = np.arange(24, 41)
    Jq = fourier_blocks(model.neighbours(), model.jacobian_blocks(r), N, qs)
    slow = np.array([np.sort(np.linalg.eigvals(x).real)[-1] for x in Jq])
    bare = 4 * model.K * np.sin(qs * phi / 2) ** 2
    dev = np.abs(-slow / bare - 1)
    assert dev.max() < 0.025 and dev[-1] < 0.005
    bend = ladder_bending_stiffness(model.K, K_h, model.bond, model.h, qs * phi)
    assert bend[-1] > 0.4 * bare[-1]  # 0.47 (K_h = K, slip-softened) and 1.1 (K_h = 100 K) of the tension


def _kappa_fit(model: BilayerChain, r: np.ndarray, qs: np.ndarray):
    """Bending part of the static radial stiffness and the fits of kappa (and mu) to the lattice formula."""
    N, K, a, h = model.N, model.K, model.bond, model.h
    k = qs * 2 * math.pi / N
    Jq = fourier_blocks(model.neighbours(), model.jacobian_blocks(r), N, qs)
    dk = static_radial_stiffness(Jq) - ring_static_stiffness(N, K, qs)
    s2, c2, rf = np.sin(k / 2) ** 2, np.cos(k / 2) ** 2, ring_factor(N, qs)
    mu0 = K * (a * a + h * h) / (model.K_h * a * a)

    def shape(mu):
        return 8.0 / a**3 * s2 * s2 / (c2 + mu * s2) * rf

    def one(g):  # least squares in relative error: kappa with the shape g
        return np.sum(g / dk) / np.sum((g / dk) ** 2)

    two = least_squares(lambda p: (p[0] * shape(p[1]) - dk) / dk, [kappa_rigid(K, a, h), mu0]).x
    return one(shape(mu0)), two, one(shape(0.0)), mu0


@pytest.mark.parametrize("K_h", [1.0, 100.0])
def test_bilayer_kappa_eff_from_the_spectrum(K_h):
    """kappa_eff from the static radial stiffness of modes q = 8..20 (N = 128, h = 2 a, h/R = 0.10).

    Hold the mid-surface's radial mode, let the tangential, thickness and slip motions relax (the Schur
    complement of J(q), the q -> 0 rate of the radial mode with the others slaved), subtract the
    ring chain's 4 K (sin^2(q phi/2) - sin^2(phi/2)) (exact, no bending) and fit
    kappa (8/a^3) sin^4(k/2) / (cos^2(k/2) + mu sin^2(k/2)) x ring_factor:
    kappa within 2 % of K a h^2 / 2 (measured 1.0 %, 0.3 % at K_h = 100 K; the residual is the
    ring correction O(1/q^2) ~ 1/q_min^2 = 1.6 %, and falls 4x when N and q double: see below);
    with mu free too, kappa within 4 % and mu within 6 % of K d0^2 / (K_h a^2) at K_h = K.
    """
    model, r = _bilayer_at_circle(N_SPEC, 2.0, K_h)
    kappa = kappa_rigid(model.K, model.bond, model.h)
    assert model.kappa_eff == pytest.approx(kappa)
    k1, (k2, mu2), k_rigid_shape, mu0 = _kappa_fit(model, r, Q_FIT)
    assert abs(k1 / kappa - 1) < 0.02
    if K_h == 1.0:
        assert abs(k2 / kappa - 1) < 0.04 and abs(mu2 / mu0 - 1) < 0.06
        assert k_rigid_shape / kappa < 0.7  # without the slip (mu = 0) the fit is off by > 30 %
    else:
        assert abs(k_rigid_shape / kappa - 1) < 0.02  # K_h = 100 K is rigid here (mu = 0.05)


def test_bilayer_kappa_fit_converges_as_ring_corrections():
    """Doubling N and q (same q phi, same h/a and K_h) cuts the fit's error by ~4x: it is O((kR)^-2)."""
    e = []
    for N, qs in ((128, Q_FIT), (256, 2 * Q_FIT)):
        model, r = _bilayer_at_circle(N, 2.0, 1.0)
        e.append(abs(_kappa_fit(model, r, qs)[0] / kappa_rigid(model.K, model.bond, model.h) - 1))
    assert e[0] / e[1] > 3.0, e


@pytest.mark.parametrize("twist", [False, True])
def test_coupling_has_no_out_of_plane_stiffness(twist):
    """At the reference circle the rungs and diagonals (unstressed, in the plane) add nothing to the z blocks:
    bending out of the ladder's plane (and its torsion) is not resisted by the coupling."""
    model, r = _bilayer_at_circle(64, 2.0, 5.0)
    model = model.with_(twist=twist)
    B = model.jacobian_blocks(r)
    free = model.with_(K_h=0.0).jacobian_blocks(r)
    assert np.abs(B[..., 2, :] - free[..., 2, :]).max() < 1e-14 * np.abs(B).max()
    assert np.abs(B[..., :, 2] - free[..., :, 2]).max() < 1e-14 * np.abs(B).max()


def test_twist_pressure_on_the_axis_is_planar(rng):
    """The hold puts the inner forced sites on the axis (x = z = 0): there e_t -> e_z (Eq. 8 in the plane),
    so the twist forces on every row equal the planar ones for a planar state."""
    N = 32
    m = np.arange(N)
    r = []
    for R in (1.0, 0.8):
        th = 2.0 * np.pi * (m + 0.5 + 0.1 * rng.standard_normal(N)) / N  # no site on the y axis
        r.append(np.stack([R * np.cos(th), R * np.sin(th), np.zeros(N)], 1))
    r = np.concatenate(r)
    r[[N, N + N // 2], 0] = 0.0
    planar = BilayerChain(N=N, K=1.0, P=0.5, K_prime=25.0, F=0.4, K_h=1.3, h=0.2)
    assert np.abs(planar.with_(twist=True).forces(r) - planar.forces(r)).max() < 1e-14
