"""The fixed-X condition (Figs. 3, 6b): v(X) curves, stationary branches, exact fold and release.

With x_1 = -x_{N/2+1} = X and y = z = 0 on the forced pair, everything else relaxes
and v = dx_1/dt is the full force on i = 1 (Eq. 4).  A state with v = 0 is a
stationary state of the free problem, stable or unstable: so the stationary
branches are p*(X), the parameter value at which v(X, p) = 0, traced in X.

* The fold (upper critical value) is the maximum of p*(X), located by bounded
  Brent minimisation to ``xtol`` in X (the parameter converges quadratically).
* The release threshold (lower critical value) is p with v(0, p) = 0: the held
  state is the fixed-X state at X = 0, and it is released when v turns outward.
* Where the forces are affine in p and dG/dp (``Model.dG_dp``) is non-zero only on
  coordinates the fixed-X condition pins (F of the single chain: it acts on the pinned
  pair only), the fixed-X states do not depend on p, so v(X, p) = v(X, 0) + p dv/dp
  exactly, dv/dp read from dG/dp at the pair coordinate, and p*(X) = -v(X, 0) / (dv/dp)
  (``shortcut``).  Otherwise (phi0; F of the bilayer, whose F acts on the outer pair
  while the inner pair is pinned) p*(X) is a root in p per X.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from ..model.base import Model
from ..model.problem import Constraints, Problem
from ..solvers.errors import SolverError
from ..solvers.stability import Label, label
from ..solvers.steady import SteadySolver, SteadyState


@dataclass
class FixedXScanner:
    """Fixed-X steady states with warm starts from the nearest state solved so far."""

    model: Model
    parameter: str
    base: Constraints
    solver: SteadySolver
    seed: np.ndarray
    _cache: list[tuple[float, float, np.ndarray, SteadyState]] = field(default_factory=list)
    evaluations: int = 0
    _last_label: Label | None = None
    _slope: float | None = None  # dv/dp when ``shortcut``

    def __post_init__(self) -> None:
        d = self.model.dG_dp(self.parameter, self.seed)
        if d is None:
            return
        mask, _ = self.model.pins(self.base.with_(fixed_X=self.model.neck_radius(self.seed), hold=False))
        if np.any(d[~mask]):
            return  # p moves unpinned coordinates: the fixed-X states depend on p
        # v is affine in p with the states fixed: dv/dp = the derivative at the pair coordinate
        m0, m1 = self.model.with_(**{self.parameter: 0.0}), self.model.with_(**{self.parameter: 1.0})
        self._slope = m1.pair_force(self.seed) - m0.pair_force(self.seed)

    @property
    def shortcut(self) -> bool:
        """True if the fixed-X states do not depend on the parameter (dG/dp on pinned coordinates only)."""
        return self._slope is not None

    def _guess(self, X: float, p: float) -> np.ndarray:
        if not self._cache:
            return self.seed
        best = min(self._cache, key=lambda e: abs(e[0] - X) + abs(e[1] - p))
        return best[2]

    def state(self, X: float, p: float) -> SteadyState:
        """The fixed-X steady state at neck radius X and parameter value p."""
        if self.shortcut:
            p = 0.0  # p acts on the pinned coordinates only: the state does not depend on it
        for X_, p_, _, st_ in reversed(self._cache):
            if X_ == X and p_ == p:  # solved already (e.g. a root, then labelled)
                return st_
        m = self.model.with_(**{self.parameter: p})
        c = self.base.with_(fixed_X=float(X), hold=False)
        guess = self._guess(X, p)
        self.evaluations += 1
        try:
            st = self.solver.polish_only(m, guess, c)
        except SolverError:
            st = self.solver.solve(m, guess, c)
        self._cache.append((X, p, st.r, st))
        if len(self._cache) > 256:  # keeps the branch while release and contact slope are solved (warm starts)
            self._cache.pop(0)
        return st

    def v(self, X: float, p: float) -> float:
        """v = dx_1/dt at (X, p) (Eq. 4, including -F for the constriction)."""
        st = self.state(X, p)
        return st.pair_force + (p * self._slope if self.shortcut else 0.0)

    def p_star(self, X: float, bracket: tuple[float, float], guess: float | None = None) -> float:
        """The parameter value at which X is stationary (v(X, p) = 0), NaN if none in ``bracket``.

        With a ``guess`` (the neighbouring branch point) the root is bracketed locally,
        stepping outward from the guess, so the branch is followed continuously even where
        v(X, p) has further roots far away in p (states twisted past another turn).
        """
        if self.shortcut:
            return -self.v(X, 0.0) / self._slope
        lo, hi = bracket
        f = lambda p: self.v(X, p)  # noqa: E731
        if guess is not None and lo <= guess <= hi:
            h = 0.02 * (hi - lo)
            a, fa = guess, f(guess)
            for _ in range(12):
                for b in (min(a + h, hi), max(a - h, lo)):
                    fb = f(b)
                    if fa * fb <= 0:
                        return float(brentq(f, min(a, b), max(a, b), xtol=1e-12, rtol=1e-13))
                h *= 2.0
        flo, fhi = f(lo), f(hi)
        if flo * fhi > 0:
            return float("nan")
        return float(brentq(f, lo, hi, xtol=1e-12, rtol=1e-13))

    def branch(self, Xs: np.ndarray, bracket: tuple[float, float], progress=None) -> np.ndarray:
        """p*(X) along Xs, each root sought next to the previous one (continuation in X)."""
        out = np.full(Xs.size, np.nan)
        guess = bracket[0]  # the untwisted (unforced) state: p* = 0 at its own X
        items = progress(range(Xs.size), total=Xs.size, desc="branch") if progress else range(Xs.size)
        for k in items:
            out[k] = self.p_star(float(Xs[k]), bracket, guess)
            if np.isfinite(out[k]):
                guess = out[k]
        return out

    def zeros(self, p: float, Xs: np.ndarray, vs: np.ndarray) -> list[float]:
        """The roots of v(X) at parameter p, bracketed on the scan and refined by Brent."""
        out = []
        for a, b, va, vb in zip(Xs[:-1], Xs[1:], vs[:-1], vs[1:], strict=True):
            if va == 0:
                out.append(float(a))
            elif va * vb < 0:
                out.append(float(brentq(lambda X: self.v(X, p), a, b, xtol=1e-12, rtol=1e-13)))
        return sorted(out)

    def fold(self, Xs: np.ndarray, ps: np.ndarray, bracket: tuple[float, float],
             xtol: float = 1e-8) -> tuple[float, float]:
        """(X_fold, p_fold): the maximum of p*(X), refined from the best scan point."""
        ok = np.isfinite(ps)
        Xs, ps = Xs[ok], ps[ok]
        i = int(np.argmax(ps))
        lo = Xs[max(i - 1, 0)]
        hi = Xs[min(i + 1, Xs.size - 1)]
        res = minimize_scalar(lambda X: -self.p_star(X, bracket, float(ps[i])), bounds=(min(lo, hi), max(lo, hi)),
                              method="bounded", options={"xatol": xtol})
        return float(res.x), float(-res.fun)

    def release(self, bracket: tuple[float, float], guess: float | None = None) -> float:
        """The exact threshold p at which the held state (X = 0) is released: v(0, p) = 0."""
        return self.p_star(0.0, bracket, guess)

    def contact_slope(self, X0: float, bracket: tuple[float, float], guess: float | None = None) -> float:
        """dp*/dX at X = 0 (Richardson from steps 1e-4 X0 and 2e-4 X0).

        Positive: p* rises above the release value as the neck opens, so the open branch
        has a fold above the release threshold (subcritical, hysteresis); negative: it
        reaches X = 0 monotonically (supercritical).  Its zero is where the hysteresis closes.
        """
        p0 = self.release(bracket, guess)
        d = 1e-4 * X0
        s1 = (self.p_star(d, bracket, p0) - p0) / d
        s2 = (self.p_star(2 * d, bracket, p0) - p0) / (2 * d)
        return 2 * s1 - s2

    def label(self, X: float, p: float) -> dict:
        """Stability of the stationary state (X, p) as a state of the free problem."""
        st = self.state(X, p)
        m = self.model.with_(**{self.parameter: p})
        free = Problem(m, self.base.with_(fixed_X=None, hold=False))
        self._last_label = label(free, st.r, full_space=True, warm=self._last_label)  # warm along the branch
        return self._last_label.as_dict()
