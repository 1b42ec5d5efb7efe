"""relax: CVODE runs in C between events, and stops exactly where a step-by-step loop would (small N)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from sksundae.cvode import CVODE

from ringchain_ida.experiments.dynamics import leading_mode, prepare
from ringchain_ida.model import geometry, make_model, ring_chain
from ringchain_ida.model.problem import Problem
from ringchain_ida.solvers.contacts import Switch
from ringchain_ida.solvers.errors import SolverError
from ringchain_ida.solvers.relax import PREFILTER, cvode_setup, relax
from ringchain_ida.solvers.steady import SteadySolver

N = 64
MODEL = ring_chain(N=N, K=64.0, P=0.01)  # exact fold at N = 64: F = 0.114459
TOL = 1e-7


def reference_steps(problem: Problem, y0: np.ndarray, t_max: float, count: int) -> tuple[np.ndarray, np.ndarray]:
    """``count`` CVODE steps one at a time with relax's settings and no root functions: (t, y) per step."""
    rhsfn, opts = cvode_setup(problem, rtol=1e-8, atol=None, linsolver="auto", max_steps=200_000)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        solver = CVODE(rhsfn, **opts)
    solver.init_step(0.0, y0)
    ts, ys = [], []
    for _ in range(count):
        out = solver.step(t_max, method="onestep")
        assert out.status == 0
        ts.append(float(out.t))
        ys.append(np.array(out.y, float))
    return np.array(ts), np.array(ys)


def first_steady(problem: Problem, y0: np.ndarray, ts: np.ndarray, ys: np.ndarray) -> tuple[int, np.ndarray]:
    """Index of the first step whose mean velocity passes the prefilter and whose residual is <= TOL,
    and which steps pass the prefilter."""
    t_prev, y_prev = np.concatenate([[0.0], ts[:-1]]), np.concatenate([y0[None], ys[:-1]])
    slow = np.abs(ys - y_prev).max(axis=1) <= PREFILTER * TOL * problem.model.force_scale * (ts - t_prev)
    ok = slow & (np.array([problem.residual(y) for y in ys]) <= TOL)
    assert ok.any()
    return int(np.argmax(ok)), slow


@pytest.fixture(scope="module")
def below():
    """The open state at F = 0.10, relaxed at F = 0.105: a steady state without events."""
    st = SteadySolver().solve(MODEL.with_(F=0.10), geometry.circle(N, MODEL.circle_radius))
    problem = Problem(MODEL.with_(F=0.105))
    return problem, problem.free(st.r)


def test_stops_on_the_first_steady_step_end_and_observes_every_step(below) -> None:
    problem, y0 = below
    seen: list[tuple[float, np.ndarray]] = []
    rr = relax(problem, y0, tol=TOL, t_max=1e9, observer=lambda t, y: seen.append((t, y.copy())))
    assert rr.status == "steady" and rr.residual == problem.residual(rr.y) <= TOL
    ts, ys = reference_steps(problem, y0, 1e9, rr.stats["steps"] + 5)
    k, slow = first_steady(problem, y0, ts, ys)
    assert rr.stats["steps"] == k + 1 > 10
    assert rr.t == ts[k] and np.array_equal(rr.y, ys[k])  # the step's end itself, not an interpolant
    assert len(seen) == k + 1  # every internal step, once, in order
    assert np.array_equal([t for t, _ in seen], ts[: k + 1])
    assert all(np.array_equal(y, ys[i]) for i, (_, y) in enumerate(seen))
    # behind the prefilter, and the lower bound (|dy/dt| of the unknown that moved most) spares most of the rest
    assert 1 <= rr.stats["residual_checks"] < slow[: k + 1].sum() // 2
    plain = relax(problem, y0, tol=TOL, t_max=1e9, events=False)
    assert plain.t == rr.t and np.array_equal(plain.y, rr.y)


def test_t_max_ends_on_the_first_step_past_it(below) -> None:
    problem, y0 = below
    ts, _ = reference_steps(problem, y0, 1e9, 40)
    t_max = 0.5 * (ts[20] + ts[21])
    ts, ys = reference_steps(problem, y0, t_max, 60)  # CVODE's first step depends on tout = t_max
    k = int(np.argmax(ts >= t_max))
    rr = relax(problem, y0, tol=TOL, t_max=t_max)
    assert rr.status == "t_max" and rr.stats["steps"] == k + 1 > 10
    assert rr.t == ts[k] and np.array_equal(rr.y, ys[k])


def test_max_steps_is_an_error(below) -> None:
    problem, y0 = below
    with pytest.raises(SolverError, match="no steady state after 7 steps"):
        relax(problem, y0, tol=TOL, max_steps=7)


def test_contact_stops_at_the_located_crossing_before_any_later_step() -> None:
    st = SteadySolver().solve(MODEL.with_(F=0.110), geometry.circle(N, MODEL.circle_radius))
    problem = Problem(MODEL.with_(F=0.118))  # past the fold: the neck closes
    y0 = problem.free(st.r)
    seen: list[float] = []
    rr = relax(problem, y0, tol=TOL, observer=lambda t, y: seen.append(t))
    assert isinstance(rr.status, Switch) and str(rr.status) == "contact"
    k = rr.stats["steps"] - 1  # the steps before, then the located crossing
    ts, ys = reference_steps(problem, y0, 1e8, k + 1)
    assert seen[:-1] == list(ts[:k]) and seen[-1] == rr.t  # no frame beyond the crossing
    assert ts[k - 1] < rr.t < ts[k]
    assert abs(problem.model.contact_gap(problem.full(rr.y))) <= 1e-9 * problem.model.length_scale
    assert all(problem.model.contact_gap(problem.full(y)) > 0 for y in ys[:k])


def test_a_pass_is_one_more_step_and_the_integration_goes_on() -> None:
    """The planar pair's x-gap closes far apart in y (full space): a pass, observed, and CVODE's steps go on."""
    m = make_model("planar", N=248, K=64.0, P=0.01, K_prime=64.0)
    st = prepare(m, "F", 0.3, SteadySolver(), "quarter", step=0.1)
    v, _, _ = leading_mode(m.with_(F=0.3), st.r, st.problem.constraints)
    problem = Problem(m.with_(F=0.3), st.problem.constraints.with_(symmetry="none"))
    y0 = problem.free(st.r + 1e-3 * m.length_scale * v)
    seen: list[float] = []
    rr = relax(problem, y0, tol=1e-6, t_max=1e9, observer=lambda t, y: seen.append(t))
    assert rr.status == "steady" and rr.stats["steps"] == len(seen)
    ts, ys = reference_steps(problem, y0, 1e9, len(seen))
    on = np.isin(seen, ts)
    assert (~on).sum() >= 1  # the located pass(es): states between two steps
    steps = np.array(seen)[on]
    assert np.array_equal(steps, ts[: steps.size]) and rr.t == steps[-1]
    assert np.array_equal(rr.y, ys[steps.size - 1])
