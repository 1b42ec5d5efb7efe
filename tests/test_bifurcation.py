"""Bifurcation tools on problems with known answers: test functions, folds, fold curves, a cusp, pitchforks.

The fold problems are normal forms F(x, z; p) = (f(x, p), A z + x^2 e_1 / 2) (z: stable banded modes)
seen through banded changes of coordinates, G(y) = S F(T y): folds, fold curves and cusps are
invariant, while J = S J_F T has no structural zero pivot.  The pitchfork problem has an exact
bifurcating branch (u = a 1 is invariant under the Neumann Laplacian).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from ringchain_ida.solvers.bifurcation import (
    CurveEvent,
    Status,
    continue_singular_curve,
    locate_singular,
    switch_branch,
)
from ringchain_ida.solvers.palc import pseudo_arclength
from ringchain_ida.solvers.stability import det_sign
from ringchain_ida.solvers.testfunctions import Bordered, SingularityTest, _well_conditioned

# --- normal forms in banded coordinates -------------------------------------------------------


def _tridiag(n: int, lo: float, d, up: float) -> sp.csc_matrix:
    return sp.diags([lo * np.ones(n - 1), d * np.ones(n), up * np.ones(n - 1)], [-1, 0, 1], format="csc")


def _mixed(f, fx, fp, n: int = 30):
    """G(y, *p) = S F(T y, *p) with F = (f(x, *p), A z + x^2 e_1 / 2); returns G, J, Gp, x(y)."""
    A = _tridiag(n - 1, 0.3, -(np.arange(1, n) + 1.0), 0.2)
    S, T = _tridiag(n, 0.2, 1.0, 0.1), _tridiag(n, 0.15, 1.0, -0.1)
    e1 = np.zeros(n - 1)
    e1[0] = 1.0
    # J_F = [[f_x, 0], [x e_1, A]] on a fixed CSC pattern: column 0 holds (f_x, x) in data[0:2]
    JF0 = sp.bmat([[np.ones((1, 1)), None], [e1[:, None], A]], format="csc")
    JF0.sort_indices()

    def F(xz, *p):
        x, z = xz[0], xz[1:]
        return np.concatenate([[f(x, *p)], A @ z + 0.5 * x**2 * e1])

    def JF(xz, *p):
        Jm = JF0.copy()
        Jm.data[0], Jm.data[1] = fx(xz[0], *p), xz[0]
        return Jm

    def G(y, *p):
        return S @ F(T @ y, *p)

    def J(y, *p):
        return (S @ JF(T @ y, *p) @ T).tocsc()

    def Gp(y, *p):
        cols = np.atleast_2d(np.asarray(fp(float((T @ y)[0]), *p), float))  # (1, n_params)
        out = S @ np.vstack([cols, np.zeros((n - 1, cols.shape[1]))])
        return out[:, 0] if len(p) == 1 else out  # (n,) for one parameter, (n, 2) for two

    return G, J, Gp, lambda y: float((T @ y)[0]), T


# --- the test function --------------------------------------------------------------------------


def _family(n: int = 40):
    rng = np.random.default_rng(0)  # real spectrum: off-diagonal products > 0
    A = sp.diags(
        [0.3 * np.abs(rng.normal(size=n - 1)), np.linspace(-2, 2, n), 0.2 * np.abs(rng.normal(size=n - 1))],
        [-1, 0, 1],
        format="csc",
    )
    return A, np.sort(np.linalg.eigvals(A.toarray()).real)


@pytest.mark.parametrize("dense_max", [64, 0])
def test_g_vanishes_exactly_where_M_is_singular(dense_max: int) -> None:
    """M(p) = A + p I: g changes sign exactly at p = -lambda_i (simple real eigenvalues); the located
    points have M singular to round-off and v, w its null vectors.  Band LU path with dense_max = 0."""
    A, lam = _family(12)
    M = lambda y, p: (A + p * sp.identity(A.shape[0])).tocsc()  # noqa: E731
    G, J, Gp = (lambda y, p: y.copy()), (lambda y, p: sp.identity(1, format="csc")), (lambda y, p: np.zeros(1))
    ps = np.linspace(-lam[-1] - 0.2, -lam[0] + 0.2, 200)
    pts = locate_singular(G, J, Gp, [np.zeros(1)] * ps.size, ps, M=M, dense_max=dense_max)
    assert len(pts) == lam.size
    assert np.max(np.abs(np.sort([q.p for q in pts]) - np.sort(-lam))) < 1e-12
    for q in pts:
        Mq = M(None, q.p)
        assert np.linalg.norm(Mq @ q.v) < 1e-11 * np.linalg.norm(q.v)
        assert np.linalg.norm(Mq.T @ q.w) < 1e-11 * np.linalg.norm(q.w)
        assert abs(q.g) < 1e-12 and q.bracket[0] * q.bracket[1] < 0
    # Between the roots the sign of g follows the eigenvalue nearest 0: sign(g) = -sign(lambda) sign(w.v).
    test = SingularityTest(M, grad="full", dense_max=dense_max)
    q = pts[3]
    test.set_borders(q.w, q.v)
    for dp in (-1e-3, 1e-3):
        lam_near = min(lam + q.p + dp, key=abs)  # the eigenvalue of M(q.p + dp) nearest 0
        assert np.sign(test(np.zeros(1), (q.p + dp,))) == -np.sign(lam_near) * np.sign(q.w @ q.v)


def test_det_sign_catches_a_crossing_that_g_hides() -> None:
    """Borders tracking one eigenvalue can hide a close second crossing behind a pole of g = -1/(c.M^-1 b);
    sign(det M) cannot: with it every crossing is located, without it one is missed."""
    A, lam = _family(40)
    M = lambda y, p: (A + p * sp.identity(A.shape[0])).tocsc()  # noqa: E731
    G, J, Gp = (lambda y, p: y.copy()), (lambda y, p: sp.identity(1, format="csc")), (lambda y, p: np.zeros(1))
    ps = np.linspace(-lam[-1] - 0.3, -lam[0] + 0.3, 801)[420:520]
    roots = np.sort(-lam)
    inside = roots[(roots > ps[0]) & (roots < ps[-1])]
    found = {d: locate_singular(G, J, Gp, [np.zeros(1)] * ps.size, ps, M=M, use_det=d) for d in (True, False)}
    assert len(found[True]) == inside.size and len(found[False]) == inside.size - 1
    assert np.max(np.abs(np.sort([q.p for q in found[True]]) - inside)) < 1e-12
    assert any(q.stats["det_bracket"] and q.bracket[0] * q.bracket[1] > 0 for q in found[True])
    assert det_sign(M(None, ps[0])) == np.sign(np.linalg.det(M(None, ps[0]).toarray()))


def test_gradients_of_g() -> None:
    """dg/dy, dg/dp = -w^T (dM/dz) v: the Jacobian form, the coloured and the full differences and an
    analytic callback against central differences of g itself (borders fixed)."""
    n = 14
    rng = np.random.default_rng(3)
    base = _tridiag(n, 0.4, 0.0, 0.3) + sp.diags(rng.normal(size=n))

    def Mgen(y, p):  # row i depends on y_{i-1}, y_i, y_{i+1}: not a Jacobian
        d = np.sin(y) + p * np.roll(y, 1) ** 2 * (np.arange(n) > 0) + 0.5 * np.roll(y, -1) * (np.arange(n) < n - 1)
        return (base + sp.diags(d) + p * _tridiag(n, 0.1, 0.0, 0.0)).tocsc()

    def G(y, p):  # a gradient system's Jacobian for the "jacobian" form
        return base @ y + np.sin(y) * p + 0.1 * y**3

    def J(y, p):
        return (base + sp.diags(np.cos(y) * p + 0.3 * y**2)).tocsc()

    y, p = rng.normal(size=n), 0.7

    def fd_grad(test, tv):
        h = 1e-6
        gy = np.array([(test(y + h * e, (p,)) - test(y - h * e, (p,))) / (2 * h) for e in np.eye(n)])
        return gy, (test(y, (p + h,)) - test(y, (p - h,))) / (2 * h)

    for M, grads in ((Mgen, ["full", "dependence"]), (J, ["jacobian", "full"])):
        for grad in grads:
            test = SingularityTest(M, grad=grad, dependence=1)
            test.initialize(y, (p,))
            tv = test.value(y, (p,))
            gy, gp = test.gradient(y, (p,), tv)
            ref_y, ref_p = fd_grad(test, tv)
            assert np.max(np.abs(gy - ref_y)) < 1e-7 * max(1.0, np.max(np.abs(ref_y))), grad
            assert abs(gp[0] - ref_p) < 1e-7 * max(1.0, abs(ref_p))

    # the analytic gradient of w.Mgen(y) v as a callback
    def exact(y_, ps, v, w):
        wv = w * v
        out = wv * np.cos(y_)
        out[:-1] += wv[1:] * ps[0] * 2 * y_[:-1]
        out[1:] += 0.5 * wv[:-1]
        return out

    cb = SingularityTest(Mgen, grad=exact)
    cb.initialize(y, (p,))
    tv = cb.value(y, (p,))
    ref_y, _ = fd_grad(cb, tv)
    assert np.max(np.abs(cb.gradient(y, (p,), tv)[0] - ref_y)) < 1e-7 * np.max(np.abs(ref_y))


# --- folds ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("dense_max", [64, 0])
def test_fold_located_on_a_branch(dense_max: int) -> None:
    """p - x^2 in banded coordinates: the fold at p = 0 by {G = 0, g(J) = 0}; v is the fold's null vector."""
    G, J, Gp, x_of, T = _mixed(lambda x, p: p - x**2, lambda x, p: -2 * x, lambda x, p: [1.0])
    n = T.shape[0]
    y0 = np.linalg.solve(T.toarray(), np.r_[1.0, np.zeros(n - 1)])
    br = pseudo_arclength(
        G, J, Gp, y0, 1.0, ds=0.1, ds_min=1e-6, ds_max=0.3, p_range=(-1.0, 2.0), max_steps=100, direction=-1
    )
    assert br.status == "p_range" and len(br.folds) == 1
    pts = locate_singular(G, J, Gp, br.states, br.p, dense_max=dense_max)
    assert len(pts) == 1 and pts[0].kind == "fold"
    f = pts[0]
    assert abs(f.p) < 1e-8 and abs(x_of(f.y)) < 1e-6 and f.residual < 1e-10
    Jf = J(f.y, f.p)
    assert np.linalg.norm(Jf @ f.v) < 1e-8 * np.linalg.norm(f.v)
    assert np.linalg.norm(Jf.T @ f.w) < 1e-8 * np.linalg.norm(f.w)


def test_fold_curve_matches_the_analytic_curve_with_an_event() -> None:
    """f = p1 - (x - p2)^2 + p2^3: the fold curve x = p2, p1 = -p2^3; the event x = 1/2 at (-1/8, 1/2)."""
    G, J, Gp, x_of, T = _mixed(
        lambda x, a, b: a - (x - b) ** 2 + b**3,
        lambda x, a, b: -2 * (x - b),
        lambda x, a, b: [1.0, 2 * (x - b) + 3 * b**2],
    )
    n = T.shape[0]
    y_guess = np.linalg.solve(T.toarray(), np.r_[0.02, np.zeros(n - 1)])  # off the curve: corrected at p2 = 0
    ev = CurveEvent("x_half", lambda y, a, b: x_of(y) - 0.5)
    c = continue_singular_curve(
        G, J, Gp, y_guess, 0.01, 0.0, ds=0.05, ds_max=0.2, p2_range=(-1.0, 1.0), max_steps=100, events=[ev]
    )
    assert c.status is Status.SUCCESS and c.message.endswith("p2_max")
    assert abs(c.p2[0]) < 1e-14 and c.p2[-1] == pytest.approx(1.0, abs=1e-12) and np.all(np.diff(c.p2) > 0)
    assert np.max(np.abs(c.p1 + c.p2**3)) < 1e-8
    assert max(abs(x_of(y) - b) for y, b in zip(c.states, c.p2, strict=True)) < 1e-8
    assert np.max(np.abs(c.g)) < 1e-9
    (hit,) = c.hits("x_half")
    assert abs(hit.p2 - 0.5) < 1e-8 and abs(hit.p1 + 0.125) < 1e-8
    # the other way, stopped by max_steps; and a terminal event
    c2 = continue_singular_curve(G, J, None, y_guess, 0.01, 0.0, ds=0.05, direction=-1, max_steps=3)
    assert c2.status is Status.MAX_STEPS and len(c2) == 4 and np.all(np.diff(c2.p2) < 0)
    assert np.max(np.abs(c2.p1 + c2.p2**3)) < 1e-8
    ev_t = CurveEvent("x_half", ev.fn, terminal=True)
    c3 = continue_singular_curve(
        G, J, Gp, y_guess, 0.01, 0.0, ds=0.05, ds_max=0.2, max_steps=100, events=[ev_t], dense_max=0
    )
    assert c3.status is Status.EVENT and abs(c3.p2[-1] - 0.5) < 1e-8 and abs(c3.p1[-1] + 0.125) < 1e-8


def test_cusp_where_the_fold_curve_branches_meet() -> None:
    """f = p1 + p2 x - x^3: fold curve 27 p1^2 = 4 p2^3 (p1 = -2x^3, p2 = 3x^2); from x = 1/sqrt(3) through the
    cusp (0, 0), located where w.D^2G[v, v] changes sign, onto the other branch (p1 > 0)."""
    G, J, Gp, x_of, T = _mixed(lambda x, a, b: a + b * x - x**3, lambda x, a, b: b - 3 * x**2, lambda x, a, b: [1.0, x])
    n = T.shape[0]
    x0 = 1 / np.sqrt(3.0)
    y0 = np.linalg.solve(T.toarray(), np.r_[x0, np.zeros(n - 1)])
    c = continue_singular_curve(
        G,
        J,
        Gp,
        y0,
        -2 * x0**3 + 1e-3,
        1.0,
        direction=-1,
        ds=0.05,
        ds_max=0.1,
        p2_range=(-1.0, 1.2),
        max_steps=200,
        cusp=True,
    )
    assert c.status is Status.SUCCESS and c.message.endswith("p2_max")
    assert np.max(np.abs(27 * c.p1**2 - 4 * c.p2**3)) < 1e-8
    (cusp,) = c.hits("cusp")
    assert abs(cusp.p1) < 1e-6 and abs(cusp.p2) < 1e-6 and abs(x_of(cusp.y)) < 1e-6
    assert c.p1[0] < 0 < c.p1[-1]  # the two branches of the fold curve
    q = c.quadratic
    assert np.sum(np.diff(np.sign(q)) != 0) == 1


# --- pitchforks ---------------------------------------------------------------------------------------

M_CELLS, C_U2, SIGMA = 8, 0.5, 1.0


def _neumann(m: int, k: float) -> sp.csr_matrix:
    L = _tridiag(m, 1.0, -2.0, 1.0).tolil()
    L[0, 0] = L[m - 1, m - 1] = -1.0
    return (k * L).tocsr()


T_LAP, L_Q = _neumann(M_CELLS, 2.0), _neumann(M_CELLS, 0.3)
PERM = np.ravel(np.column_stack([np.arange(M_CELLS), M_CELLS + np.arange(M_CELLS)]))


def _pitchfork(sub: bool):
    """y = (u_1, q_1, ..., u_m, q_m):  u' = T u + (2 p - q - p2^2) u -/+ u^3 (+ u^5),
    q' = -(q - p - s p^2) + L q + c u^2.

    Symmetric branch u = 0, q = p + s p^2; its odd block T + diag(2 p - q - p2^2) is singular at p - s p^2 = p2^2.
    Bifurcating branch u = a 1: p - s p^2 = (1 + c) a^2 (super), (c - 1) a^2 + a^4 (sub) at p2 = 0.
    """
    m = M_CELLS

    def split(y):
        return y[0::2], y[1::2]

    def G(y, p, p2=0.0):
        u, q = split(y)
        nl = u**3 - u**5 if sub else -(u**3)
        out = np.empty(2 * m)
        out[0::2] = T_LAP @ u + (2 * p - q - p2**2) * u + nl
        out[1::2] = -(q - p - SIGMA * p**2) + L_Q @ q + C_U2 * u**2
        return out

    def J(y, p, p2=0.0):
        u, q = split(y)
        dnl = 3 * u**2 - 5 * u**4 if sub else -3 * u**2
        B = sp.bmat(
            [[T_LAP + sp.diags(2 * p - q - p2**2 + dnl), sp.diags(-u)], [sp.diags(2 * C_U2 * u), L_Q - sp.identity(m)]],
            format="csr",
        )
        return B[PERM][:, PERM].tocsc()

    def Gp(y, p, p2=0.0):
        u, q = split(y)
        out = np.empty(2 * m)
        out[0::2], out[1::2] = 2 * u, 1.0 + 2 * SIGMA * p
        return out

    Gs = lambda q, p, p2=0.0: -(q - p - SIGMA * p**2) + L_Q @ q  # noqa: E731
    Js = lambda q, p, p2=0.0: (L_Q - sp.identity(m)).tocsc()  # noqa: E731
    Msec = lambda q, p, p2=0.0: (T_LAP + sp.diags(2 * p - q - p2**2)).tocsc()  # noqa: E731
    return G, J, Gp, Gs, Js, Msec


def _lift_state(q, p):
    return np.ravel(np.column_stack([np.zeros(M_CELLS), q]))


def _lift_mode(v, p):
    return np.ravel(np.column_stack([v, np.zeros(M_CELLS)]))


@pytest.fixture(scope="module")
def branch_point():
    """The symmetric branch (symmetric unknowns q) and its odd-sector branch point (M = the u-u block)."""
    *_, Gs, Js, Msec = _pitchfork(False)
    m = M_CELLS
    p0 = -0.15
    br = pseudo_arclength(
        Gs,
        Js,
        None,
        np.full(m, p0 + SIGMA * p0**2),
        p0,
        ds=0.05,
        ds_min=1e-6,
        ds_max=0.1,
        p_range=(-0.15, 0.2),
        max_steps=50,
    )
    pts = locate_singular(Gs, Js, None, br.states, br.p, M=Msec, dependence=0)
    return br, pts


def test_branch_point_located_in_the_sector_block(branch_point) -> None:
    _, pts = branch_point
    assert len(pts) == 1 and pts[0].kind == "singular"
    bp = pts[0]
    assert abs(bp.p) < 1e-8 and bp.iters >= 1
    assert np.allclose(bp.v / bp.v[0], 1.0, atol=1e-8)  # the constant mode of the Neumann Laplacian
    assert np.allclose(bp.y, bp.p + SIGMA * bp.p**2, atol=1e-10)


@pytest.mark.parametrize("sub", [False, True])
def test_branch_switching_and_criticality(branch_point, sub: bool) -> None:
    _, (bp,) = branch_point
    G, J, Gp, *_ = _pitchfork(sub)
    m = M_CELLS

    def stable(y, p):
        return bool(np.max(np.linalg.eigvals(J(y, p).toarray()).real) < 0)

    bs = switch_branch(
        G,
        J,
        Gp,
        bp.y,
        bp.p,
        bp.v,
        lift_state=_lift_state,
        lift_mode=_lift_mode,
        stability=stable,
        max_steps=30,
        ds=0.05,
        ds_max=0.1,
        p_range=(-0.3, 0.3),
    )
    # s = v.(y - y*) = sqrt(m) a  ->  p = a2 s^2 + O(s^4) with a2 = (1 + c)/m or (c - 1)/m
    a2 = ((C_U2 - 1) if sub else (1 + C_U2)) / m
    assert bs.label == ("subcritical" if sub else "supercritical")
    assert abs(bs.a2 - a2) < 1e-6 * abs(a2) and abs(bs.a2_normal_form - a2) < 1e-5 * abs(a2)
    assert bs.unstable_side == 1 and bs.symmetric_stable == {-1: True, 1: False}
    assert bs.critical_eigenvalue[-1] < 0 < bs.critical_eigenvalue[1]
    assert abs(bs.coeffs[0]) < 1e-8 and bs.message == ""
    for sgn, b in bs.branches.items():
        assert b.status == "p_range" and len(b) > 5
        u = b.y[:, 0::2]
        a = u.mean(axis=1)
        assert np.max(np.abs(u - a[:, None])) < 1e-9
        assert np.all(np.sign(b.observable) == sgn)  # the amplitude s = v.(y - y*) keeps the side's sign
        p = np.array(b.p)
        rhs = (C_U2 - 1) * a**2 + a**4 if sub else (1 + C_U2) * a**2
        assert np.max(np.abs(p - SIGMA * p**2 - rhs)) < 1e-9
        if sub:  # the subcritical branch turns at a^2 = (1 - c)/2: p - s p^2 = -(1 - c)^2 / 4
            (fold,) = b.folds
            pf = (1 - np.sqrt(1 - 4 * SIGMA * (-((1 - C_U2) ** 2) / 4))) / (2 * SIGMA)
            assert abs(fold.p - pf) < 1e-8
            assert not any(b.labels[: fold.index + 1])  # unstable up to the fold
        else:
            assert all(b.labels)  # the supercritical branch is stable


def test_branch_point_curve_in_two_parameters(branch_point) -> None:
    """The odd-sector branch point continued in (p, p2): p - s p^2 = p2^2 (M a sector block, not J)."""
    _, (bp,) = branch_point
    *_, Gs, Js, Msec = _pitchfork(False)
    Gp2 = lambda q, p, p2: np.column_stack([np.full(q.size, 1.0 + 2 * SIGMA * p), np.zeros(q.size)])  # noqa: E731
    c = continue_singular_curve(
        Gs, Js, Gp2, bp.y, bp.p, 0.0, M=Msec, dependence=0, ds=0.05, ds_max=0.1, p2_range=(-0.4, 0.4), max_steps=100
    )
    assert c.status is Status.SUCCESS and c.p2[-1] == pytest.approx(0.4, abs=1e-12)
    assert np.max(np.abs(c.p1 - SIGMA * c.p1**2 - c.p2**2)) < 1e-8
    assert np.max(np.abs(c.states - (c.p1 + SIGMA * c.p1**2)[:, None])) < 1e-9


def test_branch_switching_refuses_a_two_dimensional_kernel() -> None:
    """Two identical odd modes (u, u') -> (p - u^2) (u, u'): the kernel at p = 0 is 2-D, the branch along one
    mode is not unique in this space; switch_branch says so instead of returning a wrong coefficient."""

    def G(y, p):
        return (p - y @ y) * y

    def J(y, p):
        return sp.csc_matrix((p - y @ y) * np.eye(2) - 2 * np.outer(y, y))

    with pytest.raises(ValueError, match="no simple kernel"):
        switch_branch(G, J, lambda y, p: y.copy(), np.zeros(2), 0.0, np.array([1.0, 0.0]))


def test_one_by_one_schur_complement_fast_path() -> None:
    """The 1 x 1 Schur complement's shortcuts decide and solve as LAPACK does."""
    assert _well_conditioned(np.array([[2.5]])) and not _well_conditioned(np.array([[0.0]]))
    assert not _well_conditioned(np.array([[np.nan]]))
    assert not _well_conditioned(np.array([[1.0, 1.0], [1.0, 1.0]])) and _well_conditioned(np.eye(2))
    rng = np.random.default_rng(5)
    n = 80
    M = _tridiag(n, 0.3, rng.uniform(1.0, 2.0, n), -0.2)
    b, c = rng.standard_normal(n), rng.standard_normal(n)
    from ringchain_ida.solvers.bordered import BandLU, new_context

    K = Bordered(M, b, c, np.zeros((1, 1)), lu=BandLU(new_context(), n), dense_max=0)
    assert K.mode == "band"
    r_y, r_q = rng.standard_normal(n), np.array([0.7])
    x_y, x_q = K._eliminate(r_y, r_q)
    bb = K.band.solve(r_y)
    ref_q = np.linalg.solve(K.S, r_q - K.C.T @ bb)
    assert np.array_equal(x_q, ref_q) and np.array_equal(x_y, bb - K.X @ ref_q)


def test_linearisation_reused_at_the_same_point_with_other_rows() -> None:
    """A second linearisation at the same u (new arclength rows) evaluates J, G_p and g's gradient once."""
    G, J, Gp, _, _ = _mixed(lambda x, p, q: p + q * x - x**2, lambda x, p, q: q - 2 * x, lambda x, p, q: [1.0, x])
    calls = {"J": 0}

    def Jc(y, *p):
        calls["J"] += 1
        return J(y, *p)

    from ringchain_ida.solvers.bifurcation import _augmented

    n = 30
    y0 = np.linspace(0.1, 0.2, n)
    ps = (0.3, 0.5)
    kw = dict(grad=None, dependence=None, grad_p=None, f_scale=1.0, g_scale=None)
    ys, psc, lo = np.ones(n), np.ones(2), np.full(2, -np.inf)
    aug, _ = _augmented(G, Jc, Gp, None, y0, ps, ys, psc, lo, 1e-10, 10, 0, 1, **kw)
    aug.test.initialize(y0, ps)
    u = np.concatenate([y0, ps])
    aug.rows_y, aug.rows_p = np.ones((n, 1)), np.ones((1, 2))
    K1 = aug.linearize(u)
    j1 = calls["J"]
    aug.rows_y, aug.rows_p = np.full((n, 1), 2.0), np.full((1, 2), 3.0)
    K2 = aug.linearize(u)
    assert calls["J"] == j1  # no new J (nor G_p, gradient) at the same point
    assert np.array_equal(K2.C[:, 0], K1.C[:, 0]) and np.array_equal(K2.C[:, 1], np.full(n, 2.0))
    aug.test.set_borders(aug.test.b, aug.test.c)  # new borders: g's gradient is stale, so it is recomputed
    aug.linearize(u)
    assert calls["J"] > j1


def test_curve_tangent_from_the_polishing_step_system() -> None:
    """The tangent after a curve step reuses its solve's last polishing system: no linearisation, and the
    same tangent (to the corrector's tolerance) as one factored at the point, on the analytic fold curve."""
    G, J, Gp, _, T = _mixed(
        lambda x, a, b: a - (x - b) ** 2 + b**3,
        lambda x, a, b: -2 * (x - b),
        lambda x, a, b: [1.0, 2 * (x - b) + 3 * b**2],
    )
    calls = {"J": 0}

    def Jc(y, *p):
        calls["J"] += 1
        return J(y, *p)

    from ringchain_ida.solvers.bifurcation import _augmented, _CurveCorrector

    n = T.shape[0]
    y0 = np.linalg.solve(T.toarray(), np.r_[0.31, np.zeros(n - 1)])  # x = 0.31: near (x, p1, p2) = (0.3, -0.027, 0.3)
    kw = dict(grad=None, dependence=None, grad_p=None, f_scale=1.0, g_scale=None)
    ys, psc, lo = np.ones(n), np.ones(2), np.full(2, -np.inf)
    aug, _ = _augmented(G, Jc, Gp, None, y0, (-0.02, 0.3), ys, psc, lo, 1e-10, 10, 0, 1, **kw)
    aug.test.initialize(y0, (-0.02, 0.3))
    corr = _CurveCorrector(aug, 1.0 / n * np.ones(n), np.ones(2))
    t = np.zeros(n + 2)
    t[n + 1] = 1.0
    z, info = corr.solve(np.concatenate([y0, [-0.02, 0.3]]), t / corr.norm(t), polish=1)
    assert info["system"] is not None
    j0 = calls["J"]
    t_reused = corr.tangent(z, t, info["system"])
    assert calls["J"] == j0  # nothing linearised
    t_fresh = corr.tangent(z, t)
    assert calls["J"] > j0
    assert np.max(np.abs(t_reused - t_fresh)) < 1e-9
    b = z[n + 1]
    assert t_reused[n] / t_reused[n + 1] == pytest.approx(-3 * b**2, rel=1e-8)  # dp1/dp2 on p1 = -p2^3


def test_bordered_row_sum_norm_from_the_csc_arrays() -> None:
    """max row sum of |K| from M's CSC arrays: scipy's abs(M).sum(axis=1) bit for bit, and the dense norm."""
    rng = np.random.default_rng(7)
    n = 90
    M = sp.random(n, n, density=0.05, random_state=3, format="csc") + _tridiag(n, 0.3, rng.uniform(1.0, 2.0, n), -0.2)
    M = sp.csc_matrix(M)
    M.data *= 10.0 ** rng.uniform(-6, 6, M.nnz) * np.sign(rng.standard_normal(M.nnz))
    B, C = rng.standard_normal((n, 2)), rng.standard_normal((n, 2))
    K = Bordered(M, B, C, rng.standard_normal((2, 2)), dense_max=0)
    top = np.asarray(abs(M).sum(axis=1)).ravel() + np.abs(B).sum(axis=1)
    bottom = np.abs(C).sum(axis=0) + np.abs(K.D).sum(axis=1)
    assert K._row_sum_max() == max(top.max(), bottom.max())
    assert K._row_sum_max() == pytest.approx(np.abs(K._dense()).sum(axis=1).max(), rel=1e-14)


def test_locate_singular_evaluates_M_once_per_branch_point() -> None:
    """The scan evaluates M once at each branch point (its test value on both sides, det sign, new borders)."""
    G, J, Gp, _, T = _mixed(lambda x, p: p - x**2, lambda x, p: -2 * x, lambda x, p: [1.0])
    n = T.shape[0]
    y0 = np.linalg.solve(T.toarray(), np.r_[1.0, np.zeros(n - 1)])
    br = pseudo_arclength(
        G, J, Gp, y0, 1.0, ds=0.1, ds_min=1e-6, ds_max=0.3, p_range=(-1.0, 2.0), max_steps=100, direction=-1
    )
    seen: dict[bytes, int] = {}

    def M(y, p):
        key = y.tobytes() + np.float64(p).tobytes()
        seen[key] = seen.get(key, 0) + 1
        return J(y, p)

    pts = locate_singular(G, J, Gp, br.states, br.p, M=M)
    assert len(pts) == 1 and abs(pts[0].p) < 1e-8
    at_states = [seen.get(y.tobytes() + np.float64(p).tobytes(), 0) for y, p in zip(br.states, br.p, strict=True)]
    assert at_states == [1] * len(br.states)


def test_locate_singular_stops_after_the_point_asked() -> None:
    """p = x^3/3 - x continued through both folds: ``stop`` ends the scan after the first, which is the whole
    scan's first bit for bit."""
    G, J, Gp, x_of, T = _mixed(lambda x, p: p - (x**3 / 3 - x), lambda x, p: 1 - x**2, lambda x, p: [1.0])
    n = T.shape[0]
    y0 = np.linalg.solve(T.toarray(), np.r_[-2.0, np.zeros(n - 1)])
    br = pseudo_arclength(G, J, Gp, y0, -2.0 / 3.0, ds=0.1, ds_min=1e-6, ds_max=0.2, p_range=(-1.0, 1.0), max_steps=200)
    whole = locate_singular(G, J, Gp, br.states, br.p)
    assert [round(x_of(q.y), 6) for q in whole] == [-1.0, 1.0]
    asked = []
    one = locate_singular(G, J, Gp, br.states, br.p, stop=lambda q: asked.append(q.index) or True)
    assert len(one) == 1 and asked == [whole[0].index]
    assert one[0].p == whole[0].p and np.array_equal(one[0].y, whole[0].y)
