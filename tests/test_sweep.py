"""Quasi-static sweeps: Newton acceleration follows the branch the dynamics follow."""

from __future__ import annotations

import numpy as np

from ringchain_ida import SteadySolver, ring_chain
from ringchain_ida.experiments.states import start_state
from ringchain_ida.experiments.sweep import critical_from_legs, grid, run_leg
from ringchain_ida.model import RingChain


def _sweeps(model: RingChain, up: np.ndarray, down: np.ndarray, accelerate: bool):
    sol = SteadySolver()
    r0, c = start_state(model, sol, "quarter")
    st = sol.solve(model.with_(F=0.0), r0, c)
    a = run_leg(model, "F", up, st, sol, accelerate=accelerate)
    b = run_leg(model, "F", down, a.last, sol, accelerate=accelerate)
    return a, b


def test_accelerated_sweep_equals_pure_relaxation_at_every_step() -> None:
    """Through the fold, the contact, the hold and the release: same states, same jumps.

    N = 200 keeps it fast; F_c ~ N P / (2 pi) = 0.32 sets the sweep range. Tolerance 1e-6 in X:
    relaxation stops at 1e-7 x force scale before the polish, both end at 1e-10.
    """
    m = ring_chain(N=200, K=64, P=0.01)
    up, down = grid(0.0, 0.40, 0.01), grid(0.40, 0.25, -0.01)
    fa, fb = _sweeps(m, up, down, True)
    sa, sb = _sweeps(m, up, down, False)
    xa = np.array([p.X for p in fa.points + fb.points])
    xs = np.array([p.X for p in sa.points + sb.points])
    assert np.abs(xa - xs).max() < 1e-6
    assert [p.held for p in fa.points + fb.points] == [p.held for p in sa.points + sb.points]
    assert sum(p.method == "newton" for p in fa.points + fb.points) > 0.8 * xa.size
    assert all(p.method == "relax" for p in sa.points + sb.points)
    crit, crit_relax = critical_from_legs(fa, fb, "F"), critical_from_legs(sa, sb, "F")
    for k in ("upper_critical_F", "lower_critical_F"):
        assert crit[k] == crit_relax[k]
    assert abs(crit["r_before_split"] - crit_relax["r_before_split"]) < 1e-6
    # a real hysteresis loop was crossed: contact on the way up, release on the way down
    assert crit["upper_critical_F"] > crit["lower_critical_F"]
