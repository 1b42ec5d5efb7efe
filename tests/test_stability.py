"""Linear stability and the rigid-rotation instability of the constricted state (K'' = 0).

Why the constricted state rotates: the internal forces g (springs, planar
pressure) are equivariant under rotations about z, g(Q r) = Q g(r).  Differentiating
along the rotation generator v = Omega r, Omega (a, b) = (-b, a), gives J v = Omega g(r);
at a steady state g = -F_ext (F_ext = -F e_x on i = 1, +F e_x on i = N/2 + 1), so
J v = (0, +F) on i = 1, (0, -F) on i = N/2 + 1 and 0 elsewhere.  The Rayleigh
quotient of the rigid rotation is therefore lambda_rot = <v, J v> / <v, v>
= 2 F X / sum |r_i - c|^2 > 0: a torque that grows any rotation, at a rate set by
the moment sum |r_i - c|^2 of the whole chain.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ringchain_ida.model import RingChain, geometry, ring_chain
from ringchain_ida.model.problem import Constraints, Problem
from ringchain_ida.solvers.relax import relax
from ringchain_ida.solvers.stability import stability
from ringchain_ida.solvers.steady import steady_state


def rotation_rate_estimate(model: RingChain, r: np.ndarray) -> float:
    """lambda_rot = 2 F X / sum |r_i - c|^2 (module docstring)."""
    X = 0.5 * (r[0, 0] - r[model.N // 2, 0])
    return 2.0 * model.F * X / float(np.sum((r - r.mean(axis=0)) ** 2))


def rotate_z(r: np.ndarray, a: float) -> np.ndarray:
    Q = np.array([[math.cos(a), -math.sin(a), 0.0], [math.sin(a), math.cos(a), 0.0], [0.0, 0.0, 1.0]])
    return r @ Q.T


def pair_angle(r: np.ndarray) -> float:
    """Angle of the forced pair's axis r_1 - r_{N/2+1} against e_x."""
    d = r[0] - r[r.shape[0] // 2]
    return math.atan2(d[1], d[0])


def test_rotation_generator_identity(f1_state, paper_model_f1):
    """J v = Omega g(r) = -Omega F_ext: the exact consequence of rotation equivariance."""
    model = paper_model_f1
    r = f1_state.r
    N = model.N
    problem = Problem(model, Constraints(symmetry="none"))
    v = np.stack([-r[:, 1], r[:, 0], np.zeros(N)], axis=1)
    Jv = problem.full(problem.jac_matrix(problem.free(r)) @ problem.free(v)) * [1, 1, 0]
    expected = np.zeros((N, 3))
    expected[0, 1] = model.F
    expected[N // 2, 1] = -model.F
    # Off only by Omega (residual) <= 1e-10 force_scale, and J's roundoff.
    assert np.abs(Jv - expected).max() <= 1e-9 * model.force_scale
    vy = problem.free(v)
    assert vy @ (problem.jac_matrix(problem.free(r)) @ vy) == pytest.approx(2 * model.F * f1_state.X, rel=1e-8)


def test_constricted_state_unstable_in_full_space(f1_state, paper_model_f1):
    model = paper_model_f1
    st = stability(Problem(model, Constraints(symmetry="none")), f1_state.r)
    # F breaks the rotation invariance, not the translations.
    assert set(st.zero_modes) == {"translation_x", "translation_y"}
    assert not st.stable
    lam = st.leading
    assert lam.real > 1e-2 * st.rate_scale  # clearly positive, not a leftover zero mode
    assert abs(lam.imag) < 1e-9 * st.rate_scale
    # The unstable mode is mostly the rigid rotation: its rate is of the order of the
    # rotation's Rayleigh quotient (not equal: J is not symmetric and the mode also
    # deforms the chain), so a factor-2 window.
    lam_rot = rotation_rate_estimate(model, f1_state.r)
    assert 0.5 < lam.real / lam_rot < 2.0


def test_constricted_state_stable_with_symmetry(f1_state, paper_model_f1):
    model = paper_model_f1
    st = stability(f1_state.problem, f1_state.r)  # quarter symmetry: no zero modes left
    assert st.zero_modes == []
    assert st.stable and st.leading.real < 0
    # The half symmetry (mirror through the pair) also excludes the rotation, which is
    # odd under it; the x translation remains a zero mode.
    sh = stability(Problem(model, Constraints(symmetry="half")), f1_state.r)
    assert sh.zero_modes == ["translation_x"]
    assert sh.stable


def test_circle_zero_modes_and_stability():
    model = ring_chain(N=200, K=64.0, P=0.01)
    r = geometry.circle(200, model.circle_radius)
    st = stability(Problem(model, Constraints(symmetry="none")), r)
    assert set(st.zero_modes) == {"translation_x", "translation_y", "rotation_z"}
    assert st.stable
    # The symmetric circle: the breathing mode decays at 4 K sin^2(pi/N) (Eq. 3 for the
    # radius: dR/dt = P - 4 K sin^2(pi/N) R), one of the eigenvalues.
    sq = stability(Problem(model, Constraints()), r, k=60)
    assert np.min(np.abs(sq.eigenvalues + sq.rate_scale)) < 1e-9 * sq.rate_scale


def test_sparse_eigs_path_matches_dense():
    """n > 400 uses shift-invert eigs; it must find the same leading eigenvalues as a dense solve."""
    N = 256
    model = ring_chain(N=N, K=64.0, P=0.01, F=0.3)  # F < N P / (2 pi) = 0.41: open state
    s = steady_state(model)
    assert not s.held
    problem = Problem(model, Constraints(symmetry="none"))
    assert problem.dofs.n > 400
    st = stability(problem, s.r, k=4)
    vals = np.linalg.eigvals(problem.jac_matrix(problem.free(s.r)).toarray())
    vals = np.delete(vals, np.argsort(np.abs(vals))[:2])  # the two translations
    vals = vals[np.argsort(-vals.real)][:4]
    # eigs runs at tol 1e-10; the dense values are exact to roundoff of |J| ~ 4K.
    assert np.allclose(st.eigenvalues.real, vals.real, rtol=0, atol=1e-6 * st.rate_scale)
    assert st.leading.real > 0  # the rotation instability again, at another N and F


def _relax_angle(model: RingChain, r0: np.ndarray, t_max: float) -> tuple[float, float]:
    problem = Problem(model, Constraints(symmetry="none"))
    # tol = 0: never 'steady'; events off: no contact.  rtol 1e-10 keeps the integration
    # error (atol = rtol R) far below the 1e-6 R rotation displacement being measured.
    res = relax(problem, problem.free(r0), tol=0.0, t_max=t_max, rtol=1e-10, events=False)
    assert res.status == "t_max"
    return pair_angle(problem.full(res.y)), res.t


def test_time_integration_sees_the_rotation(f1_state, paper_model_f1):
    model = paper_model_f1
    a0 = 1e-6
    lam_rot = rotation_rate_estimate(model, f1_state.r)
    t_max = math.log(100.0) / lam_rot  # ~100x growth if the rate is lambda_rot
    assert abs(pair_angle(f1_state.r)) < 1e-13
    a, t = _relax_angle(model, rotate_z(f1_state.r, a0), t_max)
    assert t >= t_max
    assert a / a0 > 10.0
    # F = 0 (the circle): the rotation is neutral, a zero mode; the angle stays put.
    m0 = model.with_(F=0.0)
    a_neutral, _ = _relax_angle(m0, rotate_z(geometry.circle(model.N, m0.circle_radius), a0), t_max)
    assert abs(a_neutral / a0 - 1.0) < 1e-2


def test_sector_decomposition_equals_the_full_space_spectrum() -> None:
    """At a mirror-symmetric state the full Jacobian splits into four sectors (chi1, chi2)."""
    from ringchain_ida import Constraints, Problem, ring_chain, steady_state
    from ringchain_ida.solvers.stability import full_space_stability, stability

    for K_prime in (0.0, 64.0):
        m = ring_chain(N=200, K=64, P=0.01, F=0.25, K_prime=K_prime)
        s = steady_state(m)
        full = stability(Problem(m, Constraints(symmetry="none")), s.r, k=4)
        sect = full_space_stability(s.problem, s.r, k=4)
        assert np.allclose(np.sort_complex(full.eigenvalues), np.sort_complex(sect.eigenvalues), atol=1e-10)
        assert not sect.stable and sect.sector == (-1, -1)  # odd under both mirrors, like a rotation about z


def test_compiled_band_shift_invert_solves_like_a_dense_solve() -> None:
    """``ShiftInvert`` (the compiled band LU and block solve behind every label's eigen-solve) against numpy on
    random band matrices, with and without row interchanges, for blocks and single vectors."""
    import scipy.sparse as sp

    from ringchain_ida.solvers.stability import ShiftInvert

    rng = np.random.default_rng(7)
    for trial in range(60):
        n, ml, mu = int(rng.integers(40, 90)), int(rng.integers(0, 5)), int(rng.integers(0, 5))
        A = sum(np.diag(rng.standard_normal(n - abs(d)), d) for d in range(-ml, mu + 1))
        if trial % 2:
            A[np.abs(A) < 0.7] = 0.0  # small diagonal entries: partial pivoting swaps rows
        sigma = 0.1 * float(rng.standard_normal())
        M = A - sigma * np.eye(n)
        si = ShiftInvert(sp.csc_matrix(A), sigma)
        assert si.band is not None  # the compiled path, not the SuperLU fallback
        B = rng.standard_normal((n, 5))
        expect = np.linalg.solve(M, B)
        scale = np.linalg.cond(M) * 1e-13
        assert np.allclose(si.solve(B), expect, rtol=0, atol=scale * np.abs(expect).max())
        assert np.allclose(si.solve(np.asfortranarray(B)), expect, rtol=0, atol=scale * np.abs(expect).max())
        x = si.solve(B[:, 0])
        assert x.shape == (n,) and np.allclose(x, expect[:, 0], rtol=0, atol=scale * np.abs(expect).max())


def test_rigid_modes_are_the_motions_the_unknowns_represent() -> None:
    """``rigid_modes`` (compiled) against its definition: v is kept iff full(free(v)) - b = v (no pinned coordinate
    moves, every coordinate follows its unknown), in the symmetric and full unknowns of an open and a held state."""
    from ringchain_ida.solvers.stability import RIGID, _rigid_candidates, rigid_modes

    model = ring_chain(N=64, K=64.0, P=10 / 64, F=0.5)
    s = steady_state(model)
    seen = set()
    for c in (s.problem.constraints, s.problem.constraints.with_(symmetry="none")):
        for sec in model.sectors(c.symmetry):
            pr = Problem(model, c.with_(sector=sec))
            got = rigid_modes(pr, s.r)
            for name, v in _rigid_candidates(s.r).items():
                vy = pr.free(v)
                back = pr.dofs.full(vy) - pr.dofs.b.reshape(v.shape)
                ok = np.abs(back - v).max() <= 1e-12 * (1 + np.abs(v).max()) and np.linalg.norm(vy) > 0
                assert (name in got) == ok, (c.symmetry, sec, name)
                if ok:
                    assert np.array_equal(got[name], vy)
                    seen.add(name)
    assert {"translation_x", "translation_y", "rotation_z"} <= seen <= set(RIGID)  # the planar ring's motions
