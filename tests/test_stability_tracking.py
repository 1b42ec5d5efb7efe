"""Carrying stability verdicts over along a branch (``label(..., warm=...)``): the determinant tracking.

Every carried-over verdict must be the eigen-solver's: each test labels the same points with tracking
and without (``track=False``: the eigen-solver at every point) and compares the verdicts, and checks
that verdicts were carried over at all (otherwise the comparison proves nothing).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from ringchain_ida import SteadySolver, ring_chain
from ringchain_ida.experiments.continuation import continue_model
from ringchain_ida.experiments.states import start_state
from ringchain_ida.solvers.stability import DECIDED, ZERO_SHIFT, det_sign, label


def _jordan_family(p: float, n: int = 40) -> sp.csc_matrix:
    """Upper bidiagonal: eigenvalues (the diagonal) 0, 0 (a Jordan pair: superdiagonal 1), 0 (semisimple),
    p (the crossing one) and -1 - k / n for the rest; couplings on the superdiagonal."""
    d = np.concatenate([[0.0, 0.0, 0.0, p], -1.0 - np.arange(n - 4) / n])
    e = np.concatenate([[1.0, 0.0, 0.3], 0.5 * np.ones(n - 4)])
    return sp.diags([d, e], [0, 1], format="csc")


@pytest.mark.parametrize("s", [-ZERO_SHIFT, ZERO_SHIFT])
def test_shifted_det_sign_ignores_exact_zero_modes_and_flips_at_the_shift(s: float) -> None:
    """det(J - s I) = prod (lambda - s): three exact zeros (one a Jordan pair) give the fixed factor (-s)^3,
    so the sign flips exactly where the real eigenvalue p crosses s, and nowhere else."""
    ps = np.concatenate([np.linspace(-1.0, 1.0, 21), [s - 1e-3 * abs(s), s + 1e-3 * abs(s)]])
    for p in ps:
        expect = np.sign((-s) ** 3 * (p - s)) * (-1) ** 36  # the 36 eigenvalues below -1 each give a factor -1
        assert det_sign(_jordan_family(float(p)), s) == expect, p
    # wide-band fallback (SuperLU): the same signs
    J = _jordan_family(0.3).toarray()
    J[0, -1] = 1e-3  # couples the first and the last unknown: not banded any more; an upper triangle still
    assert det_sign(sp.csc_matrix(J), s) == det_sign(_jordan_family(0.3), s)


def _relabel(seg, track: bool) -> list:
    """Label every point of a continued segment in order (warm-started), with or without tracking."""
    fam, b = seg.family, seg.branch
    out, warm = [], None
    for y, p in zip(b.states, b.p, strict=True):
        pr = fam.shape_problem(p)
        warm = label(pr, pr.full(y), full_space=True, warm=warm, track=track)
        out.append(warm)
    return out


@pytest.mark.parametrize("params", [{}, {"K_prime": 64.0}], ids=["K''=0", "K'=K"])
def test_tracking_through_the_fold_contact_and_symmetry_breaking_gives_the_eigen_solvers_verdicts(params) -> None:
    """Full-space labels along circle -> fold -> contact -> held branch: the symmetric verdict flips at the
    fold, the full-space one where rotation breaks the symmetry (K'' = 0: just off the circle, whose rotation is
    an exact zero mode); sectors with exact translation modes are carried over by the shifted determinant."""
    model = ring_chain(N=64, K=64.0, P=10.0 / 64, **params)
    sol = SteadySolver()
    r0, c = start_state(model, sol, "quarter")
    res = continue_model(model, "F", sol.solve(model, r0, c), full_space=True, contact=True, locate_onsets=False)
    inferred = flips = flips_full = 0
    for seg in res.segments:
        tracked, exact = _relabel(seg, True), _relabel(seg, False)
        assert [(a.stable, a.stable_full) for a in tracked] == [(b.stable, b.stable_full) for b in exact]
        # and what the continuation itself reported
        assert [(d["stable"], d["stable_full"]) for d in seg.branch.labels] == [
            (b.stable, b.stable_full) for b in exact
        ]
        inferred += sum(a.inferred > 0 for a in tracked)
        flips += sum(a.stable != b.stable for a, b in zip(exact, exact[1:], strict=False))
        flips_full += sum(a.stable_full != b.stable_full for a, b in zip(exact, exact[1:], strict=False))
        # a carried-over label reports no rates: null, never a stale number
        assert all(a.as_dict()["leading_full"] is None for a in tracked if a.inferred)
        # every carried-over label relies on a sector with exact zero modes (the translations)
        assert all(any(d.zero_modes and d.shift != 0 for d in a.dets) for a in tracked if a.inferred)
    assert inferred >= 5 and flips >= 1 and flips_full >= 1


def test_a_crossing_in_a_sector_with_zero_modes_is_caught() -> None:
    """Carry a stable verdict (with the rotation as an exact zero mode at F = 0) into states where the rotation
    is unstable: the zero mode's residual stops the carry-over, and an eigenvalue crossing the shift flips the
    sign; the verdicts equal the eigen-solver's at every step."""
    model = ring_chain(N=64, K=64.0, P=10.0 / 64)
    sol = SteadySolver()
    r0, c = start_state(model, sol, "quarter")
    st = sol.solve(model, r0, c)
    lab0 = label(st.problem, st.r, full_space=True)
    rot = [d for d in lab0.dets if "rotation_z" in d.zero_modes]
    assert lab0.decided and lab0.stable_full and rot and rot[0].shift == -ZERO_SHIFT * model.rate_scale
    for F in (1e-12, 1e-9, 1e-6, 1e-3):
        s = sol.polish_only(model.with_(F=F), st.r, st.problem.constraints)
        got = label(s.problem, s.r, full_space=True, warm=lab0)
        exact = label(s.problem, s.r, full_space=True, track=False)
        assert (got.stable, got.stable_full) == (exact.stable, exact.stable_full), F
        if not exact.stable_full:
            assert not got.inferred
    assert not exact.stable_full  # the last one is unstable: the test can fail
    assert DECIDED > ZERO_SHIFT


def test_det_sign_of_random_band_matrices_equals_numpy() -> None:
    """The compiled band LU (partial pivoting, as dgbtf2) against the dense determinant, shifts included."""
    rng = np.random.default_rng(7)
    for _ in range(200):
        n, ml, mu = int(rng.integers(12, 50)), int(rng.integers(0, 4)), int(rng.integers(0, 4))
        offs = list(range(-ml, mu + 1))
        A = sp.diags([rng.standard_normal(n - abs(k)) for k in offs], offs, format="csc")
        s = float(rng.standard_normal())
        assert det_sign(A, s) == np.sign(np.linalg.det(A.toarray() - s * np.eye(n)))
    assert det_sign(sp.csc_matrix(np.diag([1.0, 0.0, 2.0] + [1.0] * 20))) == 0  # exactly singular


def test_a_rigid_motion_becoming_an_exact_zero_mode_stops_the_carry_over() -> None:
    """Down to the circle (K'' = 0): unstable to rotation at every F > 0, stable at F = 0, where the rotation is an
    exact zero mode (removed from the spectrum, not crossing zero): the verdict there must be computed."""
    model = ring_chain(N=64, K=64.0, P=10.0 / 64)
    sol = SteadySolver()
    r0, c = start_state(model, sol, "quarter")
    st = sol.solve(model.with_(F=0.2), r0, c)
    warm = None
    got, exact = [], []
    for F in np.round(np.arange(0.2, -1e-9, -0.025), 12):
        st = sol.polish_only(model.with_(F=float(F)), st.r, st.problem.constraints)
        warm = label(st.problem, st.r, full_space=True, warm=warm)
        got.append((warm.stable_full, warm.inferred > 0))
        exact.append(label(st.problem, st.r, full_space=True, track=False).stable_full)
    assert [g for g, _ in got] == exact
    assert exact[-1] and not any(exact[:-1])  # stable only on the circle
    assert any(inf for _, inf in got[:-1]) and not got[-1][1]  # carried over on the way, computed at the end


def _sweep_case(case: str):
    """(model, parameter, values, start, solver): the ring chain in F through the fold's jump and back to the circle,
    or the twist (K' = K, N = 120) in phi0 through the symmetry-breaking branch point and the contact."""
    sol = SteadySolver()
    if case == "twist":
        from ringchain_ida.experiments.dynamics import prepare
        from ringchain_ida.model import make_model

        model = make_model("twist", N=120, K=64.0, P=0.01, K_prime=64.0)
        return (
            model,
            "phi0",
            np.round(np.arange(1.5, 2.3, 0.02), 12),
            prepare(model, "phi0", 1.5, sol, "quarter", step=0.1),
            sol,
        )
    model = ring_chain(N=64, K=64.0, P=10.0 / 64, **({"K_prime": 64.0} if case == "K'=K" else {}))
    r0, c = start_state(model, sol, "quarter")
    values = np.round(np.concatenate([np.arange(0.0, 2.0, 0.05), np.arange(2.0, -1e-9, -0.1)]), 12)
    return model, "F", values, sol.solve(model, r0, c), sol


@pytest.mark.parametrize("case", ["K''=0", "K'=K", "twist"])
def test_sweep_with_stability_tracked_equals_untracked(case: str, monkeypatch) -> None:
    """A quasi-static sweep with labels (through the fold's jump and the contact, a symmetry-breaking branch
    point): the same points and verdicts with tracking as with the eigen-solver at every point; the rates of the
    points on both sides of each change of verdict and of every full-space unstable point are computed."""
    import ringchain_ida.experiments.sweep as sweep

    model, parameter, values, st, sol = _sweep_case(case)
    tracked = sweep.run_leg(model, parameter, values, st, sol, with_stability=True)
    real = sweep.label
    monkeypatch.setattr(sweep, "label", lambda *a, **k: real(*a, **{**k, "track": False}))
    exact = sweep.run_leg(model, parameter, values, st, sol, with_stability=True)
    verdicts = lambda leg: [(p.value, p.held, p.stable, p.stable_full) for p in leg.points]  # noqa: E731
    assert verdicts(tracked) == verdicts(exact)
    pts = tracked.points
    assert sum(np.isnan(p.leading) for p in pts) >= 5
    changes = 0
    for a, b in zip(pts, pts[1:], strict=False):
        if a.held == b.held and (a.stable, a.stable_full) != (b.stable, b.stable_full):  # a change of verdict
            assert np.isfinite(a.leading) and np.isfinite(b.leading)
            changes += 1
    assert changes >= 1
    assert all(np.isfinite(p.leading_full) for p in pts if p.stable_full is False)
