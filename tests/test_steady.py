"""Steady states: Fig. 1 radii, the constricted state, contact hold/release, fixed X, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ringchain_ida.model import ParameterError, RingChain, geometry, ring_chain
from ringchain_ida.model.problem import Constraints, Problem
from ringchain_ida.solvers.errors import SolverError
from ringchain_ida.solvers.polish import NewtonPolisher
from ringchain_ida.solvers.steady import SteadySolver, steady_state


def centroid_radius(r: np.ndarray) -> tuple[float, float]:
    """Mean distance from the centroid and the largest deviation from it."""
    d = np.linalg.norm(r - r.mean(axis=0), axis=1)
    return float(d.mean()), float(np.abs(d - d.mean()).max())


def stage_names(s) -> list[str]:
    return [st["stage"] for st in s.stages]


# --- Fig. 1: the circle --------------------------------------------------------------


@pytest.mark.parametrize("P", [0.002, 0.006, 0.01, 0.02])
def test_fig1_circle_radius(P):
    N, K = 1000, 64.0
    model = ring_chain(N=N, K=K, P=P)
    R = P / (4.0 * K * math.sin(math.pi / N) ** 2)  # Eq. (3), exact on the lattice
    s = steady_state(model, geometry.circle(N, 0.7 * R), tol=1e-12)
    relax_stages = [st for st in s.stages if st["stage"] == "relax"]
    assert relax_stages and relax_stages[0]["steps"] > 10  # it really relaxed from 0.7 R
    assert not s.held
    Rm, dev = centroid_radius(s.r)
    # Breathing mode: dR = (radial residual) / (4 K sin^2(pi/N)).  With the residual
    # <= 1e-12 force_scale = 1e-12 K 2 pi R / N this is dR / R <= 1e-12 N / (2 pi)
    # ~ 1.6e-10, so 1e-8 is a safe bound that still sees any O(1/N^2) error in R.
    assert s.residual <= 1e-12
    assert abs(Rm / R - 1.0) < 1e-8
    assert dev / R < 1e-8  # a circle, not just the right mean
    # The paper's continuum form: sin^2(pi/N) = (pi/N)^2 (1 - (pi/N)^2 / 3 + ...), so
    # R / (P N^2 / (4 K pi^2)) - 1 = (pi/N)^2 / 3 = 3.3e-6 at N = 1000: < 1e-5.
    R_cont = P * N**2 / (4.0 * K * math.pi**2)
    assert abs(Rm / R_cont - 1.0) < 1e-5
    assert abs(Rm / R_cont - 1.0) == pytest.approx((math.pi / N) ** 2 / 3.0, rel=1e-2)


# --- the constricted one-cell state at the paper's N ----------------------------------


def test_constricted_state_residual(f1_state, paper_model_f1):
    model = paper_model_f1
    s = f1_state
    assert not s.held and s.X > 0
    assert s.residual <= 1e-10
    # Independent of the DofMap: the full force on every particle (no pins here,
    # except z = 0 of the planar problem, where the force is 0 anyway).
    f = model.forces(s.r)
    assert np.abs(f).max() / model.force_scale <= 1e-10
    assert np.all(s.r[:, 2] == 0.0)
    # Mirror symmetry about both axes.
    N = model.N
    m = np.arange(N)
    assert np.abs(s.r[(N - m) % N] - s.r * [1, -1, 1]).max() < 1e-12 * model.circle_radius
    assert np.abs(s.r[(N // 2 - m) % N] - s.r * [-1, 1, 1]).max() < 1e-12 * model.circle_radius
    # F pulls the pair in: the neck is narrower than the circle.
    assert s.X < model.circle_radius


def test_cvode_alone_agrees_with_cvode_plus_kinsol(f1_state, paper_model_f1):
    model = paper_model_f1
    s_cv = steady_state(model, polish=False, relax_tol=1e-12, rtol=1e-11)
    assert "polish" not in stage_names(s_cv)
    assert s_cv.residual <= 1e-12
    # Both states have residual <= 1e-10 force_scale; their distance is at most
    # residual / (slowest decay rate, ~4 K sin^2(pi/N) ~ 2.5e-3) ~ 1e-7 R even with
    # the looser one, so 1e-6 R is a safe bound that a wrong state would violate.
    diff = np.abs(s_cv.r - f1_state.r).max() / model.circle_radius
    assert diff < 1e-6


# --- contact hold and release (Eq. 5), planar K'' = 0 ---------------------------------

NC, PC, KC = 200, 0.01, 64.0
F_EQ5 = NC * PC / (2.0 * math.pi)  # Eq. (5), continuum estimate of the release threshold


def two_cell_state(N: int, K: float, P: float) -> np.ndarray:
    """Two lattice circles of N/2 springs each, touching at the origin (i = 1 and N/2 + 1).

    Upper cell: particles m = 0..N/2 at R' (sin(m phi'), 1 - cos(m phi')), phi' = 4 pi / N,
    R' = P / (4 K sin^2(phi'/2)) (Eq. 3 for N/2 particles); the lower cell is its
    mirror image y -> -y (S1).  Both cells are counter-clockwise, like the circle.
    """
    ph = 4.0 * math.pi / N
    Rp = P / (4.0 * K * math.sin(ph / 2) ** 2)
    r = np.zeros((N, 3))
    m = np.arange(N // 2 + 1)
    r[m, 0] = Rp * np.sin(ph * m)
    r[m, 1] = Rp * (1.0 - np.cos(ph * m))
    k = np.arange(1, N // 2)
    r[N - k, 0] = r[k, 0]
    r[N - k, 1] = -r[k, 1]
    r[0] = 0.0
    r[N // 2] = 0.0
    return r


def release_threshold_exact(N: int, P: float) -> float:
    """f_x on the held particle of the two-cell state, plus F.

    Springs: K (r_2 + r_N - 2 r_1)_x = 2 K R' sin(phi') = P cot(phi'/2) (Eq. 5 before
    its continuum limit); the pressure on the contact particle itself: u_1 = e_y,
    so P u x e_z = +P e_x.  Hence F* = P (cot(2 pi / N) + 1).
    """
    return P * (1.0 / math.tan(2.0 * math.pi / N) + 1.0)


def model_c(F: float) -> RingChain:
    return ring_chain(N=NC, K=KC, P=PC, F=F)


def test_two_cell_state_is_held_equilibrium():
    r = two_cell_state(NC, KC, PC)
    problem = Problem(model_c(0.0), Constraints(hold=True))
    # It is a quarter-symmetric held state (to the roundoff of sin(m phi') vs sin(2 pi - m phi')).
    assert np.abs(problem.full(problem.free(r)) - r).max() < 1e-14 * np.abs(r).max()
    assert problem.residual(problem.free(r)) < 1e-12
    assert problem.model.pair_force(r) == pytest.approx(release_threshold_exact(NC, PC), rel=1e-12)


def test_held_state_stays_held_above_threshold():
    model = model_c(1.3 * F_EQ5)
    s = steady_state(model, two_cell_state(NC, KC, PC), Constraints(hold=True))
    assert s.held
    assert "release" not in stage_names(s)
    assert s.pair_force <= 0.0
    assert s.X == 0.0 and np.all(s.r[0] == 0.0) and np.all(s.r[NC // 2] == 0.0)
    assert s.residual <= 1e-10


def test_held_state_released_below_threshold():
    model = model_c(0.8 * F_EQ5)
    s = steady_state(model, two_cell_state(NC, KC, PC), Constraints(hold=True))
    assert not s.held
    assert "release" in stage_names(s)
    assert s.X > 0.0
    assert s.residual <= 1e-10
    # It is the open one-cell state: the same one relaxation reaches from the circle.
    s_circle = steady_state(model)
    assert not s_circle.held
    assert np.abs(s.r - s_circle.r).max() < 1e-6 * model.circle_radius


def test_release_threshold_bisection():
    """The F where pair_force of the held branch changes sign, found by bisection."""
    solver = SteadySolver()
    r2 = two_cell_state(NC, KC, PC)
    held = Constraints(hold=True)

    def v(F: float) -> float:
        s = solver.polish_only(model_c(F), r2, held)
        assert s.held and s.residual <= 1e-10
        return s.pair_force

    lo, hi = 0.5 * F_EQ5, 1.5 * F_EQ5
    assert v(lo) > 0.0 > v(hi)  # released below, held above
    while hi - lo > 1e-9 * F_EQ5:
        mid = 0.5 * (lo + hi)
        if v(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    F_star = 0.5 * (lo + hi)
    # Eq. (5) is the continuum estimate: the lattice value is
    # P (cot(2 pi/N) + 1) = N P / (2 pi) (1 + 2 pi / N + O(N^-2)), i.e. 3.1 % above
    # at N = 200 (the pressure on the contact particle itself).  4 % allows that
    # and nothing of order 1.
    assert abs(F_star / F_EQ5 - 1.0) < 0.04
    # ... and the exact lattice value, to the bisection and polish accuracy.
    assert F_star == pytest.approx(release_threshold_exact(NC, PC), rel=1e-7)


def test_contact_from_one_cell_above_fold():
    """From the open state at 0.8 F_c, raise F to 1.3 F_c (above the fold, which lies a

    few percent above F_c: 1.685 vs 1.595 at N = 1000 in the paper): the pair meets.
    """
    one = steady_state(model_c(0.8 * F_EQ5))
    assert not one.held and one.X > 0
    s = steady_state(model_c(1.3 * F_EQ5), one.r)
    names = stage_names(s)
    assert "contact" in names
    assert names.index("contact") > names.index("relax")
    assert s.held
    assert s.X == 0.0
    assert s.pair_force <= 0.0
    # The held branch does not depend on F (F acts only on the pinned x): it is the
    # two-cell state of test_two_cell_state_is_held_equilibrium.
    assert np.abs(s.r - two_cell_state(NC, KC, PC)).max() < 1e-6 * model_c(0.0).circle_radius


def test_hysteresis_just_above_threshold():
    """Subcritical (Fig. 2b): just above F*, the held and the open state both persist."""
    F = 1.01 * release_threshold_exact(NC, PC)
    held = steady_state(model_c(F), two_cell_state(NC, KC, PC), Constraints(hold=True))
    assert held.held and held.pair_force < 0.0
    open_ = steady_state(model_c(F))
    assert not open_.held and open_.X > 0.0


@pytest.mark.parametrize("twist", [False, True])
def test_release_force_equals_pair_force_on_symmetric_hold(twist):
    """Model.release_force: 'in the symmetric states it is f_x on i = 1 (Model.pair_force)'.

    For any quarter-symmetric held state the forces on i = 1 and i = N/2 + 1 are
    mirror images (S2), so (f_x(1) - f_x(N/2+1)) / 2 = f_x(1).
    """
    N = 64
    rng = np.random.default_rng(5)
    ref = geometry.circle(N, 1.0)
    ref[:, 0] *= 0.6
    model = ring_chain(N=N, K=1.0, P=0.5, K_prime=25.0, phi0=0.8 if twist else 0.0, twist=twist)
    problem = Problem(model, Constraints(hold=True, clamp_ref=ref if twist else None))
    base = ref.copy()
    if twist:
        base[:, 2] = 0.2
    r = problem.full(problem.free(base) + 0.02 * rng.standard_normal(problem.dofs.n))
    assert r[0, 0] == r[0, 2] == r[N // 2, 0] == r[N // 2, 2] == 0.0
    assert model.release_force(r) == pytest.approx(problem.model.pair_force(r), abs=1e-12 * model.force_scale)


# --- fixed X (Figs. 3, 6b) ------------------------------------------------------------


def test_fixed_X_pins_and_pair_force():
    X = 0.05
    model = model_c(0.8 * F_EQ5)
    s = steady_state(model, geometry.circle(NC, model.circle_radius), Constraints(fixed_X=X))
    assert not s.held
    assert s.r[0, 0] == X and s.r[NC // 2, 0] == -X
    assert np.all(s.r[[0, NC // 2], 1:] == 0.0)
    assert s.pair_force == model.forces(s.r)[0, 0]
    assert s.residual <= 1e-10  # of the free unknowns only; row 0 is v, not 0


def test_fixed_X_v_shifts_by_F():
    """Planar: F acts only on the pinned particles, so the state is F-independent and v(X; F) = v(X; 0) - F."""
    X = 0.05
    F = 0.8 * F_EQ5
    r0 = geometry.circle(NC, model_c(0.0).circle_radius)
    sF = steady_state(model_c(F), r0, Constraints(fixed_X=X))
    s0 = steady_state(model_c(0.0), r0, Constraints(fixed_X=X))
    R = model_c(0.0).circle_radius
    assert np.abs(sF.r - s0.r).max() <= 1e-12 * R
    assert sF.pair_force - s0.pair_force == pytest.approx(-F, abs=1e-12 * model_c(0.0).force_scale)


def test_fixed_X_root_is_the_free_steady_state():
    """v(X) = 0 at the X of the freely relaxed one-cell state, and v decreases there (stable root)."""
    model = model_c(0.8 * F_EQ5)
    free = steady_state(model)
    Xs = free.X
    solver = SteadySolver()

    def v(X: float) -> float:
        return solver.solve(model, free.r, Constraints(fixed_X=X)).pair_force

    # At X = X_s the fixed-X problem has the free state as its solution, so v is its
    # row-0 residual: <= 1e-10 force_scale (plus the Newton tolerance of this solve).
    assert abs(v(Xs)) <= 1e-9 * model.force_scale
    assert v(0.9 * Xs) > 0.0 > v(1.1 * Xs)


def test_fixed_X_twist_pins():
    N = 64
    ref = steady_state(ring_chain(N=N, K_prime=64.0)).r  # the F = 0 spheroid (K' = K)
    model = ring_chain(N=N, K_prime=64.0, phi0=1.0, twist=True)
    X = 0.5 * ref[0, 0]
    s = steady_state(model, ref, Constraints(fixed_X=X, clamp_ref=ref))
    assert s.r[0, 0] == X and s.r[N // 2, 0] == -X
    assert np.all(s.r[[0, N // 2], 1:] == 0.0)
    assert s.X == X
    assert s.residual <= 1e-10
    assert s.pair_force == model.forces(s.r)[0, 0]


# --- errors ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kw,field",
    [
        (dict(N=64, K=0.0), "K"),
        (dict(N=64, K=-1.0), "K"),
        (dict(N=64, P=-0.01), "P"),
        (dict(N=65), "N"),
        (dict(N=17), "N"),
        (dict(N=14), "N"),
        (dict(N=8), "N"),
    ],
)
def test_ringchain_rejects_bad_parameters(kw, field):
    with pytest.raises(ParameterError, match=rf"^{field}\b"):
        ring_chain(**kw)


def test_ringchain_accepts_boundary_values():
    """N = 16 and P = 0 are the boundary values the model admits; just below each, it refuses."""
    m = ring_chain(N=16, P=0.0)
    assert (m.N, m.P, m.K2) == (16, 0.0, 0.0)
    assert m.force_scale > 0  # P = 0: the force scale falls back to K 2 pi / N (no circle radius)
    with pytest.raises(ParameterError, match="at least 16"):
        ring_chain(N=14)
    with pytest.raises(ParameterError, match="P must be non-negative"):
        ring_chain(N=16, P=-1e-300)


def test_problem_rejects_inconsistent_constraints():
    with pytest.raises(ParameterError, match="clamp_ref"):
        Problem(ring_chain(N=64, twist=True), Constraints())
    with pytest.raises(ParameterError, match="exclude"):
        Problem(ring_chain(N=64), Constraints(hold=True, fixed_X=0.1))


def test_kinsol_failure_names_the_stage():
    N = 64
    model = ring_chain(N=N, F=0.3)
    problem = Problem(model, Constraints())
    rng = np.random.default_rng(2)
    wild = geometry.circle(N, model.circle_radius) * (1.0 + 0.3 * rng.standard_normal((N, 1)))
    with pytest.raises(SolverError) as exc:
        NewtonPolisher(problem, max_iters=1).solve(problem.free(wild))
    assert "polish" in exc.value.stage
    assert "polish" in str(exc.value)
    assert isinstance(exc.value, RuntimeError)


@pytest.mark.parametrize(
    ("symmetry", "K_prime", "want"), [("none", 0.0, [0, 1]), ("none", 64.0, [1]), ("quarter", 0.0, [])]
)
def test_translation_modes_follow_the_unknowns_and_live_with_their_structure(symmetry, K_prime, want) -> None:
    """The rigid translations Newton's result is re-centred along: x and y in the full planar ring at K'' = 0,
    y alone with the squeeze, none in the mirror-symmetric unknowns; what the structure can represent is
    kept in the structure's own cache (not under an id that a freed matrix could pass on)."""
    from ringchain_ida.solvers.steady import _translation_modes

    m = ring_chain(N=64, K=64.0, P=0.01, K_prime=K_prime)
    pr = Problem(m, Constraints(symmetry=symmetry))
    r = SteadySolver().solve(m, m.initial_state(), Constraints(symmetry=symmetry)).r
    assert _translation_modes(pr, r) == want
    fresh = Problem(m.with_(F=0.1), Constraints(symmetry=symmetry))  # another problem of the same structure
    assert fresh.dofs.structure is pr.dofs.structure
    assert _translation_modes(fresh, r) == want
    if not pr.dofs.fixed_coordinates().all():
        assert pr.dofs.structure["translations"] is bool(want)


@pytest.mark.parametrize("symmetry", ["quarter", "none"])
def test_band_index_writes_the_jacobian_into_band_storage(symmetry) -> None:
    """``band_index`` (the polisher's and the bordered solver's fill of SUNDIALS band storage): the band
    matrix filled through it multiplies like the CSC Jacobian, for the quarter unknowns and for the full
    ring's interleaved (cyclic) ordering, at a perturbed constricted state."""
    from sundials4py import core

    from ringchain_ida.solvers.polish import band_index

    model = ring_chain(N=64, K=64.0, P=0.1, K_prime=64.0, F=0.5)
    problem = Problem(model, Constraints(symmetry=symmetry))
    y = problem.free(model.initial_state()) + 1e-3 * np.sin(np.arange(problem.dofs.n))
    J = problem.jac_matrix(y)
    ml, mu = problem.bandwidths()
    _, ctx = core.SUNContext_Create(core.SUN_COMM_NULL)
    A = core.SUNBandMatrix(problem.dofs.n, mu, ml, ctx)
    data = core.SUNBandMatrix_Data(A)
    data[:] = 0.0
    data[band_index(problem.pattern, A)] = J.data
    x = np.cos(np.arange(problem.dofs.n))
    xv, Ax = core.N_VNew_Serial(problem.dofs.n, ctx), core.N_VNew_Serial(problem.dofs.n, ctx)
    core.N_VGetArrayPointer(xv)[:] = x
    assert core.SUNMatMatvec(A, xv, Ax) == 0
    np.testing.assert_allclose(core.N_VGetArrayPointer(Ax), J @ x, rtol=1e-13, atol=1e-13 * abs(J).max())
