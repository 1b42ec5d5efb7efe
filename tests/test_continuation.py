"""Pseudo-arclength continuation: folds, tangent orientation, the contact and release events, labels.

Every reference value is computed independently: the normal form's fold is p = 0 by
construction, the ring chain's fold is the maximum of F(X) from the fixed-X scan, its
stable branch is the quasi-static sweep's, and the release thresholds have closed forms
(``experiments.theory``).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from ringchain_ida import SolverError, SteadySolver, ring_chain
from ringchain_ida.experiments.continuation import continue_model
from ringchain_ida.experiments.fixed_x import FixedXScanner
from ringchain_ida.experiments.states import start_state
from ringchain_ida.experiments.sweep import run_leg
from ringchain_ida.model import theory
from ringchain_ida.solvers.bordered import STAGE, BorderedCorrector
from ringchain_ida.solvers.palc import Event, pseudo_arclength

# --- the normal form p - y^2 (fold at p = 0) ------------------------------------------


def _scalar():
    G = lambda y, p: p - y**2  # noqa: E731
    J = lambda y, p: sp.csc_matrix(np.diag(-2.0 * y))  # noqa: E731
    return G, J


def test_scalar_fold_located_and_branch_comes_back() -> None:
    G, J = _scalar()
    stab = lambda y, p: bool(-2.0 * y[0] < 0)  # noqa: E731  (the 1x1 Jacobian's eigenvalue)
    br = pseudo_arclength(
        G,
        J,
        None,
        np.array([1.0]),
        1.0,
        ds=0.1,
        ds_min=1e-6,
        ds_max=0.3,
        p_range=(-1.0, 2.0),
        max_steps=200,
        direction=-1,
        stability=stab,
        observable=lambda y, p: float(y[0]),
    )
    assert br.status == "p_range"
    assert len(br.folds) == 1
    fold = br.folds[0]
    assert abs(fold.p) < 1e-8 and abs(fold.y[0]) < 1e-4
    p, y, tp = np.array(br.p), np.array(br.observable), np.array(br.tangent_p)
    k = fold.index
    # p decreases to the fold, then increases again on the other half (y < 0): the branch came back
    assert np.all(np.diff(p[: k + 1]) < 0) and np.all(np.diff(p[k + 1 :]) > 0)
    assert np.all(y[: k + 1] > 0) and np.all(y[k + 1 :] < 0)
    assert np.all(tp[: k + 1] < 0) and np.all(tp[k + 1 :] > 0)
    assert abs(p[-1] - 2.0) < 1e-10 and abs(y[-1] + np.sqrt(2.0)) < 1e-8  # stopped at p_max, located
    assert np.allclose(p, y**2, atol=1e-10)  # every point is on the branch
    ch = br.stability_changes()
    assert len(ch) == 1 and ch[0]["index"] == k and not ch[0]["to_stable"]


def test_banded_system_fold_and_event() -> None:
    """G = B F(y): F_i = p - c_i - y_i^2 with c_0 = 0 > c_i, B tridiagonal (so J is banded).

    The branch y_i = sqrt(p - c_i) folds only where y_0 = 0, at p = 0; a non-terminal event
    y_3 = 1 sits at p = c_3 + 1 (twice: before and after the fold, y_3 keeps its sign).
    """
    n = 40
    c = -np.linspace(0.0, 2.0, n)
    B = sp.diags([0.3 * np.ones(n - 1), np.ones(n), 0.2 * np.ones(n - 1)], [-1, 0, 1], format="csc")
    G = lambda y, p: B @ (p - c - y**2)  # noqa: E731
    J = lambda y, p: (B @ sp.diags(-2.0 * y)).tocsc()  # noqa: E731
    Gp = lambda y, p: B @ np.ones(n)  # noqa: E731
    p0 = 1.0
    y0 = np.sqrt(p0 - c) + 0.01  # the start is polished
    ev = Event("y3_is_1", lambda y, p: y[3] - 1.0, terminal=False)
    br = pseudo_arclength(
        G,
        J,
        Gp,
        y0,
        p0,
        ds=0.05,
        ds_min=1e-7,
        ds_max=0.2,
        p_range=(-0.5, 1.5),
        max_steps=300,
        direction=-1,
        events=[ev],
        observable=lambda y, p: float(y[0]),
    )
    assert br.status == "p_range" and len(br.folds) == 1
    f = br.folds[0]
    assert abs(f.p) < 1e-8 and abs(f.y[0]) < 1e-4
    assert np.allclose(f.y[1:], np.sqrt(f.p - c[1:]), atol=1e-6)
    hits = [e for e in br.events if e.kind == "y3_is_1"]
    assert len(hits) == 2 and all(abs(e.p - (c[3] + 1.0)) < 1e-8 for e in hits)
    assert hits[0].observable > 0 > hits[1].observable  # one on each side of the fold
    # The exact bordered preconditioner: GMRES needs ~1 iteration per Newton step.
    st = br.stats
    assert st["corrector_lin_iters"] <= 1.2 * st["corrector_newton_iters"]
    assert st["corrector_fallback_lu"] == 0


def test_tangent_at_an_exact_fold_and_corrector_failure() -> None:
    G, J = _scalar()
    corr = BorderedCorrector(G, J, 1)
    # J = 0 exactly: the band LU has a zero pivot, the bordered system does not.
    t_y, t_p = corr.tangent(np.array([0.0]), 0.0, (np.array([-1.0]), 0.1))
    assert abs(t_p) < 1e-14 and t_y[0] == pytest.approx(-1.0)
    assert corr.counts["fallback_lu"] >= 1
    with pytest.raises(SolverError) as exc:  # p = -1: no equilibrium
        corr.solve_at(np.array([0.5]), -1.0)
    assert exc.value.stage == STAGE


# --- the ring chain -------------------------------------------------------------------


@pytest.fixture(scope="module")
def planar_F():
    """N = 200, K = 64, P = 0.01 (K'' = 0), continued in F from the circle."""
    model = ring_chain(N=200, K=64.0, P=0.01)
    sol = SteadySolver()
    r0, c = start_state(model, sol, "quarter")
    st = sol.solve(model, r0, c)
    res = continue_model(model, "F", st)
    return model, sol, r0, c, st, res


def test_ringchain_fold_equals_fixed_X_maximum(planar_F) -> None:
    model, sol, r0, c, _, res = planar_F
    assert len(res.folds) == 1
    sc = FixedXScanner(model, "F", c, sol, r0)
    R = model.circle_radius
    Xs = np.linspace(0.95 * R, 0.01 * R, 30)
    bracket = (0.0, 4.0 * model.force_scale)
    X_f, F_f = sc.fold(Xs, sc.branch(Xs, bracket), bracket)
    assert abs(res.folds[0]["F"] - F_f) < 1e-6
    assert abs(res.folds[0]["X"] - X_f) < 1e-3 * R  # X is flat in F there: only to sqrt(tolerance)


def test_ringchain_stable_branch_equals_sweep_and_labels_flip_at_fold(planar_F) -> None:
    model, sol, _, _, st, res = planar_F
    free = res.segments[0]
    assert free.kind == "free" and free.branch.status == "event:contact"
    b = free.branch
    k = b.folds[0].index
    stable = b.stable
    assert np.all(stable[: k + 1] == 1) and np.all(stable[k + 1 :] == 0)
    assert b.stability_changes()[0]["index"] == k
    # the stable part is the quasi-static sweep's branch
    values = np.array(b.p[1 : k + 1])
    leg = run_leg(model, "F", values, st, sol)
    X_sweep = np.array([p.X for p in leg.points])
    assert not any(p.held for p in leg.points)
    assert np.max(np.abs(X_sweep - np.array(b.observable[1 : k + 1]))) < 1e-8


def test_full_space_labels_report_the_rotation_instability() -> None:
    """K'' = 0: every constricted state (F > 0) is stable in the symmetric unknowns and unstable
    to rigid rotation in the full space; the circle (F = 0) is stable in both (zero modes removed)."""
    model = ring_chain(N=64, K=64.0, P=0.01)
    sol = SteadySolver()
    r0, c = start_state(model, sol, "quarter")
    st = sol.solve(model, r0, c)
    res = continue_model(model, "F", st, full_space=True, max_steps=4, contact=False)
    b = res.segments[0].branch
    assert b.labels[0]["stable"] and b.labels[0]["stable_full"]
    assert all(lab["stable"] and not lab["stable_full"] for lab in b.labels[1:])
    assert len(res.disagreements) == 1
    d = res.disagreements[0]
    assert d["kind"] == "symmetry-breaking instability" and d["F_from"] == b.p[1]
    assert 0.0 <= d["onset"]["F"] < b.p[1]


def test_ringchain_contact_and_release_threshold(planar_F) -> None:
    model, *_, res = planar_F
    F_rel = theory.release_force_estimate(model.N, model.P)
    assert len(res.contacts) == 1 and res.contacts[0]["X"] < 1e-10 * model.circle_radius
    assert [s.kind for s in res.segments[:2]] == ["free", "held"]
    held = res.segments[1]
    assert held.branch.p[-1] > held.branch.p[0]  # continued into the held region (F above release)
    assert np.all(held.branch.stable == 1)
    assert all(abs(x) == 0.0 for x in held.branch.observable)
    rel = [r for r in res.releases if r["segment"] == "held"]
    assert len(rel) == 1
    assert abs(rel[0]["F"] - F_rel) < 1e-8
    assert abs(res.contacts[0]["F"] - F_rel) < 1e-8  # the free branch meets the axis at the release value


def test_from_the_held_state_release_event_then_free_branch_back_to_the_circle() -> None:
    """Held at F = 0.5 > F_rel, continued down: the release is a located event on the held branch,
    then the free (unstable) branch rises to the fold and the stable one returns to F = 0."""
    model = ring_chain(N=200, K=64.0, P=0.01, F=0.5)
    sol = SteadySolver()
    r0, c = start_state(model, sol, "quarter")
    st = sol.solve(model, r0, c)
    assert st.held
    res = continue_model(model, "F", st, direction=-1)
    assert [s.kind for s in res.segments] == ["held", "free"]
    assert res.segments[0].branch.status == "event:release"
    rel = [r for r in res.releases if r["located"] == "event on the held branch"]
    assert len(rel) == 1 and abs(rel[0]["F"] - theory.release_force_estimate(model.N, model.P)) < 1e-8
    free = res.segments[1].branch
    assert free.status == "p_range" and free.p[-1] == 0.0 and len(free.folds) == 1
    circle = sol.solve(model.with_(F=0.0), r0, c)
    assert abs(free.observable[-1] - circle.X) < 1e-8
    assert free.stable[0] == 0 and free.stable[-1] == 1


def test_twist_fold_in_phi0_equals_fixed_X_maximum() -> None:
    """N = 160, K' = K, twist: continue in phi0 from 0 through the fold to the contact and release."""
    model = ring_chain(N=160, K=64.0, P=0.01, K_prime=64.0, twist=True)
    sol = SteadySolver()
    r0, c = start_state(model, sol, "quarter")
    st = sol.solve(model, r0, c)
    res = continue_model(model, "phi0", st, p_range=(0.0, np.pi))
    assert len(res.folds) == 1
    b = res.segments[0].branch
    k = b.folds[0].index
    assert np.all(b.stable[: k + 1] == 1) and b.stable[k + 1] == 0
    sc = FixedXScanner(model, "phi0", c, sol, r0)
    Xs = np.linspace(0.95 * st.X, 0.02 * st.X, 20)
    for p in np.linspace(0.0, 1.0, 8):  # warm the cache along the untwisted branch
        sc.v(float(Xs[0]), float(p))
    bracket = (0.0, np.pi)
    _, phi_f = sc.fold(Xs, sc.branch(Xs, bracket), bracket)
    assert abs(res.folds[0]["phi0"] - phi_f) < 1e-6
    # the held branch's release threshold against the closed form (rigidly twisted cells)
    held0 = sc.state(0.0, 0.0)
    phi_rel = theory.twist_release_angle(model.K, model.P, float(held0.r[1, 0]), float(held0.r[1, 1]))
    rel = [r for r in res.releases if r["segment"] == "held"]
    assert len(rel) == 1 and abs(rel[0]["phi0"] - phi_rel) < 1e-8
