"""The fixed-X condition (Figs. 3, 6b): v(X) curves, stationary branches, exact fold and release.

With x_1 = -x_{N/2+1} = X and y = z = 0 on the forced pair, everything else relaxes
and v = dx_1/dt is the full force on i = 1 (Eq. 4).  A state with v = 0 is a
stationary state of the free problem, stable or unstable: so the stationary
branches are p*(X), the parameter value at which v(X, p) = 0, traced in X.

* The fold (upper critical value) is the maximum of p*(X), located by bounded
  Brent minimisation to ``xtol`` in X (the parameter converges quadratically).
  It is accepted only when it is bracketed (``bracket_fold``): a maximum strictly
  inside the scanned X range whose neighbours on both sides are converged branch
  points (the scan extends towards X0 or X = 0, or refines next to unconverged
  points, until it is), and confirmed by a second method (``confirm_fold``): the
  pseudo-arclength continuation of the free problem from the bracketing branch point
  on the stable side through the fold must find the same fold value to ``FOLD_RTOL``.
  A disagreement is an error (``FoldDisagreement``), never a footnote.
* The release threshold (lower critical value) is p with v(0, p) = 0: the held
  state is the fixed-X state at X = 0, and it is released when v turns outward.
* Where the forces are affine in p and dG/dp (``Model.dG_dp``) is non-zero only on
  coordinates the fixed-X condition pins (F of the single chain: it acts on the pinned
  pair only), the fixed-X states do not depend on p, so v(X, p) = v(X, 0) + p dv/dp
  exactly, dv/dp read from dG/dp at the pair coordinate, and p*(X) = -v(X, 0) / (dv/dp)
  (``shortcut``).  Otherwise (phi0; F of the bilayer, whose F acts on the outer pair
  while the inner pair is pinned) p*(X) is a root in p per X: bracketed next to its prediction from
  the nearest branch points (``predict``), the first step the Newton step there, then Brent.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from ..model.base import Model
from ..model.problem import Constraints, Problem
from ..solvers.errors import SolverError
from ..solvers.palc import Event, pseudo_arclength
from ..solvers.stability import Label, label
from ..solvers.steady import SteadySolver, SteadyState
from .continuation import ModelFamily

FOLD_RTOL = 1e-6
"""Largest relative difference |p_continuation - p_fixed_X| / max(|p|, parameter scale) accepted."""

STATIONARY_TOL = 1e-6
"""Largest residual (x force scale) of the free (or held, at X = 0) problem at a fixed-X state taken as
stationary: the fixed-X condition pins whole sites, and only where the model's symmetry makes the
other pinned coordinates force-free is v(X, p) = 0 a steady state of the model."""


CACHE = 256
"""States kept for warm starts and repeated (X, p): the branch stays while release and contact slope are solved."""


class FoldDisagreement(RuntimeError):
    """The fixed-X fold and the continuation's fold differ by more than ``FOLD_RTOL`` (an error)."""


NEWTON_MARGIN = 0.1
"""The first step of a root's bracket search beyond the Newton step from its guess (a fraction of it)."""


def predict(pts: list[tuple[float, float]], X: float, bracket: tuple[float, float]) -> float:
    """p*(X) predicted from the known branch points ``pts`` (X, p*) nearest to X, clipped into ``bracket``.

    The quadratic through the three nearest points of distinct X, the line through two, or the one point.
    """
    near: list[tuple[float, float]] = []
    for q in sorted(pts, key=lambda q: abs(q[0] - X)):
        if all(q[0] != n[0] for n in near):
            near.append(q)
        if len(near) == 3:
            break
    (X1, p1), g = near[0], near[0][1]
    if len(near) > 1:
        X2, p2 = near[1]
        d12 = (p2 - p1) / (X2 - X1)
        g = p1 + d12 * (X - X1)
        if len(near) > 2:
            X3, p3 = near[2]
            g += (X - X1) * (X - X2) * ((p3 - p1) / (X3 - X1) - d12) / (X3 - X2)
    return min(max(g, bracket[0]), bracket[1])


@dataclass
class FixedXScanner:
    """Fixed-X steady states with warm starts from the nearest state solved so far."""

    model: Model
    parameter: str
    base: Constraints
    solver: SteadySolver
    seed: np.ndarray
    _cache: list[SteadyState] = field(default_factory=list)  # oldest first, at most ``CACHE`` states
    _keys: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))  # (X, p) of each cached state
    evaluations: int = 0
    _last_label: Label | None = None
    _slope: float | None = None  # dv/dp when ``shortcut``
    _dvdp: float | None = None  # dv/dp at the last root found (its secant), for the next first step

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
        """The cached state nearest to (X, p) in |dX| + |dp| (the oldest of equals), else the seed."""
        if not self._cache:
            return self.seed
        k = self._keys
        return self._cache[int(np.argmin(np.abs(k[:, 0] - X) + np.abs(k[:, 1] - p)))].r

    def state(self, X: float, p: float) -> SteadyState:
        """The fixed-X steady state at neck radius X and parameter value p."""
        if self.shortcut:
            p = 0.0  # p acts on the pinned coordinates only: the state does not depend on it
        hit = np.flatnonzero((self._keys[:, 0] == X) & (self._keys[:, 1] == p))
        if hit.size:  # solved already (e.g. a root, then labelled)
            return self._cache[int(hit[-1])]
        m = self.model.with_(**{self.parameter: p})
        c = self.base.with_(fixed_X=float(X), hold=False)
        guess = self._guess(X, p)
        self.evaluations += 1
        try:
            st = self.solver.polish_only(m, guess, c)
        except SolverError:
            st = self.solver.solve(m, guess, c)
        self._cache.append(st)
        self._keys = np.vstack((self._keys, (X, p)))
        if len(self._cache) > CACHE:
            self._cache.pop(0)
            self._keys = self._keys[1:]
        return st

    def v(self, X: float, p: float) -> float:
        """v = dx_1/dt at (X, p) (Eq. 4, including -F for the constriction)."""
        st = self.state(X, p)
        return st.pair_force + (p * self._slope if self.shortcut else 0.0)

    def p_star(self, X: float, bracket: tuple[float, float], guess: float | None = None) -> float:
        """The parameter value at which X is stationary (v(X, p) = 0), NaN if none in ``bracket``.

        With a ``guess`` (predicted from the neighbouring branch points, or the nearest one) the
        root is bracketed locally, stepping outward from the guess, doubling, so the branch is
        followed continuously even where v(X, p) has further roots far away in p (states twisted
        past another turn).  The first step is the Newton step from the guess with dv/dp of the
        last root found, plus ``NEWTON_MARGIN`` of it, on its side first (0.02 of the bracket,
        the upper side first, before any root): Brent then starts from a bracket just wider
        than the guess's error.
        """
        if self.shortcut:
            return -self.v(X, 0.0) / self._slope
        lo, hi = bracket
        seen: list[tuple[float, float]] = []

        def f(p: float) -> float:
            v = self.v(X, p)
            seen.append((p, v))
            return v

        if guess is not None and lo <= guess <= hi:
            a, fa = guess, f(guess)
            wide = 0.02 * (hi - lo)
            h, side = wide, 1.0
            if self._dvdp is not None and fa != 0:  # the Newton step from the guess, overshot by the margin
                newton = -fa / self._dvdp
                h, side = max((1.0 + NEWTON_MARGIN) * abs(newton), 1e-9 * (hi - lo)), float(np.sign(newton))
            while True:
                for b in (min(max(a + s * h, lo), hi) for s in (side, -side)):
                    if fa * f(b) <= 0:
                        return self._root(f, min(a, b), max(a, b), seen)
                if a + h >= hi and a - h <= lo:
                    return float("nan")  # both ends reached: no sign change in the bracket
                h = max(2.0 * h, wide)
        flo, fhi = f(lo), f(hi)
        if flo * fhi > 0:
            return float("nan")
        return self._root(f, lo, hi, seen)

    def _root(self, f, a: float, b: float, seen: list[tuple[float, float]]) -> float:
        """Brent's root in the bracket [a, b]; keeps dv/dp there (a secant) for the next first step."""
        r = float(brentq(f, a, b, xtol=1e-12, rtol=1e-13))
        vr = dict(seen).get(r)
        far = [(p, v) for p, v in seen if abs(p - r) > 1e-9 * max(abs(r), 1.0)]
        if vr is not None and far:
            p, v = min(far, key=lambda q: abs(q[0] - r))
            if v != vr:
                self._dvdp = (v - vr) / (p - r)
        return r

    def branch(self, Xs: np.ndarray, bracket: tuple[float, float], progress=None) -> np.ndarray:
        """p*(X) along Xs, each root sought next to its prediction from the previous ones (continuation in X)."""
        out = np.full(Xs.size, np.nan)
        pts: list[tuple[float, float]] = []  # the converged branch points so far
        items = progress(range(Xs.size), total=Xs.size, desc="branch") if progress else range(Xs.size)
        for k in items:
            X = float(Xs[k])
            # the first point from the untwisted (unforced) state: p* = 0 at its own X
            guess = predict(pts, X, bracket) if pts else bracket[0]
            out[k] = self.p_star(X, bracket, guess)
            if np.isfinite(out[k]):
                pts.append((X, float(out[k])))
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

    def fold(
        self, Xs: np.ndarray, ps: np.ndarray, bracket: tuple[float, float], xtol: float = 1e-8
    ) -> tuple[float, float]:
        """(X_fold, p_fold): the maximum of p*(X), refined from the best scan point.

        The maximum must lie strictly inside the scan with finite (converged) neighbours
        on both sides, else ``ValueError`` (``bracket_fold`` extends the scan until it does).
        """
        ps = np.asarray(ps, float)
        i = int(np.argmax(np.where(np.isfinite(ps), ps, -np.inf)))
        if not (0 < i < ps.size - 1 and np.isfinite(ps[i - 1]) and np.isfinite(ps[i + 1])):
            raise ValueError(f"the maximum of p*(X) at X = {Xs[i]:.6g} is not bracketed by converged branch points")
        return refine_max(self, [(float(Xs[j]), float(ps[j])) for j in (i - 1, i, i + 1)], bracket, xtol)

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

    def free_residual(self, X: float, p: float) -> float:
        """max|dr/dt| / force scale of the fixed-X state (X, p) in the problem without the fixed-X pins.

        The free problem for X > 0, the held one for X = 0.  Near 0 (< ``STATIONARY_TOL``) where
        v(X, p) = 0 makes the state a steady state of the model; large where the pins also hold
        other coordinates of the pinned sites against a force (a mirror symmetry broken).
        """
        st = self.state(X, p)
        m = self.model.with_(**{self.parameter: p})
        pr = Problem(m, self.base.with_(fixed_X=None, hold=X == 0.0))
        return float(np.max(np.abs(pr.rhs(pr.free(st.r))))) / m.force_scale

    def label(self, X: float, p: float) -> dict:
        """Stability of the stationary state (X, p) as a state of the free problem."""
        st = self.state(X, p)
        m = self.model.with_(**{self.parameter: p})
        free = Problem(m, self.base.with_(fixed_X=None, hold=False))
        self._last_label = label(free, st.r, full_space=True, warm=self._last_label)  # warm along the branch
        return self._last_label.as_dict()


@dataclass
class FoldSearch:
    """The branch p*(X) as scanned (X descending, extended or refined) and its bracketed maximum.

    ``fold_X``/``fold_p`` are None with ``reason`` when no maximum is bracketed; ``subcritical``
    is True (a bracketed fold above the release), False (p*(X) is largest at X = 0, the release,
    on a branch without unconverged points: supercritical) or None (undecided, see ``reason``).
    ``neighbours``: the converged branch points (X, p) on either side of the maximum.
    """

    X: np.ndarray
    p: np.ndarray
    fold_X: float | None = None
    fold_p: float | None = None
    subcritical: bool | None = None
    reason: str | None = None
    neighbours: tuple[tuple[float, float], tuple[float, float]] | None = None
    extended: int = 0
    refined: int = 0


def _span(X: list[float]) -> str:
    return f"X in [{min(X):.6g}, {max(X):.6g}]"


def refine_max(
    sc: FixedXScanner, known: list[tuple[float, float]], bracket: tuple[float, float], xtol: float
) -> tuple[float, float]:
    """(X, p*) at the maximum of p*(X) between the outer two of three branch points ``known`` (X, p*).

    Bounded Brent minimisation of -p*(X) to ``xtol`` in X; each root is predicted from the branch
    points nearest to it (``predict``: the three given, then those the minimisation found).
    """
    pts = list(known)

    def neg(X: float) -> float:
        p = sc.p_star(X, bracket, predict(pts, X, bracket))
        if np.isfinite(p):
            pts.append((X, p))
        return -p

    (Xa, _), _, (Xb, _) = known
    res = minimize_scalar(neg, bounds=(min(Xa, Xb), max(Xa, Xb)), method="bounded", options={"xatol": xtol})
    return float(res.x), float(-res.fun)


def bracket_fold(
    sc: FixedXScanner,
    Xs: np.ndarray,
    ps: np.ndarray,
    release: float | None,
    bracket: tuple[float, float],
    X_top: float,
    *,
    rounds: int = 12,
    max_refine: int = 6,
    xtol: float = 1e-8,
) -> FoldSearch:
    """The maximum of p*(X) over the scan and the release point (X = 0, p = ``release``), bracketed.

    Accepted only strictly inside the branch with converged (finite) neighbours on both sides.
    A maximum at the largest scanned X extends the scan towards ``X_top`` (just below X0,
    where p* = 0); one next to an unconverged (NaN) point inserts points between them
    (continued from the maximum, at most ``max_refine`` times); one at the smallest scanned X
    without a release point extends the scan towards X = 0.  Then bounded Brent refines it to
    ``xtol`` in X.
    """
    X, p = [float(x) for x in Xs], [float(v) for v in ps]  # X descending
    out = FoldSearch(np.array(X), np.array(p))
    rel = release if release is not None and np.isfinite(release) else None
    for _ in range(rounds):
        pts_X = X + ([0.0] if rel is not None else [])
        pts_p = p + ([rel] if rel is not None else [])
        fin = np.isfinite(pts_p)
        out.X, out.p = np.array(X), np.array(p)
        if not fin.any():
            out.reason = f"no stationary state found in {_span(X)} ({sc.parameter} in [{bracket[0]:g}, {bracket[1]:g}])"
            return out
        i = int(np.argmax(np.where(fin, pts_p, -np.inf)))
        n = len(pts_X)
        nan_X = [x for x, v in zip(X, p, strict=True) if not np.isfinite(v)]
        if rel is not None and i == n - 1 and X[-1] > 1e-4 * X_top and out.extended < rounds // 2:
            # largest at X = 0 among the points: a fold may still sit between X = 0 and the smallest X
            # (near the cusp it moves to X -> 0): probe towards X = 0 before calling it supercritical
            new = [X[-1] * f for f in (0.5, 0.25, 0.1)]
            guess = rel
            for Xn in new:
                pn = sc.p_star(Xn, bracket, guess)
                X.append(Xn)
                p.append(pn if np.isfinite(pn) and pn >= 0 else float("nan"))
                guess = p[-1] if np.isfinite(p[-1]) else guess
            out.extended += 1
            continue
        if rel is not None and i == n - 1:
            if nan_X:
                out.reason = (
                    f"p*(X) is largest at X = 0 (the release) among the converged points, but the branch "
                    f"has unconverged points at X = {', '.join(f'{x:.6g}' for x in nan_X[:6])}"
                )
                return out
            out.subcritical = False
            out.reason = (
                "p*(X) rises monotonically to the release threshold at X = 0: no fold above the "
                f"release (supercritical) in {_span(X)}"
            )
            return out
        gap = next((j for j in (i - 1, i + 1) if 0 <= j < n and not fin[j]), None)
        if gap is not None:
            if out.refined >= max_refine or abs(pts_X[i] - pts_X[gap]) < 1e-6 * max(X_top, 1e-300):
                out.reason = (
                    f"the largest p*(X) = {pts_p[i]:.10g} at X = {pts_X[i]:.6g} lies next to "
                    f"unconverged branch points (X = {pts_X[gap]:.6g}): not a bracketed maximum"
                )
                return out
            Xm = 0.5 * (pts_X[i] + pts_X[gap])
            pm = sc.p_star(Xm, bracket, pts_p[i])
            k = min(i, gap) + 1
            X.insert(k, Xm)
            p.insert(k, pm if np.isfinite(pm) and pm >= 0 else float("nan"))
            out.refined += 1
            continue
        if i == 0:
            if X[0] >= X_top * (1 - 1e-9):
                out.reason = (
                    f"p*(X) is largest at the largest admissible X = {X[0]:.6g} (just below X0): "
                    f"no maximum bracketed in {_span(X)}"
                )
                return out
            new = [X[0] + (X_top - X[0]) * f for f in (0.25, 0.5, 0.75, 1.0)]
            guess, add = p[0], []
            for Xn in new:  # continued upward from the largest scanned X
                pn = sc.p_star(Xn, bracket, guess)
                add.append(pn if np.isfinite(pn) and pn >= 0 else float("nan"))
                guess = add[-1] if np.isfinite(add[-1]) else guess
            X[:0], p[:0] = new[::-1], add[::-1]
            out.extended += 1
            continue
        if i == n - 1:  # no release point: extend towards X = 0
            if X[-1] <= 1e-4 * X_top:
                out.reason = f"p*(X) is largest at the smallest scanned X = {X[-1]:.6g}: no maximum bracketed"
                return out
            new = [X[-1] * f for f in (0.5, 0.25, 0.1)]
            guess = p[-1]
            for Xn in new:
                pn = sc.p_star(Xn, bracket, guess)
                X.append(Xn)
                p.append(pn if np.isfinite(pn) and pn >= 0 else float("nan"))
                guess = p[-1] if np.isfinite(p[-1]) else guess
            out.extended += 1
            continue
        hi_X, lo_X = pts_X[i - 1], pts_X[i + 1]
        fX, fp = refine_max(sc, [(pts_X[j], pts_p[j]) for j in (i - 1, i, i + 1)], bracket, xtol)
        if not np.isfinite(fp) or fp < pts_p[i] - 1e-12 * max(abs(pts_p[i]), 1.0):
            fX, fp = pts_X[i], pts_p[i]  # Brent's end point no better than the scanned maximum
        out.fold_X, out.fold_p, out.subcritical = fX, fp, True
        out.neighbours = ((hi_X, pts_p[i - 1]), (lo_X, pts_p[i + 1]))
        return out
    out.reason = f"no maximum bracketed after {rounds} extensions/refinements in {_span(X)}"
    return out


def confirm_fold(
    sc: FixedXScanner, found: FoldSearch, p_range: tuple[float, float], *, ftol: float = 1e-10, max_steps: int = 200
) -> dict:
    """The fold by a second method: pseudo-arclength continuation of the free problem through it.

    Starts at the bracketing branch point on the open side (the larger X: a steady state of the
    free problem at p = p*(X)), continues with increasing p, and stops once X has passed the
    branch point on the other side.  Returns {"method", "p", "X", "difference", "tolerance",
    "status"}; "p" is None (and "reason" set) when the continuation found no fold there.
    Raises ``FoldDisagreement`` when it finds one that differs by more than ``FOLD_RTOL``.
    """
    (X_hi, p_hi), (X_lo, _) = found.neighbours
    st = sc.state(X_hi, p_hi)
    model = sc.model.with_(**{sc.parameter: float(p_hi)})
    fam = ModelFamily(model, sc.parameter, sc.base.with_(fixed_X=None, hold=False))
    corr = fam.corrector(ftol=ftol)
    y0 = fam.problem(p_hi).free(st.r)
    past = Event("past_fold", lambda y, p: fam.X(y, p) - X_lo, True, -1)
    scale = model.parameter_scale(sc.parameter)
    tol = FOLD_RTOL * max(abs(found.fold_p), scale)
    out: dict = {"method": "continuation", "p": None, "X": None, "difference": None, "tolerance": tol}
    try:
        br = pseudo_arclength(
            fam.G,
            fam.J,
            fam.Gp,
            y0,
            float(p_hi),
            ds=1e-3,
            ds_min=1e-9,
            ds_max=0.02,
            p_range=p_range,
            max_steps=max_steps,
            direction=+1,
            events=[past],
            observable=fam.X,
            corrector=corr,
            keep_states=False,
        )
    except SolverError as exc:
        out["reason"] = f"the confirming continuation failed: {exc}"
        return out
    out["status"] = br.status
    if not br.folds:
        out["reason"] = (
            f"the continuation from X = {X_hi:.6g} ({sc.parameter} = {p_hi:.10g}) found no fold "
            f"before X = {X_lo:.6g} (status {br.status})"
        )
        return out
    f = br.folds[0]
    out.update(p=f.p, X=f.observable, difference=f.p - found.fold_p)
    if abs(f.p - found.fold_p) > tol:
        raise FoldDisagreement(
            f"fold of {sc.parameter}: fixed-X scan {found.fold_p:.12g} (X = {found.fold_X:.8g}) and continuation "
            f"{f.p:.12g} (X = {f.observable:.8g}) differ by {f.p - found.fold_p:.3g}, more than the tolerance "
            f"{tol:.3g} ({FOLD_RTOL:g} relative)"
        )
    return out
