"""Pseudo-arclength continuation of equilibria in one parameter, with folds, events and stability.

``pseudo_arclength`` is generic: G(y, p) = 0 with a banded J = dG/dy, the corrector
``solvers.bordered.BorderedCorrector`` (KINSOL on the bordered system).  Along the
branch it keeps the tangent's orientation continuous (each tangent solves
[[J, G_p], [t_prev]] t = (0, 1)), adapts the step, and

* folds: where the tangent's p-component t_p changes sign.  Located by Brent on t_p
  along the arc between the two branch points (t_p is smooth and crosses zero
  linearly, p has its extremum there, so p_fold is exact to the corrector's tolerance).
* events: sign changes of user functions g(y, p), located by Brent along the arc;
  a terminal event ends the branch at the located point.

``continue_ringchain`` applies it to the ring chain (Problem.rhs at
model.with_(parameter=p), Problem.jac_matrix) in the default symmetric unknowns,
labels every point with ``solvers.stability.stability`` (symmetric, optionally the
full space) and handles the contact rule: on the free branch the contact gap x_1
reaching 0 ends the segment (located), the continuation goes on along the held
branch (``Constraints(hold=True)``), and there the release threshold is the event
where the outward force on the held particle (``Problem.pair_force``) changes sign.
In the twist problem the free branch cannot cross the axis (e_t of Eq. 8 flips
there); its contact is then the held branch's release point (see ``continue_ringchain``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import brentq

from ..model import geometry
from ..model.params import RingChain
from ..model.problem import Constraints, Problem
from ..solvers.bordered import BorderedCorrector, GFun, JFun
from ..solvers.errors import SolverError
from ..solvers.relax import contact_gap
from ..solvers.stability import stability as stability_of
from ..solvers.steady import SteadyState

# --- the generic part ---------------------------------------------------------------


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

    def arrays(self) -> dict[str, np.ndarray]:
        """p, observable, dp/ds, step, arclength, Newton iterations and stability per point."""
        return {"p": np.asarray(self.p), "observable": np.asarray(self.observable, float),
                "tangent_p": np.asarray(self.tangent_p), "ds": np.asarray(self.ds), "s": np.asarray(self.s),
                "iters": np.asarray(self.iters), "stable": self.stable}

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
                out.append({"index": k - 1, "p_from": self.p[k - 1], "p_to": self.p[k],
                            "to_stable": bool(st[k])})
        return out


def _is_stable(label: Any) -> float:
    if label is None:
        return math.nan
    if isinstance(label, (bool, np.bool_)):
        return float(label)
    if isinstance(label, dict):
        return float(label["stable"]) if label.get("stable") is not None else math.nan
    return float(label.stable)


class _Arc:
    """Points on the arc from (y, p) along the unit tangent t: z(s) on <t, z - (z + s t)> = 0."""

    def __init__(self, corr: BorderedCorrector, y: np.ndarray, p: float, t: tuple[np.ndarray, float],
                 y_end: np.ndarray | None = None, p_end: float | None = None, s_end: float | None = None) -> None:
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


def _crossed(g0: float, g1: float, direction: int) -> bool:
    if not (np.isfinite(g0) and np.isfinite(g1)) or g0 == 0.0:
        return False
    if g1 != 0.0 and np.sign(g0) == np.sign(g1):
        return False
    rising = g1 > g0
    return direction == 0 or (direction > 0) == rising


def _root(f: Callable[[float], float], a: float, b: float, fa: float, fb: float, xtol: float) -> float:
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    return float(brentq(f, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps, maxiter=200))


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
    """
    wall0 = time.perf_counter()
    y0 = np.asarray(y0, float)
    corr = corrector or BorderedCorrector(G, J, y0.size, Gp, y_scale=y_scale, p_scale=p_scale,
                                          f_scale=f_scale, ftol=ftol, max_iters=max_iters)
    lo, hi = p_range
    evs = list(events or []) + [Event("p_min", lambda y, p: p - lo, True, -1),
                                Event("p_max", lambda y, p: hi - p, True, -1)]
    obs = observable or (lambda y, p: math.nan)
    br = Branch()
    start = corr.solve_at(y0, float(p0))
    y, p = start.y, start.p
    if tangent0 is None:
        t = corr.tangent(y, p, direction=1)
        if t[1] * direction < 0:
            t = (-t[0], -t[1])
    else:
        t_y, t_p = np.asarray(tangent0[0], float), float(tangent0[1])
        nrm = corr.norm(t_y, t_p)
        t = corr.tangent(y, p, (t_y / nrm, t_p / nrm))

    def add(y_: np.ndarray, p_: float, t_: tuple, h: float, s_: float, it: int) -> None:
        br.p.append(float(p_))
        br.states.append(y_.copy())
        if not keep_states and len(br.states) > 2:
            br.states[-2] = None  # keep the first and the last state only
        br.observable.append(float(obs(y_, p_)))
        br.tangent_p.append(float(t_[1]))
        br.ds.append(float(h))
        br.s.append(float(s_))
        br.iters.append(int(it))
        br.labels.append(stability(y_, p_) if stability is not None else None)

    def hit(kind: str, y_: np.ndarray, p_: float, t_: tuple, s_: float, value: float) -> Hit:
        return Hit(kind, float(p_), y_.copy(), float(obs(y_, p_)), len(br.p) - 1, float(s_), float(t_[1]),
                   float(value))

    add(y, p, t, 0.0, 0.0, start.iters)
    g_prev = [ev.fn(y, p) for ev in evs]
    h = float(ds)
    s_total = 0.0
    steps = rejected = 0
    last_error = ""
    br.status = "max_steps"
    while steps < max_steps:
        t_y, t_p = t
        where = ""
        try:  # predict, correct, then locate events and folds on this step; a failure rejects the step
            res = corr.solve(y + h * t_y, p + h * t_p, t_y, t_p, polish=1)
            t_new = corr.tangent(res.y, res.p, t)
            cos = corr.metric(t_y, t_p, *t_new)
            if cos < min_cos and h > ds_min:
                rejected += 1
                h = max(0.5 * h, ds_min)
                continue
            where = "locating on the step: "
            arc = _Arc(corr, y, p, t, res.y, res.p, h)
            # Events on this step: the first terminal one (in s) ends the branch there.
            g_new = [ev.fn(res.y, res.p) for ev in evs]
            found, new_hits = [], []
            for k, ev in enumerate(evs):
                if _crossed(g_prev[k], g_new[k], ev.direction):
                    f = lambda s, ev=ev, arc=arc: ev.fn(*arc.point(s))  # noqa: E731
                    s_e = _root(f, 0.0, h, g_prev[k], g_new[k], s_tol)
                    found.append((s_e, k))
            found.sort()
            s_end, end_kind = h, None
            for s_e, k in found:
                if evs[k].terminal:
                    s_end, end_kind = s_e, k
                    break
            if s_end < h:
                y_end, p_end = arc.point(s_end)
                t_end = arc.tangent(s_end)
                if evs[end_kind].name in ("p_min", "p_max"):
                    p_end = lo if evs[end_kind].name == "p_min" else hi  # located to s_tol: snap
            else:
                y_end, p_end, t_end = res.y, res.p, t_new
            # A fold on [0, s_end]: t_p changes sign.
            if t_p * t_end[1] < 0:
                s_f = _root(lambda s, arc=arc: arc.tangent(s)[1], 0.0, s_end, t_p, t_end[1], s_tol)
                y_f, p_f = arc.point(s_f)
                tf = arc.tangent(s_f)
                fh = hit("fold", y_f, p_f, tf, s_total + s_f, tf[1])
                fh.label = stability(y_f, p_f) if stability is not None else None
                new_hits.append(fh)
            for s_e, k in found:
                if s_e <= s_end:
                    y_e, p_e = arc.point(s_e)
                    new_hits.append(hit(evs[k].name, y_e, p_e, arc.tangent(s_e), s_total + s_e,
                                        evs[k].fn(y_e, p_e)))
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
        add(y_end, p_end, t_end, s_end, s_total, res.iters)
        y, p, t = y_end, p_end, t_end
        g_prev = g_new
        if end_kind is not None:
            name = evs[end_kind].name
            br.status = "p_range" if name in ("p_min", "p_max") else f"event:{name}"
            break
        # Step control on the Newton iteration count.
        if res.iters <= 2:
            h = min(1.6 * h, ds_max)
        elif res.iters == 3:
            h = min(1.2 * h, ds_max)
        elif res.iters >= 5:
            h = max(0.7 * h, ds_min)
    br.tangent = t
    br.stats = {"steps": steps, "rejected": rejected, "wall": time.perf_counter() - wall0,
                "last_error": last_error, **{f"corrector_{k}": v for k, v in corr.counts.items()}}
    return br


# --- the ring chain -----------------------------------------------------------------

PARAMETERS = ("F", "phi0", "P", "K_prime")
_NONNEGATIVE = ("F", "P", "K_prime")


class RingChainFamily:
    """G(y, p) = S f(A y + b) of ``model.with_(parameter=p)`` under fixed ``constraints``.

    For p = phi0 the clamp positions (the pins b) move with p.  G is linear in F
    (-F e_x on i = 1, +F e_x on i = N/2 + 1): G(y, F) = G(y, 0) + F dG/dF exactly, which
    also extends G to F < 0 so that the bound F = 0 is located like any event; other
    parameters use a central difference for dG/dp (one-sided at the bound 0 of P, K').
    """

    def __init__(self, model: RingChain, parameter: str, constraints: Constraints) -> None:
        if parameter not in PARAMETERS:
            raise ValueError(f"parameter must be one of {PARAMETERS}, got {parameter!r}")
        self.model, self.parameter, self.constraints = model, parameter, constraints
        self._cache: dict[float, Problem] = {}
        self.ref = self.problem(getattr(model, parameter))
        self.n = self.ref.dofs.n
        N = model.N
        d = np.zeros((N, 3))
        d[0, 0], d[N // 2, 0] = -1.0, 1.0  # dG/dF: -e_x on i = 1, +e_x on i = N/2 + 1 (Eq. 4)
        self._dGdF = self.ref.dofs.reduce_forces(d)

    def problem(self, p: float) -> Problem:
        p = float(p)
        pr = self._cache.get(p)
        if pr is None:
            pr = Problem(self.model.with_(**{self.parameter: p}), self.constraints)
            if len(self._cache) >= 8:
                self._cache.pop(next(iter(self._cache)))
            self._cache[p] = pr
        return pr

    def G(self, y: np.ndarray, p: float) -> np.ndarray:
        if self.parameter == "F":  # linear in F: also defined for F < 0 (to locate the bound F = 0)
            return self.problem(0.0).rhs(y) + p * self._dGdF
        return self.problem(p).rhs(y)

    def J(self, y: np.ndarray, p: float):
        return self.shape_problem(p).jac_matrix(y)

    def Gp(self, y: np.ndarray, p: float) -> np.ndarray:
        if self.parameter == "F":
            return self._dGdF
        h = 1e-6 * max(abs(p), self.p_scale)
        if self.parameter in _NONNEGATIVE and p - h < 0:
            g0, g1, g2 = self.G(y, p), self.G(y, p + h), self.G(y, p + 2 * h)
            return (-3.0 * g0 + 4.0 * g1 - g2) / (2.0 * h)
        return (self.G(y, p + h) - self.G(y, p - h)) / (2.0 * h)

    @property
    def p_scale(self) -> float:
        m = self.model
        return {"F": m.force_scale, "phi0": 1.0, "P": max(m.P, 1e-12), "K_prime": m.K}[self.parameter]

    def corrector(self, ftol: float = 1e-10, max_iters: int = 8) -> BorderedCorrector:
        m = self.model
        return BorderedCorrector(self.G, self.J, self.n, self.Gp, y_scale=max(m.circle_radius, 1e-12),
                                 p_scale=self.p_scale, f_scale=m.force_scale, ftol=ftol, max_iters=max_iters)

    def shape_problem(self, p: float) -> Problem:
        """The problem whose map y -> r and Jacobian hold at p (F changes neither)."""
        return self.problem(0.0 if self.parameter == "F" else p)

    def full(self, y: np.ndarray, p: float) -> np.ndarray:
        return self.shape_problem(p).full(y)

    def X(self, y: np.ndarray, p: float) -> float:
        """The neck radius X = sqrt(x_1^2 + z_1^2)."""
        return geometry.neck_radius(self.full(y, p))

    def gap(self, y: np.ndarray, p: float) -> float:
        """The contact gap x_1 (``contact_gap``); 0 on the held branch."""
        pr = self.shape_problem(p)
        return contact_gap(pr, pr.full(y))

    def outward_force(self, y: np.ndarray, p: float) -> float:
        """The outward force on i = 1 (``Problem.pair_force``): the hold ends when it turns positive."""
        if self.parameter == "F":
            pr = self.problem(0.0)
            return pr.pair_force(pr.full(y)) - p
        pr = self.problem(p)
        return pr.pair_force(pr.full(y))

    def labeller(self, full_space: bool, k: int = 6) -> Callable[[np.ndarray, float], dict]:
        """Stability in the symmetric unknowns (and the full space): stable / leading per point."""

        def label(y: np.ndarray, p: float) -> dict:
            pr = self.shape_problem(p)
            r = pr.full(y)
            sym = stability_of(pr, r, k=k)
            out = {"stable": sym.stable, "leading": sym.leading.real}
            if full_space:
                full = stability_of(Problem(pr.model, self.constraints.with_(symmetry="none")), r, k=k)
                out.update(stable_full=full.stable, leading_full=full.leading.real)
                # The symmetric subspace is invariant under J: its spectrum is part of the full one.
                # (The k eigenvalues nearest the shift can miss a positive one that the
                # symmetric computation found.)
                if not sym.stable and full.stable:
                    out.update(stable_full=False, leading_full=max(sym.leading.real, full.leading.real),
                               full_from_symmetric=True)
            return out

        return label


@dataclass
class Segment:
    """One branch segment on one set of constraints ('free' or 'held')."""

    kind: str
    family: RingChainFamily
    branch: Branch

    def r(self, i: int) -> np.ndarray:
        """The full state (N, 3) of point i."""
        return self.family.full(self.branch.states[i], self.branch.p[i])


@dataclass
class RingChainContinuation:
    """The continued branches of a ring chain in one parameter, with folds, contact and release."""

    parameter: str
    segments: list[Segment] = field(default_factory=list)
    folds: list[dict] = field(default_factory=list)
    contacts: list[dict] = field(default_factory=list)
    releases: list[dict] = field(default_factory=list)
    disagreements: list[dict] = field(default_factory=list)
    stats: dict = field(default_factory=dict)

    def summary(self) -> dict:
        strip = lambda d: {k: v for k, v in d.items() if k != "r"}  # noqa: E731
        return {"parameter": self.parameter, "folds": [strip(f) for f in self.folds],
                "contacts": [strip(c) for c in self.contacts], "releases": [strip(r) for r in self.releases],
                "symmetry_breaking": self.disagreements,
                "segments": [{"kind": s.kind, "points": len(s.branch), "status": s.branch.status,
                              "p_first": s.branch.p[0], "p_last": s.branch.p[-1]} for s in self.segments],
                "stats": self.stats}


def _hit_record(seg: Segment, h: Hit, parameter: str) -> dict:
    r = seg.family.full(h.y, h.p)
    return {parameter: h.p, "X": geometry.neck_radius(r), "r": r, "segment": seg.kind,
            "half_distance": geometry.half_distance(r)}


def _chord_point(corr: BorderedCorrector, ya: np.ndarray, pa: float, yb: np.ndarray, pb: float,
                 w: float) -> tuple[np.ndarray, float]:
    """The branch point whose projection on the chord a -> b is at fraction w (a short chord)."""
    dy, dp = yb - ya, pb - pa
    nrm = corr.norm(dy, dp)
    return _as_point(corr.solve(ya + w * dy, pa + w * dp, dy / nrm, dp / nrm))


def _as_point(res) -> tuple[np.ndarray, float]:
    return res.y, res.p


def _disagreements(seg: Segment, parameter: str, corr: BorderedCorrector | None = None,
                   labeller: Callable[[np.ndarray, float], dict] | None = None) -> list[dict]:
    """Where the symmetric and the full-space labels disagree (intervals of branch points).

    The symmetric subspace is invariant, so the only disagreement is a symmetry-breaking
    instability: stable in the symmetric unknowns, unstable in the full space.  With
    ``corr`` and ``labeller`` its onset inside the branch is located by Brent on the
    leading full-space rate along the chord between the two points (``onset``).
    """
    b = seg.branch
    labs = b.labels
    out: list[dict] = []
    cur: dict | None = None
    for i, lab in enumerate(labs):
        if not lab or "stable_full" not in lab:
            continue
        differ = bool(lab["stable"]) and not lab["stable_full"]
        if differ and cur is None:
            cur = {"segment": seg.kind, f"{parameter}_from": b.p[i], "X_from": b.observable[i],
                   "kind": "symmetry-breaking instability", "leading_full": lab["leading_full"],
                   "onset_between": [b.p[i - 1], b.p[i]] if i > 0 else None, "onset": None}
            prev = labs[i - 1] if i > 0 else None
            if corr is not None and labeller is not None and prev and prev.get("stable_full"):
                ya, pa, yb, pb = b.states[i - 1], b.p[i - 1], b.states[i], b.p[i]
                if ya is not None and yb is not None:
                    def g(w: float, ya=ya, pa=pa, yb=yb, pb=pb) -> float:
                        return labeller(*_chord_point(corr, ya, pa, yb, pb, w))["leading_full"]

                    try:
                        w = _root(g, 0.0, 1.0, prev["leading_full"], lab["leading_full"], 1e-6)
                        y_o, p_o = _chord_point(corr, ya, pa, yb, pb, w)
                        cur["onset"] = {parameter: p_o, "X": seg.family.X(y_o, p_o)}
                    except (SolverError, ValueError):
                        pass
        if cur is not None and (not differ or i == len(labs) - 1):
            j = i if differ else i - 1
            cur[f"{parameter}_to"], cur["X_to"] = b.p[j], b.observable[j]
            out.append(cur)
            cur = None
    return out


def _held_start(fam: RingChainFamily, corr: BorderedCorrector, y: np.ndarray, p: float, delta: float,
                parameter: str, tries: int = 8) -> tuple[tuple[np.ndarray, float], dict | None]:
    """At the start of a held segment: the tangent oriented into the held region, and the release.

    The release threshold (outward force = 0) lies at or next to the contact point; it is
    bracketed along the held branch by +/- delta (doubled until the sign changes) and
    located by Brent.  Returns (tangent, release record or None).
    """
    t = corr.tangent(y, p, direction=1)
    arc = _Arc(corr, y, p, t)
    f = lambda s: fam.outward_force(*arc.point(s))  # noqa: E731
    f0 = f(0.0)
    rec = None
    fp = fm = f0
    for _ in range(tries):
        try:
            fp, fm = f(delta), f(-delta)
        except SolverError:
            break
        if fp * fm < 0 or f0 == 0.0:
            s_r = _root(f, -delta, delta, fm, fp, 1e-14) if f0 != 0.0 else 0.0
            y_r, p_r = arc.point(s_r)
            r = fam.full(y_r, p_r)
            rec = {parameter: p_r, "X": geometry.neck_radius(r), "r": r, "segment": "held",
                   "half_distance": geometry.half_distance(r), "outward_force": fam.outward_force(y_r, p_r),
                   "located": "on the held branch at the contact point"}
            break
        delta *= 2.0
    if fp > fm:  # orient into the held region (outward force decreasing)
        t = (-t[0], -t[1])
    return t, rec


def _free_start(fam: RingChainFamily, corr: BorderedCorrector, y: np.ndarray, p: float,
                delta: float) -> tuple[np.ndarray, float]:
    """At the start of a free segment (just released): the tangent oriented into x_1 > 0."""
    t = corr.tangent(y, p, direction=1)
    arc = _Arc(corr, y, p, t)
    try:
        up = fam.gap(*arc.point(delta))
    except SolverError:
        up = -1.0
    return t if up > 0 else (-t[0], -t[1])


def continue_ringchain(
    model: RingChain,
    parameter: str,
    start: SteadyState,
    *,
    ds: float = 0.02,
    ds_min: float = 1e-7,
    ds_max: float = 0.2,
    p_range: tuple[float, float] | None = None,
    max_steps: int = 400,
    direction: int = +1,
    full_space: bool = False,
    contact: bool = True,
    max_segments: int = 3,
    labels: bool = True,
    ftol: float = 1e-10,
    approach_tol: float = 1e-2,
    k: int = 6,
    locate_onsets: bool = True,
) -> RingChainContinuation:
    """Continue the steady states of ``model`` in ``parameter`` from ``start`` (free or held).

    ``p_range`` defaults to F in [0, 4 force_scale], phi0 in [-pi, pi], P and K' in [0, 10 x].

    G = Problem.rhs at model.with_(parameter=p) in ``start``'s constraints (default:
    the symmetric unknowns), J = Problem.jac_matrix.  Every point is labelled with
    the symmetric-subspace stability (and the full space with ``full_space``) from the
    ``k`` eigenvalues nearest the shift of ``stability`` (k = 2 can miss a positive one
    farther from the shift than two negative ones).  Where the symmetric state is stable but
    the full space is not (a symmetry-breaking instability) the interval is reported, and
    with ``locate_onsets`` its onset is located on the branch (Brent on the leading rate).

    With ``contact``: the free segment ends where the contact gap x_1 reaches 0
    (located by Brent), and a held segment (``Constraints(hold=True)``) continues
    from there into the held region.  At that point the held branch's release
    threshold (outward force on the held particle = 0, ``Problem.pair_force``) is
    located too; it is the same point (the free state at X = 0 is the held state
    with zero outward force).  Further on, a release event ends the held segment and
    a free segment continues (up to ``max_segments``).  In the twist problem the
    pressure direction e_t flips when x_1 crosses the axis, so the free branch cannot
    be continued past X = 0 and the steps shrink as it approaches; when the step falls
    below ``ds_min`` with x_1 below ``approach_tol`` times its starting value the
    contact is taken as approached and located as the held branch's release point.
    """
    wall0 = time.perf_counter()
    p0 = float(getattr(start.model, parameter))
    if p_range is None:
        p_range = {"F": (0.0, 4.0 * model.force_scale), "phi0": (-math.pi, math.pi),
                   "P": (0.0, 10.0 * max(p0, model.P)), "K_prime": (0.0, 10.0 * max(p0, model.K))}[parameter]
    base = start.problem.constraints
    out = RingChainContinuation(parameter)
    kind = "held" if base.hold else "free"
    r, p = start.r, p0
    gap0 = None
    pending_contact = None  # how the segment before a held one ended
    for _ in range(max_segments):
        c = base.with_(hold=kind == "held", fixed_X=None)
        fam = RingChainFamily(model.with_(**{parameter: p}), parameter, c)
        corr = fam.corrector(ftol=ftol)
        y = fam.problem(p).free(r)
        tangent0 = None
        if out.segments:  # a switch point: orient the new segment into its valid region
            y = corr.solve_at(y, p).y
            if kind == "held":
                tangent0, rel = _held_start(fam, corr, y, p, 0.1 * ds, parameter)
                if rel is not None:
                    out.releases.append(rel)
                    if pending_contact == "approached":
                        out.contacts.append({**rel, "segment": "free",
                                             "located": "approached; at the held branch's release point"})
            else:
                tangent0 = _free_start(fam, corr, y, p, 0.1 * ds)
        evs = []
        if contact:
            evs = [Event("release", fam.outward_force, True, +1) if kind == "held"
                   else Event("contact", fam.gap, True, -1)]
        br = pseudo_arclength(fam.G, fam.J, fam.Gp, y, p, ds=ds, ds_min=ds_min, ds_max=ds_max, p_range=p_range,
                              max_steps=max_steps, direction=direction, events=evs,
                              stability=fam.labeller(full_space, k) if labels else None, observable=fam.X,
                              corrector=corr, tangent0=tangent0)
        seg = Segment(kind, fam, br)
        out.segments.append(seg)
        for f_ in br.folds:
            out.folds.append({**_hit_record(seg, f_, parameter), "label": f_.label})
        for e in br.events:
            if e.kind == "contact":
                out.contacts.append({**_hit_record(seg, e, parameter), "located": "event on the free branch"})
            elif e.kind == "release":
                out.releases.append({**_hit_record(seg, e, parameter), "outward_force": e.value,
                                     "located": "event on the held branch"})
        if full_space and labels:
            out.disagreements += _disagreements(seg, parameter, corr if locate_onsets else None,
                                                fam.labeller(True, k))
        if not contact:
            break
        if kind == "free":
            gap0 = abs(fam.gap(br.states[0], br.p[0])) or gap0 or model.circle_radius
            approached = br.status == "ds_min" and 0 <= fam.gap(br.states[-1], br.p[-1]) <= approach_tol * gap0
            if br.status != "event:contact" and not approached:
                break
            pending_contact = "event" if br.status == "event:contact" else "approached"
            kind = "held"
        elif br.status == "event:release":
            kind = "free"
        else:
            break
        r, p = seg.r(len(br) - 1).copy(), br.p[-1]
        if kind == "held":  # the located contact: x_1 = 0 to the root's tolerance
            r[[0, model.N // 2], 0] = 0.0
            if model.twist:
                r[[0, model.N // 2], 2] = 0.0
    out.stats = {"wall": time.perf_counter() - wall0, "points": sum(len(s.branch) for s in out.segments),
                 "segments": [s.branch.stats for s in out.segments]}
    return out
