"""The model interface: a new model is one class plus one registry line.

The toy model here is a planar ring chain with an extra spring K3 to the next-nearest
neighbours (stencil m, m +/- 1, m +/- 2).  It lives in this file only, registered with
``@register``, and goes through the public API: steady states, a sweep through the contact,
and a continuation with its fold, its Jacobian checked against finite differences.

Its known answer: the circle of radius R is an equilibrium at F = 0 when the pressure P
balances the radial spring pull, P = R (4 K sin^2(pi/N) + 4 K3 sin^2(2 pi/N)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

from ringchain_ida import Constraints, PlanarChain, SolverOptions, SteadySolver, register, steady_state
from ringchain_ida.experiments.continuation import continue_model
from ringchain_ida.experiments.states import start_state
from ringchain_ida.experiments.studies import continuation_study
from ringchain_ida.experiments.sweep import grid, run_leg
from ringchain_ida.model import MODELS
from ringchain_ida.model.dofs import DofMap, full_jacobian
from ringchain_ida.runner import kinds, schema


@register
@dataclass(frozen=True)
class NextNeighbourChain(PlanarChain):
    """The planar chain with a spring K3 between particles m and m + 2 (test-only toy model)."""

    kind: ClassVar[str] = "toy_next_neighbour"
    K3: float = 16.0

    def neighbours(self) -> np.ndarray:
        m = np.arange(self.N)
        return np.stack([m, (m + 1) % self.N, (m - 1) % self.N, (m + 2) % self.N, (m - 2) % self.N])

    def forces(self, r: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        m = np.arange(self.N) if rows is None else np.asarray(rows)
        f = super().forces(r, rows)
        return f + self.K3 * (r[(m + 2) % self.N] - 2.0 * r[m] + r[(m - 2) % self.N])

    def jacobian_blocks(self, r: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        B3 = super().jacobian_blocks(r, rows)
        B = np.zeros((5, *B3.shape[1:]))
        B[:3] = B3
        eye = np.eye(3)
        B[0] -= 2.0 * self.K3 * eye
        B[3] += self.K3 * eye
        B[4] += self.K3 * eye
        return B

    @property
    def circle_radius(self) -> float:
        return self.P / (
            4.0 * self.K * math.sin(math.pi / self.N) ** 2 + 4.0 * self.K3 * math.sin(2.0 * math.pi / self.N) ** 2
        )


N = 64
TOY = NextNeighbourChain(N=N, K=64.0, P=0.01, K3=16.0)


def test_registered_by_one_line():
    assert MODELS["toy_next_neighbour"] is NextNeighbourChain


def test_jacobian_matches_finite_differences():
    rng = np.random.default_rng(3)
    m = TOY.with_(F=0.3, K_prime=20.0)
    r = m.initial_state() * (1 + 0.05 * rng.standard_normal((N, 1)))
    r[:, 2] = 0.0
    J = full_jacobian(m, r).toarray()
    h = 1e-6 * m.circle_radius
    fd = np.empty_like(J)
    for k in range(3 * N):
        d = np.zeros(3 * N)
        d[k] = h
        fd[:, k] = (m.forces(r + d.reshape(N, 3)) - m.forces(r - d.reshape(N, 3))).ravel() / (2 * h)
    # central differences: error ~ h^2 |f'''| ~ 1e-12 relative; the pressure term is the only nonlinear one
    assert np.abs(J - fd).max() <= 1e-7 * np.abs(J).max()


def test_band_stays_narrow_with_the_longer_stencil():
    """Interleaving keeps m and m +/- 2 within 4 positions: a band of 3 (4 + 1) + 2 = 14 in the full space."""
    dm = DofMap.build(TOY, "none")
    ml, mu = dm.bandwidths()
    assert max(ml, mu) <= 14


def test_steady_state_is_the_known_circle():
    st = steady_state(TOY.with_(F=0.0), 0.8 * TOY.initial_state())
    R = np.linalg.norm(st.r[:, :2], axis=1)
    assert st.residual <= 1e-10
    assert np.abs(R / TOY.circle_radius - 1.0).max() < 1e-10


def test_sweep_contact_and_continuation_fold_agree():
    """A sweep in F jumps to the held state between two grid points; the continuation's fold lies there."""
    solver = SteadySolver()
    r0, c = start_state(TOY, solver, "quarter")
    st = solver.solve(TOY, r0, c)
    scale = TOY.force_scale
    Fs = grid(0.0, 4.0 * scale, 0.05 * scale)[1:]
    leg = run_leg(TOY, "F", Fs, st, solver)
    contact = next(j for j in leg.jumps if j["kind"] == "contact")
    cont = continue_model(TOY, "F", st, p_range=(0.0, 4.0 * scale), max_segments=1, labels=False)
    assert cont.folds, "the free branch of the toy chain has a fold"
    fold = max(f["F"] for f in cont.folds)
    assert contact["from"] <= fold <= contact["to"] + 1e-12
    # the open branch at a grid value below the fold: continuation and sweep give the same state
    pt = leg.points[len(leg.points) // 3]
    seg = cont.segments[0]
    k = int(
        np.argmin(
            [abs(p - pt.value) if tp > 0 else np.inf for p, tp in zip(seg.branch.p, seg.branch.tangent_p, strict=True)]
        )
    )
    corr = seg.family.corrector()
    y = corr.solve(seg.branch.states[k], pt.value, np.zeros(seg.family.n), 1.0, polish=2).y
    assert abs(TOY.neck_radius(seg.family.full(y, pt.value)) - pt.X) <= 1e-8 * TOY.circle_radius


def test_every_panel_kind_is_registered_once():
    assert set(kinds.KINDS) == {p.model_fields["kind"].annotation.__args__[0] for p in schema.PANELS}
    for name, k in kinds.KINDS.items():
        assert k.schema.model_fields["kind"].annotation.__args__[0] == name


def test_solver_tol_reaches_the_continuation():
    """solver.tol is the continuation corrector's tolerance: a looser tol takes fewer Newton iterations."""
    m = PlanarChain(N=N, K=64.0, P=0.01)
    iters, res = {}, {}
    for tol in (1e-3, 1e-12):
        solver = SteadySolver(SolverOptions(tol=tol))
        out = continuation_study(m, "F", solver, "quarter", p_max=0.5 * m.force_scale, ds_max=0.3)
        iters[tol], res[tol] = out.stats["continuation_newton_iters"], out.stats["continuation_max_residual"]
        assert res[tol] <= 10 * tol
    assert iters[1e-3] < iters[1e-12], iters


def test_constraints_reject_hold_with_fixed_X():
    with pytest.raises(ValueError, match="exclude"):
        Constraints(hold=True, fixed_X=0.1)
