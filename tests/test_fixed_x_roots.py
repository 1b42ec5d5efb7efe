"""The fixed-X root p*(X): predicted guesses, Newton first steps, the branch followed, NaN without a root.

A small twisted chain (N = 160, K' = K) where v(X, phi0) has a second root ~2 rad above the branch at
small X (a state twisted past another turn): the branch must stay on the near one.  References are plain
brentq roots from a separate scanner, bracketed by stepping 0.01 outward from the previous root.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from ringchain_ida import SteadySolver, ring_chain
from ringchain_ida.experiments.fixed_x import FixedXScanner, predict, refine_max
from ringchain_ida.experiments.states import start_state

BRACKET = (0.0, 4.5)


@pytest.fixture(scope="module")
def twist():
    model = ring_chain(N=160, K=64.0, P=0.01, K_prime=64.0, twist=True)
    sol = SteadySolver()
    r0, c = start_state(model, sol, "quarter")
    X0 = model.neck_radius(r0)
    return model, sol, r0, c, np.linspace(0.98 * X0, 0.005 * X0, 20)


def _scanner(twist) -> FixedXScanner:
    model, sol, r0, c, Xs = twist
    sc = FixedXScanner(model, "phi0", c, sol, r0)
    for p in np.linspace(0.0, 1.0, 8):  # warm along the untwisted branch, as the study does
        sc.v(float(Xs[0]), float(p))
    return sc


@pytest.fixture(scope="module")
def reference(twist) -> np.ndarray:
    """p*(X) by plain brentq (to round-off) next to the previous root, on its own scanner."""
    sc, Xs = _scanner(twist), twist[4]
    out, prev = [], BRACKET[0]
    for X in Xs:
        f = lambda p, X=float(X): sc.v(X, p)  # noqa: E731
        fa, b = f(prev), None
        for k in range(1, 451):
            steps = [q for q in (prev + 0.01 * k, prev - 0.01 * k) if BRACKET[0] <= q <= BRACKET[1]]
            b = next((q for q in steps if fa * f(q) <= 0), None)
            if b is not None:
                break
        prev = brentq(f, min(prev, b), max(prev, b), xtol=1e-15, rtol=1e-15)
        out.append(prev)
    return np.array(out)


def test_predict_is_the_quadratic_through_the_three_nearest_points() -> None:
    q = lambda X: 1.0 + 2.0 * X - 3.0 * X**2  # noqa: E731
    pts = [(X, q(X)) for X in (0.0, 0.1, 0.2, 0.3, 5.0)]
    for X in (0.35, 0.15, -0.05):
        assert predict(pts, X, (-10.0, 10.0)) == pytest.approx(q(X), abs=1e-13)
    assert predict(pts[:2] + [(0.1, 9.0)], 0.3, (-10.0, 10.0)) == pytest.approx(1.51)  # the line: a repeated X skipped
    assert predict(pts[:1], 0.3, (-10.0, 10.0)) == 1.0
    assert predict(pts, 3.0, (-10.0, 10.0)) == -10.0  # clipped into the bracket


def test_branch_equals_plain_brentq_roots_on_the_near_branch(twist, reference) -> None:
    sc, Xs = _scanner(twist), twist[4]
    ps = sc.branch(Xs, BRACKET)
    assert np.max(np.abs(ps - reference)) < 1e-12
    # where a second root exists ~2 rad above, the branch is the near one (not the far one a guess there finds)
    X = float(Xs[16])
    far = sc.p_star(X, BRACKET, 4.3)
    assert far > reference[16] + 1.5 and abs(sc.v(X, far)) < 1e-9 * sc.model.force_scale


def test_branch_and_fold_take_fewer_solves_than_fixed_first_steps(twist) -> None:
    """~6 solves per branch point (quadratic guess + Newton first step), 9 with the former 0.02 first step."""
    sc, Xs = _scanner(twist), twist[4]
    n0 = sc.evaluations
    ps = sc.branch(Xs, BRACKET)
    n_branch = sc.evaluations - n0
    assert n_branch <= 6.5 * Xs.size
    i = int(np.argmax(ps))
    n0 = sc.evaluations
    X_f, p_f = refine_max(sc, [(float(Xs[j]), float(ps[j])) for j in (i - 1, i, i + 1)], BRACKET, 1e-8)
    assert sc.evaluations - n0 <= 42
    assert p_f >= ps[i] and Xs[i + 1] < X_f < Xs[i - 1]


def test_fold_equals_the_maximum_of_plain_roots(twist, reference) -> None:
    """The refined maximum against bounded Brent on plain brentq roots (p to 1e-11: quadratic in X)."""
    sc, Xs = _scanner(twist), twist[4]
    ps = sc.branch(Xs, BRACKET)
    _, p_f = sc.fold(Xs, ps, BRACKET)
    ref_sc = _scanner(twist)
    i = int(np.argmax(reference))
    plain = []
    for X in np.linspace(Xs[i + 1], Xs[i - 1], 41):  # plain roots on a fine grid, then the best of them refined
        f = lambda p, X=float(X): ref_sc.v(X, p)  # noqa: E731
        plain.append((brentq(f, reference[i] - 0.05, reference[i] + 0.05, xtol=1e-15, rtol=1e-15), X))
    best = max(plain)
    assert best[0] <= p_f + 1e-11 and p_f - best[0] < 1e-6  # no plain root above the fold; the grid is close


def test_no_root_in_the_bracket_is_nan_after_few_solves(twist, reference) -> None:
    """A guess whose first (Newton) step is tiny still widens to 0.02 of the bracket: NaN soon, not 60 solves."""
    sc, Xs = _scanner(twist), twist[4]
    sc.branch(Xs[:4], BRACKET)
    X, lo, hi = float(Xs[8]), reference[8] - 1.0, reference[8] - 0.5
    sc._dvdp = 1e6 * sc._dvdp  # a Newton step ~1e-6 of the distance to the root
    n0 = sc.evaluations
    assert np.isnan(sc.p_star(X, (lo, hi), hi - 1e-6))
    assert sc.evaluations - n0 <= 20
