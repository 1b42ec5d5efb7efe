"""Continuation of a model's steady states in one parameter, with the contact rule and stability.

``continue_model`` applies the generic pseudo-arclength continuation (``solvers.palc``) to a
model (``Problem.rhs`` at model.with_(parameter=p), ``Problem.jac_matrix``) in the default
symmetric unknowns, labels every point with ``solvers.stability.label`` (symmetric,
optionally the full space) and follows the contact rule (``solvers.contacts``): on the
free branch the contact gap reaching 0 ends the segment (located), the continuation goes on
along the held branch (``Constraints(hold=True)``), and there the release threshold is the
event where the outward force on the held sites (``Model.release_force``) changes sign.
In the twist problem the free branch cannot cross the axis (e_t of Eq. 8 flips there);
its contact is then the held branch's release point (see ``continue_model``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..model.base import Model
from ..model.problem import Constraints, Problem, on_pattern
from ..solvers import contacts
from ..solvers.bordered import BorderedCorrector
from ..solvers.errors import SolverError
from ..solvers.palc import Arc, Branch, Event, Hit, pseudo_arclength, root
from ..solvers.stability import label as stability_label
from ..solvers.steady import SteadyState

PARAMETERS = ("F", "phi0", "P", "K_prime")
_NONNEGATIVE = ("F", "P", "K_prime")


class ModelFamily:
    """G(y, p) = S f(A y + b) of ``model.with_(parameter=p)`` under fixed ``constraints``.

    For p = phi0 the clamp positions (the pins b) move with p.  Where the model gives the
    exact dG/dp (``Model.dG_dp``: the forces are affine in p, as in F) G(y, p) = G(y, 0) +
    p dG/dp exactly, which also extends G to p < 0 so that the bound p = 0 is located like
    any event; other parameters use a central difference for dG/dp (one-sided at the bound
    0 of P, K').
    """

    def __init__(self, model: Model, parameter: str, constraints: Constraints) -> None:
        if parameter not in PARAMETERS:
            raise ValueError(f"parameter must be one of {PARAMETERS}, got {parameter!r}")
        self.model, self.parameter, self.constraints = model, parameter, constraints
        self._cache: dict[float, Problem] = {}
        self._ref: Problem | None = None
        d = model.dG_dp(parameter, model.initial_state())
        self.affine = d is not None
        self._dGdp = self.ref.reduce(d) if self.affine else None

    @property
    def ref(self) -> Problem:
        """The problem at the model's own parameter value (built on first use: a family made only to
        evaluate G elsewhere, e.g. at a difference step of a second parameter, never needs it)."""
        if self._ref is None:
            self._ref = self.problem(getattr(self.model, self.parameter))
        return self._ref

    @property
    def n(self) -> int:
        """The number of unknowns."""
        return self.ref.dofs.n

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
        if self.affine:  # also defined for p < 0 (to locate the bound p = 0)
            return self.problem(0.0).rhs(y) + p * self._dGdp
        return self.problem(p).rhs(y)

    def J(self, y: np.ndarray, p: float) -> sp.csc_matrix:
        """dG/dy on the problem's pattern (its index arrays shared, not copied: the pattern never changes)."""
        pr = self.shape_problem(p)
        return on_pattern(pr.pattern, pr.jac(y))

    def Gp(self, y: np.ndarray, p: float) -> np.ndarray:
        if self.affine:
            return self._dGdp
        h = 1e-6 * max(abs(p), self.p_scale)
        if self.parameter in _NONNEGATIVE and p - h < 0:
            g0, g1, g2 = self.G(y, p), self.G(y, p + h), self.G(y, p + 2 * h)
            return (-3.0 * g0 + 4.0 * g1 - g2) / (2.0 * h)
        return (self.G(y, p + h) - self.G(y, p - h)) / (2.0 * h)

    @property
    def p_scale(self) -> float:
        return self.model.parameter_scale(self.parameter)

    def corrector(self, ftol: float = 1e-10, max_iters: int = 8) -> BorderedCorrector:
        m = self.model
        return BorderedCorrector(
            self.G,
            self.J,
            self.n,
            self.Gp,
            y_scale=m.length_scale,
            p_scale=self.p_scale,
            f_scale=m.force_scale,
            ftol=ftol,
            max_iters=max_iters,
        )

    def shape_problem(self, p: float) -> Problem:
        """The problem whose map y -> r and Jacobian hold at p (an affine parameter changes neither)."""
        return self.problem(0.0 if self.affine else p)

    def full(self, y: np.ndarray, p: float) -> np.ndarray:
        return self.shape_problem(p).full(y)

    def X(self, y: np.ndarray, p: float) -> float:
        """The neck radius (``Model.neck_radius``)."""
        return self.model.neck_radius(self.full(y, p))

    def gap(self, y: np.ndarray, p: float) -> float:
        """The contact gap (``Model.contact_gap``); 0 on the held branch."""
        return self.model.contact_gap(self.full(y, p))

    def outward_force(self, y: np.ndarray, p: float) -> float:
        """The outward force on the held sites (``Model.release_force``): the hold ends when it turns positive."""
        pr = self._cache.get(float(p))  # a Problem at p only if one exists: the force needs just the model at p
        m = pr.model if pr is not None else self.model.with_(**{self.parameter: float(p)})
        return m.release_force(self.full(y, p))

    def labeller(self, full_space: bool, k: int = 6, track: bool = True) -> Callable[[np.ndarray, float], dict]:
        """``solvers.stability.label`` per point (symmetric unknowns, and the full space by sectors).

        Each label warm-starts from the previous one (a continuation labels nearby points in order).
        """
        last: list = [None]

        def label(y: np.ndarray, p: float) -> dict:
            pr = self.shape_problem(p)
            last[0] = stability_label(pr, pr.full(y), full_space=full_space, k=k, warm=last[0], track=track)
            return last[0].as_dict()

        return label


@dataclass
class Segment:
    """One branch segment on one set of constraints ('free' or 'held')."""

    kind: str
    family: ModelFamily
    branch: Branch

    def r(self, i: int) -> np.ndarray:
        """The full state (N, 3) of point i."""
        return self.family.full(self.branch.states[i], self.branch.p[i])


@dataclass
class Continuation:
    """The continued branches of a model in one parameter, with folds, contact and release."""

    parameter: str
    segments: list[Segment] = field(default_factory=list)
    folds: list[dict] = field(default_factory=list)
    contacts: list[dict] = field(default_factory=list)
    releases: list[dict] = field(default_factory=list)
    disagreements: list[dict] = field(default_factory=list)
    stats: dict = field(default_factory=dict)

    def summary(self) -> dict:
        strip = lambda d: {k: v for k, v in d.items() if k != "r"}  # noqa: E731
        return {
            "parameter": self.parameter,
            "folds": [strip(f) for f in self.folds],
            "contacts": [strip(c) for c in self.contacts],
            "releases": [strip(r) for r in self.releases],
            "symmetry_breaking": self.disagreements,
            "segments": [
                {
                    "kind": s.kind,
                    "points": len(s.branch),
                    "status": s.branch.status,
                    "p_first": s.branch.p[0],
                    "p_last": s.branch.p[-1],
                }
                for s in self.segments
            ],
            "stats": self.stats,
        }


def _hit_record(seg: Segment, h: Hit, parameter: str) -> dict:
    r = seg.family.full(h.y, h.p)
    m = seg.family.model
    return {parameter: h.p, "X": m.neck_radius(r), "r": r, "segment": seg.kind, "half_distance": m.half_distance(r)}


def _chord_point(
    corr: BorderedCorrector, ya: np.ndarray, pa: float, yb: np.ndarray, pb: float, w: float
) -> tuple[np.ndarray, float]:
    """The branch point whose projection on the chord a -> b is at fraction w (a short chord)."""
    dy, dp = yb - ya, pb - pa
    nrm = corr.norm(dy, dp)
    return _as_point(corr.solve(ya + w * dy, pa + w * dp, dy / nrm, dp / nrm))


def _as_point(res) -> tuple[np.ndarray, float]:
    return res.y, res.p


def _disagreements(
    seg: Segment,
    parameter: str,
    corr: BorderedCorrector | None = None,
    labeller: Callable[[np.ndarray, float], dict] | None = None,
) -> list[dict]:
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
            cur = {
                "segment": seg.kind,
                f"{parameter}_from": b.p[i],
                "X_from": b.observable[i],
                "kind": "symmetry-breaking instability",
                "leading_full": lab["leading_full"],
                "onset_between": [b.p[i - 1], b.p[i]] if i > 0 else None,
                "onset": None,
            }
            prev = labs[i - 1] if i > 0 else None
            if corr is not None and labeller is not None and prev and prev.get("stable_full"):
                ya, pa, yb, pb = b.states[i - 1], b.p[i - 1], b.states[i], b.p[i]
                if ya is not None and yb is not None and prev.get("leading_full") is None:  # carried over
                    prev = labeller(ya, pa)
                if ya is not None and yb is not None and lab.get("leading_full") is None:
                    lab = labeller(yb, pb)
                    cur["leading_full"] = lab["leading_full"]
                if ya is not None and yb is not None:

                    def g(w: float, ya=ya, pa=pa, yb=yb, pb=pb) -> float:
                        return labeller(*_chord_point(corr, ya, pa, yb, pb, w))["leading_full"]

                    try:
                        w = root(g, 0.0, 1.0, prev["leading_full"], lab["leading_full"], 1e-6)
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


def _held_start(
    fam: ModelFamily, corr: BorderedCorrector, y: np.ndarray, p: float, delta: float, parameter: str, tries: int = 8
) -> tuple[tuple[np.ndarray, float], dict | None]:
    """At the start of a held segment: the tangent oriented into the held region, and the release.

    The release threshold (outward force = 0) lies at or next to the contact point; it is
    bracketed along the held branch by +/- delta (doubled until the sign changes) and
    located by Brent.  Returns (tangent, release record or None).
    """
    t = corr.tangent(y, p, direction=1)
    arc = Arc(corr, y, p, t)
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
            s_r = root(f, -delta, delta, fm, fp, 1e-14) if f0 != 0.0 else 0.0
            y_r, p_r = arc.point(s_r)
            r = fam.full(y_r, p_r)
            rec = {
                parameter: p_r,
                "X": fam.model.neck_radius(r),
                "r": r,
                "segment": "held",
                "half_distance": fam.model.half_distance(r),
                "outward_force": fam.outward_force(y_r, p_r),
                "located": "on the held branch at the contact point",
            }
            break
        delta *= 2.0
    if fp > fm:  # orient into the held region (outward force decreasing)
        t = (-t[0], -t[1])
    return t, rec


def _free_start(
    fam: ModelFamily, corr: BorderedCorrector, y: np.ndarray, p: float, delta: float
) -> tuple[np.ndarray, float]:
    """At the start of a free segment (just released): the tangent oriented into x_1 > 0."""
    t = corr.tangent(y, p, direction=1)
    arc = Arc(corr, y, p, t)
    try:
        up = fam.gap(*arc.point(delta))
    except SolverError:
        up = -1.0
    return t if up > 0 else (-t[0], -t[1])


def continue_model(
    model: Model,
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
) -> Continuation:
    """Continue the steady states of ``model`` in ``parameter`` from ``start`` (free or held).

    ``p_range`` defaults to ``model.parameter_range(parameter)``.

    G = Problem.rhs at model.with_(parameter=p) in ``start``'s constraints (default:
    the symmetric unknowns), J = Problem.jac_matrix.  Every point is labelled with
    ``solvers.stability.label`` (the full space by sectors with ``full_space``) from the
    ``k`` eigenvalues nearest the shift (k = 2 can miss a positive one farther from the
    shift than two negative ones).  Where the symmetric state is stable but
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
        p_range = start.model.parameter_range(parameter)
    base = start.problem.constraints
    out = Continuation(parameter)
    kind = "held" if base.hold else "free"
    r, p = start.r, p0
    gap0 = None
    pending_contact = None  # how the segment before a held one ended
    for _ in range(max_segments):
        c = base.with_(hold=kind == "held", fixed_X=None)
        fam = ModelFamily(model.with_(**{parameter: p}), parameter, c)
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
                        out.contacts.append(
                            {**rel, "segment": "free", "located": "approached; at the held branch's release point"}
                        )
            else:
                tangent0 = _free_start(fam, corr, y, p, 0.1 * ds)
        evs = []
        if contact:
            evs = [
                Event("release", fam.outward_force, True, +1) if kind == "held" else Event("contact", fam.gap, True, -1)
            ]
        br = pseudo_arclength(
            fam.G,
            fam.J,
            fam.Gp,
            y,
            p,
            ds=ds,
            ds_min=ds_min,
            ds_max=ds_max,
            p_range=p_range,
            max_steps=max_steps,
            direction=direction,
            events=evs,
            stability=fam.labeller(full_space, k) if labels else None,
            hit_stability=fam.labeller(full_space, k, track=False) if labels else None,
            observable=fam.X,
            corrector=corr,
            tangent0=tangent0,
        )
        seg = Segment(kind, fam, br)
        out.segments.append(seg)
        for f_ in br.folds:
            out.folds.append({**_hit_record(seg, f_, parameter), "label": f_.label})
        for e in br.events:
            if e.kind == "contact":
                out.contacts.append({**_hit_record(seg, e, parameter), "located": "event on the free branch"})
            elif e.kind == "release":
                out.releases.append(
                    {**_hit_record(seg, e, parameter), "outward_force": e.value, "located": "event on the held branch"}
                )
        if full_space and labels:
            out.disagreements += _disagreements(
                seg, parameter, corr if locate_onsets else None, fam.labeller(True, k, track=False)
            )
        if not contact:
            break
        if kind == "free":
            gap0 = abs(fam.gap(br.states[0], br.p[0])) or gap0 or model.length_scale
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
        if kind == "held":  # the located contact: the held coordinates onto the axis exactly
            r = contacts.snap_onto_hold(model, base, r)
    out.stats = {
        "wall": time.perf_counter() - wall0,
        "points": sum(len(s.branch) for s in out.segments),
        "segments": [s.branch.stats for s in out.segments],
    }
    return out
