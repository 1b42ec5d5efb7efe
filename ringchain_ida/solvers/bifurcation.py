"""Bifurcation analysis of equilibria G(y, p) = 0 (J = dG/dy banded): singular points, branch switching,
codimension-one curves.  Model-agnostic: callables G, J (scipy sparse, fixed banded pattern), G_p.

* ``locate_singular``: along a computed branch, where a second matrix M(y, p) is singular
  (M = J: folds; a symmetry sector's block of the Jacobian: symmetry-breaking branch points).
  Brackets come from sign changes of the bordered test function g(M) (``testfunctions``) and of
  sign(det M); each is located by KINSOL on the minimally augmented system

      G(y, p) = 0,   g(M(y, p)) = 0         (n + 1 unknowns),

  whose Jacobian [[J, G_p], [g_y^T, g_p]] (g_z = -w^T M_z v) is bordered banded: SPGMR, right
  preconditioned by the exact block elimination with one SUNDIALS band LU of J.
* ``switch_branch``: at a symmetry-breaking pitchfork (y*, p*) with critical mode v (in the larger
  space), the bifurcating branch: points on the hyperplanes v.(y - y*) = s (pseudo-arclength
  corrector with the tangent (v, 0)) at s = +/-a, +/-2a give p - p* = c1 s + c2 s^2 + c3 s^3 + c4 s^4
  (c1 = c3 = 0 for a pitchfork), the branch is then continued with ``pseudo_arclength`` both ways.
  a2 = c2; the label compares the side sign(a2) with the side where the critical eigenvalue of the
  symmetric branch is positive: supercritical when the new branch coexists with the unstable one.
  Optionally the Lyapunov-Schmidt estimate a2 = -w.(D^3G[v,v,v]/6 + D^2G[v,h2]) / w.(dJ/dp)_sym v,
  J h2 = -D^2G[v,v]/2.
* ``continue_singular_curve``: the curve {G(y, p1, p2) = 0, g(M(y, p1, p2)) = 0} in (p1, p2) by
  pseudo-arclength in (y, p1, p2) (fold curves with M = J, branch-point curves with a sector block),
  events located on the arclength (Brent, a corrector solve per trial), the cusp (the fold's
  quadratic coefficient w.D^2G[v,v] changing sign) optionally.

The arclength metric is that of ``BorderedCorrector``: |dz|^2 = sum (dy_k / y_scale_k)^2 / n + sum (dp_j / p_scale_j)^2.
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.optimize import brentq
from sundials4py import kinsol

from .bordered import BandLU, BorderedCorrector, KrylovNewton, finite_difference_Gp, new_context
from .errors import SolverError
from .palc import pseudo_arclength
from .stability import det_sign
from .testfunctions import (
    DENSE_MAX,
    Bordered,
    BorderedValue,
    SingularityTest,
    _csc,
    param_derivative,
    quadratic_coefficient,
)

STAGE = "extended system (KINSOL)"


class Status(enum.Enum):
    """How a continuation ended (cf. diffrax's RESULTS)."""

    SUCCESS = "reached the boundary of the parameter box"
    EVENT = "a terminal event ended the curve"
    MAX_STEPS = "max_steps reached"
    CORRECTOR_FAILED = "the corrector failed with the step at ds_min"

    @property
    def message(self) -> str:
        return self.value


# --- KINSOL on a bordered banded system -------------------------------------------------------


class ExtendedNewton(KrylovNewton):
    """KINSOL Newton on F(u) = 0, u = (y, q) in R^{n+k}, with the Jacobian [[J, B], [C^T, D]] (J banded).

    ``solve(u0, residual, linearize)``: residual(u) -> (n+k,); linearize(u) -> ``Bordered`` at u.  SPGMR
    (right preconditioned) with the exact product in jtimes and the exact block elimination (one band
    LU of J) as the preconditioner, a setup per Newton step (``bordered.KrylovNewton``).  Converged when
    max|F * f_weight| <= ftol.
    """

    counted = {"residual": "F"}

    def __init__(
        self,
        n: int,
        k: int,
        *,
        u_weight: np.ndarray,
        f_weight: np.ndarray,
        ftol: float = 1e-10,
        max_iters: int = 12,
        maxl: int = 10,
        eta: float = 1e-8,
        dense_max: int = DENSE_MAX,
    ) -> None:
        self.counts = {"F": 0, "setups": 0, "solves": 0, "newton_iters": 0, "lin_iters": 0, "fallback_lu": 0}
        self.dense_max = int(dense_max)
        self.f_weight = np.asarray(f_weight, float).copy()
        opts = dict(ftol=ftol, max_iters=max_iters, maxl=maxl, eta=eta, stage=STAGE)
        super().__init__(n, k, u_weight=u_weight, f_weight=self.f_weight, **opts)
        self._residual_fn: Callable | None = None
        self._linearize: Callable | None = None

    def _residual(self, u: np.ndarray, f: np.ndarray) -> bool:
        r = np.asarray(self._residual_fn(u.copy()), float)
        if not np.all(np.isfinite(r)):
            return False
        f[:] = r
        return True

    def _precondition(self, v: np.ndarray) -> None:
        n = self.n
        x_y, x_q = self._sys.solve(v[:n].copy(), v[n:].copy(), refine=1, check=False)
        v[:n] = x_y
        v[n:] = x_q

    def _product(self, v: np.ndarray, out: np.ndarray) -> None:
        a, b = self._sys.matvec(v[: self.n], v[self.n :])
        out[: self.n] = a
        out[self.n :] = b

    def _setup(self, u: np.ndarray) -> None:
        self._sys = self._linearize(u)
        self._sys_u = u
        self.counts["setups"] += 1
        if self._sys.mode == "splu":
            self.counts["fallback_lu"] += 1

    def linear_system(self, u: np.ndarray) -> Bordered:
        """The factored Jacobian at u."""
        self._setup(np.asarray(u, float).copy())
        return self._sys

    def scaled(self, f: np.ndarray) -> float:
        return float(np.max(np.abs(f * self.f_weight)))

    def solve(
        self, u0: np.ndarray, residual: Callable, linearize: Callable, polish: int = 0
    ) -> tuple[np.ndarray, dict]:
        """Newton from u0; ``polish`` extra exact Newton steps (kept while they lower the residual).

        The info's "system" is the last polishing step's factored Jacobian (None without polishing): at the
        solution, or one polishing step (a residual's worth) from it."""
        self._residual_fn, self._linearize = residual, linearize
        u, flag, iters, lin = self._kinsol(np.asarray(u0, float))
        f = np.asarray(residual(u), float)
        res = self.scaled(f)
        if not np.isfinite(res) or res > 10.0 * self.ftol:
            raise SolverError(
                STAGE, flag, f"{kinsol.KINGetReturnFlagName(flag)}: residual {res:.2e} (asked {self.ftol:.0e})"
            )
        sysm = None
        for _ in range(polish):
            sysm = self.linear_system(u)
            d_y, d_q = sysm.solve(f[: self.n], f[self.n :], refine=2)
            u2 = u - np.concatenate([d_y, d_q])
            f2 = np.asarray(residual(u2), float)
            res2 = self.scaled(f2)
            if not res2 < res:
                break
            u, f, res = u2, f2, res2
        return u, {"iters": iters, "lin_iters": lin, "residual": res, "flag": flag, "system": sysm}


def _Gp_columns(
    G: Callable, Gp: Callable | None, n_params: int, p_scale: np.ndarray, p_min: np.ndarray, step: float = 1e-6
) -> Callable:
    """(y, params) -> dG/dp as (n, n_params): the user's Gp, or differences (one-sided at p_min)."""
    if Gp is not None:
        return lambda y, ps: np.asarray(Gp(y, *ps), float).reshape(y.size, n_params)

    def fd(y: np.ndarray, ps: tuple) -> np.ndarray:
        cols = []
        for j in range(n_params):
            h = step * max(abs(ps[j]), p_scale[j])
            cols.append(param_derivative(lambda q: np.asarray(G(y, *q), float), ps, j, h, p_min[j]))
        return np.column_stack(cols)

    return fd


def _make_test(
    M: Callable | None,
    J: Callable,
    n: int,
    grad: Any,
    dependence: Any,
    grad_p: Any,
    y_scale: Any,
    p_scale: Any,
    p_min: Any,
    dense_max: int,
) -> SingularityTest:
    opts = dict(grad_p=grad_p, y_scale=y_scale, p_scale=p_scale, p_min=p_min, dense_max=dense_max)
    if M is None:
        return SingularityTest(J, grad="jacobian", **opts)
    if grad is None:
        if dependence is not None:
            grad = "dependence"
        elif n <= DENSE_MAX:
            grad = "full"
        else:
            raise ValueError("a general M needs grad= (a callable) or dependence= (a bandwidth or pattern)")
    return SingularityTest(M, grad=grad, dependence=dependence, **opts)


class _Augmented:
    """The minimally augmented system in u = (y, params) with k_extra more rows (arclength rows).

    F(u) = (G(y, ps), g(y, ps), rows...), Jacobian [[J, G_p], [[g_y, R_y]]^T, [[g_p], [R_p]]] (R the linear rows).
    """

    def __init__(
        self,
        G: Callable,
        J: Callable,
        Gp: Callable,
        test: SingularityTest,
        n: int,
        n_params: int,
        *,
        y_scale: np.ndarray,
        p_scale: np.ndarray,
        f_scale: float,
        g_scale: float,
        ftol: float,
        max_iters: int,
        dense_max: int,
        extra_rows: int,
    ) -> None:
        self.G, self.J, self.Gp, self.test = G, J, Gp, test
        self.n, self.np_ = n, n_params
        k = 1 + extra_rows
        u_w = np.concatenate([1.0 / y_scale, 1.0 / p_scale])
        f_w = np.concatenate([np.full(n, 1.0 / f_scale), [1.0 / g_scale], np.ones(extra_rows)])
        self.newton = ExtendedNewton(
            n, k, u_weight=u_w, f_weight=f_w, ftol=ftol, max_iters=max_iters, dense_max=dense_max
        )
        self.rows_y = np.zeros((n, extra_rows))  # linear rows R u = r0 (the arclength constraints)
        self.rows_p = np.zeros((extra_rows, n_params))
        self.rows_0 = np.zeros(extra_rows)
        self._tv: tuple[bytes, BorderedValue] | None = None
        self._lin: tuple[bytes, tuple] | None = None  # (u, borders' version) -> (J, G_p, g_y, g_p) there
        self.dense_max = dense_max

    def split(self, u: np.ndarray) -> tuple[np.ndarray, tuple]:
        return u[: self.n], tuple(float(x) for x in u[self.n :])

    def value(self, y: np.ndarray, ps: tuple) -> BorderedValue:
        key = y.tobytes() + np.asarray(ps).tobytes() + bytes(str(self.test.version), "ascii")
        if self._tv is None or self._tv[0] != key:
            self._tv = (key, self.test.value(y, ps))
        return self._tv[1]

    def residual(self, u: np.ndarray) -> np.ndarray:
        y, ps = self.split(u)
        g = np.asarray(self.G(y, *ps), float)
        tv = self.value(y, ps)
        rows = self.rows_y.T @ y + self.rows_p @ np.asarray(ps) - self.rows_0
        return np.concatenate([g, [tv.g], rows])

    def linearize(self, u: np.ndarray) -> Bordered:
        """The Jacobian at u; J, G_p and g's gradient are reused from the last call at the same u (and
        borders), e.g. a tangent at the point where a rejected polishing step linearised: only the
        linear rows differ."""
        y, ps = self.split(u)
        key = np.asarray(u, float).tobytes() + bytes(str(self.test.version), "ascii")
        if self._lin is not None and self._lin[0] == key:
            Jm, B, gy, gp = self._lin[1]
        else:
            Jm = _csc(self.J(y, *ps))
            B = self.Gp(y, ps)
            tv = self.value(y, ps)
            gy, gp = self.test.gradient(y, ps, tv)
            self._lin = (key, (Jm, B, gy, gp))
        C = np.column_stack([gy, self.rows_y])
        D = np.vstack([gp[None, :], self.rows_p])
        return Bordered(Jm, B, C, D, lu=self.newton.lu, dense_max=self.dense_max)

    def solve(self, y0: np.ndarray, ps0: Sequence[float], polish: int = 1) -> tuple[np.ndarray, tuple, dict]:
        u, info = self.newton.solve(
            np.concatenate([y0, np.asarray(ps0, float)]), self.residual, self.linearize, polish=polish
        )
        y, ps = self.split(u)
        return y, ps, info


def _g_scale(M0: sp.spmatrix) -> float:
    """The default size of M's eigenvalues for the residual of the g row: max |M| at the first point (1 if 0)."""
    return float(abs(sp.csc_matrix(M0)).max()) or 1.0


def _augmented(
    G: Callable,
    J: Callable,
    Gp: Callable | None,
    M: Callable | None,
    y0: np.ndarray,
    ps0: tuple,
    ys: np.ndarray,
    psc: np.ndarray,
    lo: np.ndarray,
    ftol: float,
    max_iters: int,
    dense_max: int,
    extra_rows: int,
    *,
    grad: Any,
    dependence: Any,
    grad_p: Any,
    f_scale: float,
    g_scale: float | None,
) -> tuple[_Augmented, Callable]:
    """The minimally augmented system of M (default J) in len(ps0) parameters with ``extra_rows`` linear rows,
    and M itself; ``g_scale`` defaults to max |M| at (y0, ps0)."""
    n, k = y0.size, len(ps0)
    test = _make_test(M, J, n, grad, dependence, grad_p, ys, psc, lo, dense_max)
    Mf = M if M is not None else J
    if g_scale is None:
        g_scale = _g_scale(Mf(y0, *ps0))
    opts = dict(f_scale=f_scale, g_scale=g_scale, ftol=ftol, max_iters=max_iters, dense_max=dense_max)
    aug = _Augmented(
        G, J, _Gp_columns(G, Gp, k, psc, lo), test, n, k, y_scale=ys, p_scale=psc, extra_rows=extra_rows, **opts
    )
    return aug, Mf


# --- 1. singular points along a branch ---------------------------------------------------------


@dataclass
class SingularPoint:
    """A located singular point of M on the branch: M(y, p) v = 0, w^T M(y, p) = 0 (c.v = b.w = 1)."""

    p: float
    y: np.ndarray
    v: np.ndarray  # the critical mode (right null vector of M)
    w: np.ndarray  # the left null vector
    g: float  # the test function there (~ 0)
    index: int  # between branch points index and index + 1
    residual: float  # max |G| / f_scale
    iters: int
    kind: str  # "fold" (M = J) or "singular"
    bracket: tuple[float, float] = (math.nan, math.nan)  # g at the two branch points
    stats: dict = field(default_factory=dict)


def _chord(ya, pa, yb, pb, th):
    return (1 - th) * ya + th * yb, (1 - th) * pa + th * pb


def locate_singular(
    G: Callable,
    J: Callable,
    Gp: Callable | None,
    states: Sequence[np.ndarray],
    ps: Sequence[float],
    M: Callable | None = None,
    *,
    grad: Any = None,
    dependence: Any = None,
    grad_p: Callable | None = None,
    y_scale: float | np.ndarray = 1.0,
    p_scale: float = 1.0,
    f_scale: float = 1.0,
    g_scale: float | None = None,
    ftol: float = 1e-10,
    max_iters: int = 12,
    polish: int = 2,
    use_det: bool = True,
    bisections: int = 30,
    p_min: float = -math.inf,
    dense_max: int = DENSE_MAX,
    stop: Callable[[SingularPoint], bool] | None = None,
) -> list[SingularPoint]:
    """Where M(y, p) (default M = J: folds) is singular along the branch (states[i], ps[i]), each located to the
    corrector's accuracy by KINSOL on {G(y, p) = 0, g(M(y, p)) = 0}.

    G(y, p) -> (n,), J(y, p) -> sparse (n, n), Gp(y, p) -> (n,) (None: central difference).  For a general M
    give ``grad`` (callable (y, (p,), v, w) -> d(w.M v)/dy) or ``dependence`` (see ``SingularityTest``).
    A bracket is a sign change of g between consecutive points (same borders) or, with ``use_det``, of
    sign(det M); if g alone misses it (a nearby pole of g), it is narrowed by bisection of sign(det M) along
    the chord and the borders are re-initialised there.  ``g_scale``: the size of M's eigenvalues (default
    max |M| at the first point) for the residual of the g row.  ``p_min``: a lower bound of p (one-sided
    differences there, e.g. for a stiffness >= 0).  A bracket whose solve fails is returned
    with p = nan and the error in ``stats["error"]``.  (A ``Branch`` needs ``keep_states=True``.)
    ``stop``: the scan ends after a located point for which ``stop(point)`` holds (the points before it are
    those of the whole scan: it runs along the branch).
    """
    states = [np.asarray(s, float) for s in states]
    ps = [float(p) for p in ps]
    n = states[0].size
    ys = np.broadcast_to(np.asarray(y_scale, float), (n,)).copy()
    psc = np.array([float(p_scale)])
    lo = np.array([float(p_min)])
    Mb = (M if M is not None else J)(states[0], ps[0])  # M at each branch point is evaluated once (value, det sign)
    if g_scale is None:
        g_scale = _g_scale(Mb)
    kw = dict(grad=grad, dependence=dependence, grad_p=grad_p, f_scale=f_scale, g_scale=g_scale)
    aug, Mf = _augmented(G, J, Gp, M, states[0], (ps[0],), ys, psc, lo, ftol, max_iters, dense_max, 0, **kw)
    test = aug.test
    kind = "fold" if M is None else "singular"
    test.initialize(states[0], (ps[0],), Mb)
    dets = [det_sign(Mb)] if use_det else None
    out: list[SingularPoint] = []
    for i in range(len(states) - 1):
        ya, pa, yb, pb = states[i], ps[i], states[i + 1], ps[i + 1]
        Ma, Mb = Mb, Mf(yb, pb)
        ta, tb = test.value(ya, (pa,), Ma), test.value(yb, (pb,), Mb)
        det_flip = False
        if use_det:
            dets.append(det_sign(Mb))
            det_flip = dets[-2] != 0 and dets[-2] * dets[-1] <= 0  # 0: exactly singular at b
        g_flip = ta.g * tb.g < 0 or tb.g == 0.0
        if g_flip and use_det and not det_flip:
            g_flip = False  # g crossed a pole, not a zero (or two eigenvalues crossed in one step)
        if g_flip:
            th = ta.g / (ta.g - tb.g)
            y0, p0 = _chord(ya, pa, yb, pb, th)
        elif det_flip:
            lo, hi = 0.0, 1.0
            for _ in range(bisections):
                mid = 0.5 * (lo + hi)
                s = det_sign(Mf(*_chord(ya, pa, yb, pb, mid)))
                if s == 0:
                    lo = hi = mid
                    break
                if s == dets[-2]:
                    lo = mid
                else:
                    hi = mid
            y0, p0 = _chord(ya, pa, yb, pb, 0.5 * (lo + hi))
            test.initialize(y0, (p0,))
        else:
            test.update(tb)
            continue
        try:
            y, (p,), info = aug.solve(y0, (p0,), polish=polish)
        except SolverError as exc:
            out.append(
                SingularPoint(
                    math.nan, y0, ta.v, ta.w, math.nan, i, math.nan, 0, kind, (ta.g, tb.g), {"error": str(exc)}
                )
            )
            test.update(tb)
            continue
        tv = test.value(y, (p,))
        res = float(np.max(np.abs(G(y, p))) / f_scale)
        out.append(
            SingularPoint(
                p,
                y,
                tv.v,
                tv.w,
                tv.g,
                i,
                res,
                info["iters"],
                kind,
                (ta.g, tb.g),
                {
                    **{k: v for k, v in info.items() if k != "system"},
                    "newton": dict(aug.newton.counts),
                    "det_bracket": det_flip,
                },
            )
        )
        if stop is not None and stop(out[-1]):
            break
        test.update(test.value(yb, (pb,), Mb))
    return out


# --- 2. branch switching at a pitchfork ----------------------------------------------------------


@dataclass
class BranchSwitch:
    """The bifurcating branch at (y*, p*): measured coefficient, label, the continued halves.

    Amplitude s = v.(y - y*) with |v| = 1; p - p* = coeffs[0] s + coeffs[1] s^2 + coeffs[2] s^3 + coeffs[3] s^4.
    """

    p_star: float
    y_star: np.ndarray
    v: np.ndarray  # unit critical mode (larger space)
    w: np.ndarray  # left null vector of J at (y*, p*), |w| = 1
    label: str  # "supercritical" / "subcritical" / "asymmetric" / "undetermined"
    a2: float  # measured d p / d (s^2)
    a2_sides: dict[int, float]  # from each side alone (even fit)
    coeffs: np.ndarray
    critical_eigenvalue: dict[int, float]  # estimated critical eigenvalue of the symmetric branch at p* +/- (side)
    unstable_side: int  # +1 / -1: side of p* where the symmetric branch's critical eigenvalue is > 0 (0: unknown)
    symmetric_stable: dict[int, Any]  # the caller's stability(y, p) on the symmetric branch on each side
    points: list[tuple[float, float, np.ndarray]]  # (s, p, y) on the bifurcating branch
    a2_normal_form: float | None = None
    normal_form: dict = field(default_factory=dict)
    branches: dict[int, Any] = field(default_factory=dict)  # +1 / -1: ``Branch`` from pseudo_arclength
    sides: dict[int, tuple[np.ndarray, float]] = field(default_factory=dict)  # symmetric-branch states used
    message: str = ""


def switch_branch(
    G: Callable,
    J: Callable,
    Gp: Callable | None,
    y_star: np.ndarray,
    p_star: float,
    mode: np.ndarray,
    *,
    lift_state: Callable[[np.ndarray, float], np.ndarray] | None = None,
    lift_mode: Callable[[np.ndarray, float], np.ndarray] | None = None,
    amplitude: float | None = None,
    delta: float = 1e-2,
    y_scale: float | np.ndarray = 1.0,
    p_scale: float = 1.0,
    f_scale: float = 1.0,
    ftol: float = 1e-10,
    max_iters: int = 10,
    stability: Callable[[np.ndarray, float], Any] | None = None,
    normal_form: bool = True,
    max_steps: int = 0,
    ds: float = 0.02,
    ds_min: float = 1e-7,
    ds_max: float = 0.2,
    p_range: tuple[float, float] = (-math.inf, math.inf),
    events: Sequence[Any] | None = None,
    continuation: dict | None = None,
    dense_max: int = DENSE_MAX,
) -> BranchSwitch:
    """Switch onto the branch bifurcating at (y*, p*) along ``mode`` and classify the pitchfork.

    G, J, Gp are the larger space's (e.g. half instead of quarter symmetry).  ``y_star``, ``mode`` are in the
    larger space, or in the symmetric space / the sector with ``lift_state(y, p)`` / ``lift_mode(v, p)``.
    ``amplitude`` a (default 1e-2 max y_scale): the hyperplanes v.(y - y*) = +/-a, +/-2a.  ``delta``: the
    arclength to the symmetric-branch points on each side (tangent [[J, w], [v^T, 0]] (t_y, mu) = (-G_p, 0),
    t_p = 1), where the critical eigenvalue is estimated as -g(J) (w.v) (borders w, v) and ``stability`` is
    called.  Raises ValueError if the kernel of J at the point is not one-dimensional (e.g. a mode of a 2-D
    irreducible representation: use the fixed space of its isotropy).  ``max_steps`` > 0 continues both halves
    with ``pseudo_arclength`` (``ds``, ``ds_min``, ``ds_max``, ``p_range``, ``events``, ``stability`` as
    labeller, observable = s; ``continuation``: more keywords).
    """

    y_star = np.asarray(lift_state(y_star, p_star) if lift_state else y_star, float)
    v = np.asarray(lift_mode(mode, p_star) if lift_mode else mode, float)
    v = v / np.linalg.norm(v)
    n = y_star.size
    ys = np.broadcast_to(np.asarray(y_scale, float), (n,)).copy()
    a = float(amplitude) if amplitude is not None else 1e-2 * float(ys.max())
    corr = BorderedCorrector(G, J, n, Gp, y_scale=ys, p_scale=p_scale, f_scale=f_scale, ftol=ftol, max_iters=max_iters)
    Gpf = corr.Gp
    # Null vectors of J at the point (borders from the mode).
    test = SingularityTest(J, grad="jacobian", y_scale=ys, p_scale=p_scale, dense_max=dense_max)
    test.set_borders(v, v)
    kernel = (
        f"J at p* = {p_star:.10g} has no simple kernel along the mode (its kernel has dimension >= 2, or v"
        " lies in its range): switch in the fixed-point space of the mode's isotropy subgroup, where the"
        " kernel is one-dimensional"
    )
    try:
        tv = test.value(y_star, (p_star,))
        test.update(tv)
        tv = test.value(y_star, (p_star,))
    except SolverError as exc:
        raise ValueError(f"{kernel} ({exc})") from exc
    w = tv.w / np.linalg.norm(tv.w)
    test.set_borders(w, v)
    wv = float(w @ v)
    msgs = []
    # [[J, w], [v^T, 0]] is regular iff the kernel of J is simple: else no unique bifurcating branch here.
    J0 = sp.csc_matrix(J(y_star, p_star))
    lu = BandLU(new_context(), n) if n > dense_max else None
    K = Bordered(J0, w, v, np.zeros((1, 1)), lu=lu, dense_max=dense_max)
    sigma = _smallest_singular(K, n) / max(abs(J0).max(), 1e-300)
    if not sigma > 1e-8:
        raise ValueError(f"{kernel} (smallest singular value of [[J, w], [v^T, 0]]: {sigma:.1e} x max|J|)")
    # Points on the bifurcating branch at amplitudes +/-a, +/-2a.
    t_y = v / corr.norm(v, 0.0)
    pts: list[tuple[float, float, np.ndarray]] = []
    for sgn in (-1, 1):
        for mult in (1.0, 2.0):
            res = corr.solve(y_star + sgn * mult * a * v, p_star, sgn * t_y, 0.0, polish=2)
            pts.append((float(v @ (res.y - y_star)), res.p, res.y))
    s_arr = np.array([q[0] for q in pts])
    dp = np.array([q[1] - p_star for q in pts])
    coeffs = np.linalg.solve(np.column_stack([s_arr**k for k in (1, 2, 3, 4)]), dp)
    a2_sides = {}
    for sgn, sl in ((-1, slice(0, 2)), (1, slice(2, 4))):
        s2 = s_arr[sl] ** 2
        a2_sides[sgn] = float(np.linalg.solve(np.column_stack([s2, s2**2]), dp[sl])[0])
    a2 = float(coeffs[1])
    # The symmetric branch on both sides: tangent, critical eigenvalue, the caller's stability.
    gp0 = np.asarray(Gpf(y_star, p_star), float)
    yp, mu = K.solve(-gp0, 0.0)
    if abs(mu[0]) > 1e-6 * max(np.linalg.norm(gp0), 1e-300):
        msgs.append(f"w.G_p = {-mu[0]:.2e} is not 0: not a symmetry-breaking pitchfork (a fold or transcritical?)")
    nt = corr.norm(yp, 1.0)
    ts_y, ts_p = yp / nt, 1.0 / nt
    lam, sym_stable, sides = {}, {}, {}
    for sgn in (-1, 1):
        res = corr.solve(y_star + sgn * delta * ts_y, p_star + sgn * delta * ts_p, ts_y, ts_p, polish=1)
        side = int(np.sign(res.p - p_star))
        sides[side] = (res.y, res.p)
        lam[side] = float(-test.value(res.y, (res.p,)).g * wv)
        sym_stable[side] = stability(res.y, res.p) if stability is not None else None
    unstable = 0
    if lam.get(1, 0.0) > 0 > lam.get(-1, 0.0):
        unstable = 1
    elif lam.get(-1, 0.0) > 0 > lam.get(1, 0.0):
        unstable = -1
    scale2 = abs(a2) * a * a
    odd = abs(coeffs[0]) * a + abs(coeffs[2]) * a**3
    if odd > 1e-3 * max(scale2, 1e-300):
        label = "asymmetric"
        msgs.append(f"odd terms c1 = {coeffs[0]:.3e}, c3 = {coeffs[2]:.3e}: not a Z2 pitchfork")
    elif unstable == 0 or a2 == 0.0:
        label = "undetermined"
        msgs.append(f"critical eigenvalue on the sides {lam}: no exchange of stability seen")
    else:
        label = "supercritical" if np.sign(a2) == unstable else "subcritical"
    out = BranchSwitch(p_star, y_star, v, w, label, a2, a2_sides, coeffs, lam, unstable, sym_stable, pts, sides=sides)
    if normal_form:
        out.a2_normal_form, out.normal_form = _pitchfork_normal_form(
            J, y_star, p_star, v, w, yp, K, 1e-4 * float(ys.max()), 1e-4 * p_scale
        )
    if max_steps > 0:
        kw = dict(
            ds=ds,
            ds_min=ds_min,
            ds_max=ds_max,
            p_range=p_range,
            max_steps=max_steps,
            events=events,
            stability=stability,
            observable=lambda y, p: float(v @ (y - y_star)),
            corrector=corr,
        )
        kw.update(continuation or {})
        for sgn in (-1, 1):
            s0, p0, y0 = pts[3] if sgn > 0 else pts[0]
            out.branches[sgn] = pseudo_arclength(G, J, Gp, y0, p0, tangent0=(sgn * v, 0.0), **kw)
    out.message = "; ".join(msgs)
    return out


def _smallest_singular(K: Bordered, n: int, iters: int = 3) -> float:
    """An estimate of the smallest singular value of K by inverse iteration (0 if K is singular)."""
    x = np.cos(np.arange(n + 1) * 1.7 + 0.3)
    x /= np.linalg.norm(x)
    try:
        for _ in range(iters):
            x_y, x_q = K.solve(x[:n], x[n:])
            z = np.concatenate([x_y, x_q])
            nz = np.linalg.norm(z)
            if not np.isfinite(nz) or nz == 0.0:
                return 0.0
            x = z / nz
    except (SolverError, np.linalg.LinAlgError):
        return 0.0
    return float(1.0 / nz)


def _pitchfork_normal_form(
    J: Callable, y: np.ndarray, p: float, v: np.ndarray, w: np.ndarray, yp: np.ndarray, K: Bordered, h: float, dp: float
) -> tuple[float, dict]:
    """a2 = -c3 / alpha, c3 = w.(D^3G[v,v,v]/6 + D^2G[v,h2]), J h2 = -D^2G[v,v]/2 (h2 _|_ v),
    alpha = d/dp w.J(y_sym(p), p) v; differences of J only (5 evaluations) and one bordered solve."""
    J0, Jp, Jm = (sp.csc_matrix(J(y + e * v, p)) for e in (0.0, h, -h))
    q2 = (Jp - Jm) @ v / (2 * h)
    q3 = (Jp @ v - 2 * (J0 @ v) + Jm @ v) / h**2
    h2, _ = K.solve(-0.5 * q2, 0.0)
    q22 = (Jp - Jm) @ h2 / (2 * h)
    c3 = float(w @ (q3 / 6.0 + q22))
    alpha = float(w @ (J(y + dp * yp, p + dp) @ v) - w @ (J(y - dp * yp, p - dp) @ v)) / (2 * dp)
    info = {"c3": c3, "alpha": alpha, "w_Gvv": float(w @ q2), "dlambda_dp": alpha / float(w @ v)}
    return (-c3 / alpha if alpha != 0.0 else math.nan), info


# --- 3. codimension-one curves in two parameters -------------------------------------------------


@dataclass
class CurveEvent:
    """A scalar fn(y, p1, p2) whose zeros along the curve are located (direction: +1 rising, -1 falling, 0 both)."""

    name: str
    fn: Callable[[np.ndarray, float, float], float]
    terminal: bool = False
    direction: int = 0


@dataclass
class CurveHit:
    """A located event on the curve."""

    name: str
    p1: float
    p2: float
    y: np.ndarray
    s: float  # arclength from the start
    index: int  # between curve points index and index + 1
    value: float
    v: np.ndarray | None = None
    w: np.ndarray | None = None


@dataclass
class SingularCurve:
    """A continued curve of singular points: per point p1, p2, state, null vectors, arclength."""

    p1: np.ndarray
    p2: np.ndarray
    states: np.ndarray  # (m, n)
    modes: np.ndarray  # (m, n_M) right null vectors v
    s: np.ndarray
    g: np.ndarray  # the test function (~ 0) at each point
    events: list[CurveHit]
    status: Status
    message: str
    stats: dict = field(default_factory=dict)
    quadratic: np.ndarray | None = None  # w.D^2G[v,v] / (|w||v|^2) per point (fold curves with cusp=True)

    def __len__(self) -> int:
        return self.p1.size

    def hits(self, name: str) -> list[CurveHit]:
        return [e for e in self.events if e.name == name]


class _CurveCorrector:
    """Pseudo-arclength corrector on {G = 0, g = 0, <t, z - z_pred> = 0} in z = (y, p1, p2)."""

    def __init__(self, aug: _Augmented, wy2: np.ndarray, wp2: np.ndarray) -> None:
        self.aug, self.wy2, self.wp2 = aug, wy2, wp2
        self.n = aug.n

    def metric(self, a: np.ndarray, b: np.ndarray) -> float:
        return float(np.sum(self.wy2 * a[: self.n] * b[: self.n]) + np.sum(self.wp2 * a[self.n :] * b[self.n :]))

    def norm(self, a: np.ndarray) -> float:
        return math.sqrt(self.metric(a, a))

    def solve(self, z_pred: np.ndarray, t: np.ndarray, z0: np.ndarray | None = None, polish: int = 1):
        aug, n = self.aug, self.n
        aug.rows_y = (self.wy2 * t[:n])[:, None]
        aug.rows_p = (self.wp2 * t[n:])[None, :]
        aug.rows_0 = np.array([self.metric(t, z_pred)])
        y, ps, info = aug.solve((z_pred if z0 is None else z0)[:n], (z_pred if z0 is None else z0)[n:], polish)
        return np.concatenate([y, ps]), info

    def tangent(self, z: np.ndarray, t_prev: np.ndarray, K: Bordered | None = None) -> np.ndarray:
        """Null vector of [[J, G_p], [g_y, g_p]] at z, with <t_prev, t> > 0 (unit in the metric).

        ``K``: the system of the solve along t_prev that gave z (its "system", factored at z or one polishing
        step from it: the tangent then moves by O(that step), ~ the corrector's tolerance); else factored at z.
        """
        aug, n = self.aug, self.n
        aug.rows_y = (self.wy2 * t_prev[:n])[:, None]
        aug.rows_p = (self.wp2 * t_prev[n:])[None, :]
        if K is None:
            K = aug.newton.linear_system(z)
        t_y, t_q = K.solve(np.zeros(n), np.array([0.0, 1.0]), refine=2)  # rows (g, <t_prev, .>); t_q = (dp1, dp2)
        t = np.concatenate([t_y, t_q])
        return t / self.norm(t)


def continue_singular_curve(
    G: Callable,
    J: Callable,
    Gp: Callable | None,
    y0: np.ndarray,
    p1: float,
    p2: float,
    M: Callable | None = None,
    *,
    grad: Any = None,
    dependence: Any = None,
    grad_p: Callable | None = None,
    ds: float = 0.02,
    ds_min: float = 1e-8,
    ds_max: float = 0.1,
    p1_range: tuple[float, float] = (-math.inf, math.inf),
    p2_range: tuple[float, float] = (-math.inf, math.inf),
    max_steps: int = 200,
    direction: int = +1,
    tangent0: np.ndarray | None = None,
    events: Sequence[CurveEvent] | None = None,
    cusp: bool = False,
    y_scale: float | np.ndarray = 1.0,
    p_scale: tuple[float, float] = (1.0, 1.0),
    f_scale: float = 1.0,
    g_scale: float | None = None,
    ftol: float = 1e-10,
    max_iters: int = 10,
    min_cos: float = 0.95,
    s_tol: float = 1e-12,
    p_min: tuple[float, float] | None = None,
    dense_max: int = DENSE_MAX,
) -> SingularCurve:
    """Continue {G(y, p1, p2) = 0, g(M(y, p1, p2)) = 0} in (y, p1, p2) from a singular point near (y0, p1) at p2.

    G(y, p1, p2) -> (n,), J -> sparse (n, n), Gp(y, p1, p2) -> (n, 2) (None: central differences), M: None for a
    fold curve (M = J), else e.g. a sector block (with ``grad`` / ``dependence`` as in ``SingularityTest``).
    The start is corrected at fixed p2 (so a guess from ``locate_singular`` will do).  ``direction``: the sign
    of dp2/ds at the start (or ``tangent0`` (n + 2) to orient it).  Ends at the box ``p1_range`` x ``p2_range``
    (located, Status.SUCCESS), a terminal event (EVENT), ``max_steps`` (MAX_STEPS) or a step below ``ds_min``
    (CORRECTOR_FAILED).  ``events``: CurveEvent(name, fn(y, p1, p2)); ``cusp`` (fold curves): the event "cusp"
    where the quadratic coefficient w.D^2G[v,v] changes sign.  Events are located to ``s_tol`` in arclength.
    Parameter differences (G_p if not given, g_p) are one-sided at ``p_min`` (default: the box's lower ends).
    """
    wall0 = time.perf_counter()
    y0 = np.asarray(y0, float)
    n = y0.size
    ys = np.broadcast_to(np.asarray(y_scale, float), (n,)).copy()
    psc = np.asarray(p_scale, float).reshape(2)
    if cusp and M is not None:
        raise ValueError("the cusp test is for fold curves (M = J)")
    lo = np.array([p1_range[0], p2_range[0]], float) if p_min is None else np.asarray(p_min, float).reshape(2)
    kw = dict(grad=grad, dependence=dependence, grad_p=grad_p, f_scale=f_scale, g_scale=g_scale)
    aug, Mf = _augmented(G, J, Gp, M, y0, (p1, p2), ys, psc, lo, ftol, max_iters, dense_max, 1, **kw)
    test = aug.test
    corr = _CurveCorrector(aug, 1.0 / (ys**2 * n), 1.0 / psc**2)
    test.initialize(y0, (p1, p2))

    def quad(y: np.ndarray, q1: float, q2: float) -> float:
        tv = test.value(y, (q1, q2))
        return quadratic_coefficient(J, y, (q1, q2), tv.v, tv.w, step=1e-5 * float(ys.max()))

    evs = list(events or [])
    if cusp:
        evs.append(CurveEvent("cusp", quad, False, 0))
    box = [
        CurveEvent("p1_min", lambda y, a, b: a - p1_range[0], True, -1),
        CurveEvent("p1_max", lambda y, a, b: p1_range[1] - a, True, -1),
        CurveEvent("p2_min", lambda y, a, b: b - p2_range[0], True, -1),
        CurveEvent("p2_max", lambda y, a, b: p2_range[1] - b, True, -1),
    ]
    evs += [e for e in box if np.isfinite(e.fn(y0, p1, p2))]
    box_names = {e.name for e in box}

    def evaluate(z: np.ndarray) -> list[float]:
        return [float(e.fn(z[:n], z[n], z[n + 1])) for e in evs]

    zs, vs, gs, ss, qs, hits = [], [], [], [], [], []
    status, message = Status.MAX_STEPS, Status.MAX_STEPS.message
    stats = {"steps": 0, "rejected": 0}

    def add(z: np.ndarray, s_: float) -> BorderedValue:
        tv = aug.value(z[:n], (float(z[n]), float(z[n + 1])))  # the corrector's last value if at z
        zs.append(z.copy())
        vs.append(tv.v.copy())
        gs.append(tv.g)
        ss.append(s_)
        if cusp:
            qs.append(quadratic_coefficient(J, z[:n], (z[n], z[n + 1]), tv.v, tv.w, step=1e-5 * float(ys.max())))
        return tv

    def finish() -> SingularCurve:
        Z = np.array(zs) if zs else np.zeros((0, n + 2))
        stats.update(
            wall=time.perf_counter() - wall0,
            **{f"newton_{k}": c for k, c in aug.newton.counts.items()},
            test_M=test.counts["M"],
        )
        return SingularCurve(
            Z[:, n],
            Z[:, n + 1],
            Z[:, :n],
            np.array(vs),
            np.array(ss),
            np.array(gs),
            hits,
            status,
            message,
            stats,
            np.array(qs) if cusp else None,
        )

    # The start: corrected at fixed p2.
    try:
        e2 = np.zeros(n + 2)
        e2[n + 1] = 1.0
        z, _ = corr.solve(np.concatenate([y0, [p1, p2]]), e2 / corr.norm(e2), polish=2)
    except SolverError as exc:
        status, message = Status.CORRECTOR_FAILED, f"start: {exc}"
        return finish()
    test.update(add(z, 0.0))
    if tangent0 is not None:
        t_prev = np.asarray(tangent0, float)
    else:
        t_prev = np.zeros(n + 2)
        t_prev[n + 1] = float(direction)
    t = corr.tangent(z, t_prev / corr.norm(t_prev))
    g_prev = evaluate(z)
    h, s_total = float(ds), 0.0
    last_error = ""
    while stats["steps"] < max_steps:
        cache: dict[float, tuple[np.ndarray, Bordered | None]] = {}  # s -> (point, its solve's system)
        where = ""
        try:
            z_new, info = corr.solve(z + h * t, t, polish=1)
            t_new = corr.tangent(z_new, t, info["system"])
            if corr.metric(t, t_new) < min_cos and h > ds_min:
                stats["rejected"] += 1
                h = max(0.5 * h, ds_min)
                continue
            where = "locating on the step: "
            z_end_guess = z_new

            def point(s: float, z=z, t=t, zg=z_end_guess, hh=h, cache=cache) -> np.ndarray:
                if s not in cache:
                    zs_, info_ = corr.solve(z + s * t, t, (1 - s / hh) * z + (s / hh) * zg, polish=2)
                    cache[s] = (zs_, info_["system"])
                return cache[s][0]

            g_new = evaluate(z_new)
            found = []
            for k, ev in enumerate(evs):
                if _crossed(g_prev[k], g_new[k], ev.direction):
                    f = lambda s, k=k: evs[k].fn(*_unpack(point(s), n))  # noqa: E731
                    found.append((_root(f, 0.0, h, g_prev[k], g_new[k], s_tol), k))
            found.sort()
            s_end, end_k = h, None
            for s_e, k in found:
                if evs[k].terminal:
                    s_end, end_k = s_e, k
                    break
            if end_k is not None:
                z_end = point(s_end)
                t_end = corr.tangent(z_end, t, cache[s_end][1])
            else:
                z_end, t_end = z_new, t_new
            new_hits = []
            for s_e, k in found:
                if s_e <= s_end:
                    zp = point(s_e)
                    tv = test.value(zp[:n], (zp[n], zp[n + 1]))
                    new_hits.append(
                        CurveHit(
                            evs[k].name,
                            float(zp[n]),
                            float(zp[n + 1]),
                            zp[:n].copy(),
                            s_total + s_e,
                            len(zs) - 1,
                            float(evs[k].fn(*_unpack(zp, n))),
                            tv.v,
                            tv.w,
                        )
                    )
        except SolverError as exc:
            last_error = f"{where}{exc}"
            stats["rejected"] += 1
            h *= 0.5
            if h < ds_min:
                status, message = Status.CORRECTOR_FAILED, f"{Status.CORRECTOR_FAILED.message}: {last_error}"
                break
            continue
        stats["steps"] += 1
        hits += new_hits
        s_total += s_end
        tv = add(z_end, s_total)
        test.update(tv)
        z, t = z_end, t_end
        g_prev = evaluate(z)
        if end_k is not None:
            status = Status.SUCCESS if evs[end_k] in box and evs[end_k].name in box_names else Status.EVENT
            message = f"{status.message}: {evs[end_k].name}"
            break
        if info["iters"] <= 2:
            h = min(1.6 * h, ds_max)
        elif info["iters"] == 3:
            h = min(1.2 * h, ds_max)
        elif info["iters"] >= 5:
            h = max(0.7 * h, ds_min)
    stats["last_error"] = last_error
    return finish()


def _unpack(z: np.ndarray, n: int) -> tuple[np.ndarray, float, float]:
    return z[:n], float(z[n]), float(z[n + 1])


def _crossed(g0: float, g1: float, direction: int) -> bool:
    if not (np.isfinite(g0) and np.isfinite(g1)) or g0 == 0.0:
        return False
    if g1 != 0.0 and np.sign(g0) == np.sign(g1):
        return False
    return direction == 0 or (direction > 0) == (g1 > g0)


def _root(f: Callable[[float], float], a: float, b: float, fa: float, fb: float, xtol: float) -> float:
    if fb == 0.0:
        return b
    return float(brentq(f, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps, maxiter=200))


__all__ = [
    "BranchSwitch",
    "CurveEvent",
    "CurveHit",
    "ExtendedNewton",
    "SingularCurve",
    "SingularPoint",
    "Status",
    "continue_singular_curve",
    "finite_difference_Gp",
    "locate_singular",
    "switch_branch",
]
