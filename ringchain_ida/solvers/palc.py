"""Pseudo-arclength continuation of G(y, p) = 0 in one parameter: predictor, corrector, events, folds.

Generic: G(y, p) with a banded J = dG/dy and the corrector ``bordered.BorderedCorrector``
(KINSOL on the bordered system).  Along the branch the tangent's orientation is kept
continuous (each tangent solves [[J, G_p], [t_prev]] t = (0, 1)) and the step adapts to
the corrector's iteration count (``adapt_step``).

* folds (``locate_fold``): where the tangent's p-component t_p changes sign, located by
  Brent on t_p along the arc between the two branch points (t_p is smooth and crosses
  zero linearly, p has its extremum there, so p_fold is exact to the corrector's tolerance);
* events (``locate_events``): sign changes of user functions g(y, p), located by Brent
  along the arc; a terminal event ends the branch at the located point.

The model-specific application (the ring chain's free, held and release segments) is
``experiments.continuation``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import brentq

from .bordered import BorderedCorrector, GFun, JFun
from .errors import SolverError


@dataclass
class Event:
    """A scalar function g(y, p) whose zeros along the branch are located.

    direction: +1 only rising crossings count, -1 only falling ones, 0 both.
    """

    name: str
    fn: Callable[[np.ndarray, float], float]
    terminal: bool = True
    direction: int = 0


@dataclass
class Hit:
    """A located fold or event: parameter value, state, observable, where on the branch."""

    kind: str  # "fold" or the event's name
    p: float
    y: np.ndarray
    observable: float | None
    index: int  # lies between branch points index and index + 1
    s: float  # arclength from the branch start
    tangent_p: float
    value: float  # the event function there (t_p for a fold)
    label: Any = None


@dataclass
class Branch:
    """A continued branch: per point p, state, observable, tangent dp/ds, step, Newton iterations, label."""

    p: list[float] = field(default_factory=list)
    states: list[np.ndarray] = field(default_factory=list)
    observable: list[float] = field(default_factory=list)
    tangent_p: list[float] = field(default_factory=list)
    ds: list[float] = field(default_factory=list)  # step that reached the point (0 at the start)
    s: list[float] = field(default_factory=list)  # arclength from the start
    iters: list[int] = field(default_factory=list)
    labels: list[Any] = field(default_factory=list)
    folds: list[Hit] = field(default_factory=list)
    events: list[Hit] = field(default_factory=list)
    status: str = "running"
    stats: dict = field(default_factory=dict)
    tangent: tuple[np.ndarray, float] | None = None  # at the last point

    def __len__(self) -> int:
        return len(self.p)

    @property
    def y(self) -> np.ndarray:
        """The states as an (m, n) array (all points; needs ``keep_states``)."""
        return np.array(self.states, float)

    @property
    def stable(self) -> np.ndarray:
        """Stability per point (NaN where not labelled)."""
        return np.array([_is_stable(lab) for lab in self.labels], float)

    def stability_changes(self) -> list[dict]:
        """Consecutive points whose stability labels differ."""
        st = self.stable
        out = []
        for k in range(1, st.size):
            if np.isfinite(st[k - 1]) and np.isfinite(st[k]) and st[k] != st[k - 1]:
                out.append({"index": k - 1, "p_from": self.p[k - 1], "p_to": self.p[k], "to_stable": bool(st[k])})
        return out


def _is_stable(label: Any) -> float:
    if label is None:
        return math.nan
    if isinstance(label, (bool, np.bool_)):
        return float(label)
    if isinstance(label, dict):
        return float(label["stable"]) if label.get("stable") is not None else math.nan
    return float(label.stable)


class Arc:
    """Points on the arc from (y, p) along the unit tangent t: z(s) on <t, z - (z + s t)> = 0."""

    def __init__(
        self,
        corr: BorderedCorrector,
        y: np.ndarray,
        p: float,
        t: tuple[np.ndarray, float],
        y_end: np.ndarray | None = None,
        p_end: float | None = None,
        s_end: float | None = None,
    ) -> None:
        self.corr, self.y, self.p, self.t = corr, y, p, t
        self.y_end, self.p_end, self.s_end = y_end, p_end, s_end
        self._cache: dict[float, tuple] = {}

    def point(self, s: float) -> tuple[np.ndarray, float]:
        hit = self._cache.get(s)
        if hit is not None:
            return hit[0], hit[1]
        t_y, t_p = self.t
        y0 = p0 = None
        if self.y_end is not None and self.s_end:  # linear interpolation as the Newton guess
            w = s / self.s_end
            y0, p0 = (1 - w) * self.y + w * self.y_end, (1 - w) * self.p + w * self.p_end
        res = self.corr.solve(self.y + s * t_y, self.p + s * t_p, t_y, t_p, y0, p0, polish=2)
        self._cache[s] = (res.y, res.p)
        return res.y, res.p

    def tangent(self, s: float) -> tuple[np.ndarray, float]:
        y, p = self.point(s)
        return self.corr.tangent(y, p, self.t)


def crossed(g0: float, g1: float, direction: int) -> bool:
    if not (np.isfinite(g0) and np.isfinite(g1)) or g0 == 0.0:
        return False
    if g1 != 0.0 and np.sign(g0) == np.sign(g1):
        return False
    rising = g1 > g0
    return direction == 0 or (direction > 0) == rising


def root(f: Callable[[float], float], a: float, b: float, fa: float, fb: float, xtol: float) -> float:
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    return float(brentq(f, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps, maxiter=200))


def initial_tangent(
    corr: BorderedCorrector, y: np.ndarray, p: float, direction: int, tangent0: tuple[np.ndarray, float] | None
) -> tuple[np.ndarray, float]:
    """The unit tangent at the start: oriented by ``direction`` (sign of dp/ds) or along ``tangent0``."""
    if tangent0 is None:
        t = corr.tangent(y, p, direction=1)
        return (-t[0], -t[1]) if t[1] * direction < 0 else t
    t_y, t_p = np.asarray(tangent0[0], float), float(tangent0[1])
    nrm = corr.norm(t_y, t_p)
    return corr.tangent(y, p, (t_y / nrm, t_p / nrm))


def range_events(p_range: tuple[float, float]) -> list[Event]:
    """Terminal events where p leaves [lo, hi]."""
    lo, hi = p_range
    return [Event("p_min", lambda y, p: p - lo, True, -1), Event("p_max", lambda y, p: hi - p, True, -1)]


def locate_events(
    evs: Sequence[Event], arc: Arc, h: float, g_prev: list[float], g_new: list[float], s_tol: float
) -> tuple[list[tuple[float, int]], float, int | None]:
    """Zeros of the event functions on the step [0, h] of ``arc``: (s, index) sorted, and where it ends.

    The step ends at the first terminal event (its s and index), else at h (index None).
    """
    found = []
    for k, ev in enumerate(evs):
        if crossed(g_prev[k], g_new[k], ev.direction):
            f = lambda s, ev=ev, arc=arc: ev.fn(*arc.point(s))  # noqa: E731
            found.append((root(f, 0.0, h, g_prev[k], g_new[k], s_tol), k))
    found.sort()
    for s_e, k in found:
        if evs[k].terminal:
            return found, s_e, k
    return found, h, None


def locate_fold(arc: Arc, s_end: float, t_p0: float, t_p1: float, s_tol: float) -> float | None:
    """The arclength of a fold on [0, s_end]: the zero of dp/ds (None if it keeps its sign)."""
    if t_p0 * t_p1 >= 0:
        return None
    return root(lambda s: arc.tangent(s)[1], 0.0, s_end, t_p0, t_p1, s_tol)


def adapt_step(h: float, iters: int, ds_min: float, ds_max: float) -> float:
    """Step control on the corrector's Newton iteration count."""
    if iters <= 2:
        return min(1.6 * h, ds_max)
    if iters == 3:
        return min(1.2 * h, ds_max)
    if iters >= 5:
        return max(0.7 * h, ds_min)
    return h


class _BranchRecorder:
    """Appends points and hits to a ``Branch`` (observable and label evaluated once per point)."""

    def __init__(self, br: Branch, obs: Callable, stability: Callable | None, keep_states: bool) -> None:
        self.br, self.obs, self.stability, self.keep_states = br, obs, stability, keep_states

    def add(self, y: np.ndarray, p: float, t: tuple, h: float, s: float, it: int) -> None:
        br = self.br
        br.p.append(float(p))
        br.states.append(y.copy())
        if not self.keep_states and len(br.states) > 2:
            br.states[-2] = None  # keep the first and the last state only
        br.observable.append(float(self.obs(y, p)))
        br.tangent_p.append(float(t[1]))
        br.ds.append(float(h))
        br.s.append(float(s))
        br.iters.append(int(it))
        br.labels.append(self.stability(y, p) if self.stability is not None else None)

    def hit(self, kind: str, y: np.ndarray, p: float, t: tuple, s: float, value: float) -> Hit:
        return Hit(
            kind, float(p), y.copy(), float(self.obs(y, p)), len(self.br.p) - 1, float(s), float(t[1]), float(value)
        )


def pseudo_arclength(
    G: GFun,
    J: JFun,
    Gp: GFun | None,
    y0: np.ndarray,
    p0: float,
    *,
    ds: float,
    ds_min: float,
    ds_max: float,
    p_range: tuple[float, float],
    max_steps: int,
    direction: int = +1,
    events: Sequence[Event] | None = None,
    stability: Callable[[np.ndarray, float], Any] | None = None,
    hit_stability: Callable[[np.ndarray, float], Any] | None = None,
    observable: Callable[[np.ndarray, float], float] | None = None,
    y_scale: float | np.ndarray = 1.0,
    p_scale: float = 1.0,
    f_scale: float = 1.0,
    ftol: float = 1e-10,
    max_iters: int = 8,
    min_cos: float = 0.95,
    s_tol: float = 1e-12,
    tangent0: tuple[np.ndarray, float] | None = None,
    keep_states: bool = True,
    corrector: BorderedCorrector | None = None,
) -> Branch:
    """Continue the equilibria of G(y, p) = 0 from (y0, p0) by pseudo-arclength.

    ``ds`` (first step), ``ds_min``, ``ds_max`` are arclengths in the metric of
    ``BorderedCorrector`` (y / y_scale as an RMS over the unknowns, p / p_scale).
    ``direction`` orients the first tangent (sign of dp/ds) unless ``tangent0`` is given.
    The branch stops when p leaves ``p_range`` (located: events ``p_min`` / ``p_max``),
    after ``max_steps``, at a terminal event, or when the step falls below ``ds_min``.
    Folds are located to ``s_tol`` in arclength, i.e. p_fold to the corrector's accuracy.
    A step whose corrector (or a location on it) fails is rejected and halved.  ``stability`` labels
    the branch points in order; ``hit_stability`` (default ``stability``) the located folds.
    """
    wall0 = time.perf_counter()
    y0 = np.asarray(y0, float)
    corr = corrector or BorderedCorrector(
        G, J, y0.size, Gp, y_scale=y_scale, p_scale=p_scale, f_scale=f_scale, ftol=ftol, max_iters=max_iters
    )
    lo, hi = p_range
    evs = list(events or []) + range_events(p_range)
    br = Branch()
    rec = _BranchRecorder(br, observable or (lambda y, p: math.nan), stability, keep_states)
    start = corr.solve_at(y0, float(p0))
    y, p = start.y, start.p
    t = initial_tangent(corr, y, p, direction, tangent0)
    rec.add(y, p, t, 0.0, 0.0, start.iters)
    g_prev = [ev.fn(y, p) for ev in evs]
    h = float(ds)
    s_total = 0.0
    steps = rejected = 0
    last_error = ""
    br.status = "max_steps"
    while steps < max_steps:
        t_y, t_p = t
        where = ""
        try:  # predict, correct, then locate events and folds on this step
            res = corr.solve(y + h * t_y, p + h * t_p, t_y, t_p, polish=1)
            t_new = corr.tangent(res.y, res.p, t)
            if corr.metric(t_y, t_p, *t_new) < min_cos and h > ds_min:
                rejected += 1
                h = max(0.5 * h, ds_min)
                continue
            where = "locating on the step: "
            arc = Arc(corr, y, p, t, res.y, res.p, h)
            g_new = [ev.fn(res.y, res.p) for ev in evs]
            found, s_end, end_kind = locate_events(evs, arc, h, g_prev, g_new, s_tol)
            if end_kind is not None:
                y_end, p_end = arc.point(s_end)
                t_end = arc.tangent(s_end)
                if evs[end_kind].name in ("p_min", "p_max"):
                    p_end = lo if evs[end_kind].name == "p_min" else hi  # located to s_tol: snap
            else:
                y_end, p_end, t_end = res.y, res.p, t_new
            new_hits = []
            s_f = locate_fold(arc, s_end, t_p, t_end[1], s_tol)
            if s_f is not None:
                y_f, p_f = arc.point(s_f)
                tf = arc.tangent(s_f)
                fh = rec.hit("fold", y_f, p_f, tf, s_total + s_f, tf[1])
                exact = hit_stability or stability  # a located fold is labelled on its own, not along the branch
                fh.label = exact(y_f, p_f) if exact is not None else None
                new_hits.append(fh)
            for s_e, k in found:
                if s_e <= s_end:
                    y_e, p_e = arc.point(s_e)
                    new_hits.append(
                        rec.hit(evs[k].name, y_e, p_e, arc.tangent(s_e), s_total + s_e, evs[k].fn(y_e, p_e))
                    )
        except SolverError as exc:
            last_error = f"{where}{exc}"
            rejected += 1
            h *= 0.5
            if h < ds_min:
                br.status = "ds_min"
                break
            continue
        steps += 1
        br.folds += [x for x in new_hits if x.kind == "fold"]
        br.events += [x for x in new_hits if x.kind != "fold"]
        s_total += s_end
        rec.add(y_end, p_end, t_end, s_end, s_total, res.iters)
        y, p, t = y_end, p_end, t_end
        g_prev = g_new
        if end_kind is not None:
            name = evs[end_kind].name
            br.status = "p_range" if name in ("p_min", "p_max") else f"event:{name}"
            break
        h = adapt_step(h, res.iters, ds_min, ds_max)
    br.tangent = t
    br.stats = {
        "steps": steps,
        "rejected": rejected,
        "wall": time.perf_counter() - wall0,
        "last_error": last_error,
        **{f"corrector_{k}": v for k, v in corr.counts.items()},
    }
    return br
