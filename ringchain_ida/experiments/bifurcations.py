"""Bifurcations of a model's symmetric steady states: branch points, branch switching, fold and branch-point curves.

The generic algorithms are ``solvers.bifurcation`` (extended systems, branch switching, codimension-one
curves); this module applies them to a ``Model`` through ``ModelFamily`` and ``Problem`` and never asks
which model it has.

* ``branch_points``: on a symmetric branch (``continue_model``) a symmetry-breaking bifurcation is where
  a sector's block of the full-space Jacobian (``Constraints(sector=...)``) is singular.  Each non-symmetric
  sector is scanned (bordered test function and sign(det)), every point is located by the extended
  system {G = 0, g(M_sector) = 0}, the points of all sectors at the same place are merged, and there the
  eigenvalue nearest 0 of *every* sector is computed: the ones that vanish are the point's sectors (two
  when two sectors are isospectral, as the twist's (-1, 1) and (-1, -1)); the symmetric one (1, 1) among
  them means the point is also a fold.  Each point is confirmed by a second method: Brent on the sector's
  leading eigenvalue along the branch (between the two branch points that bracket it); the two must agree
  to ``confirm_tol`` x the parameter's scale, else ``SolverError``.
* ``switch``: the bifurcating branch in the fixed space of the mode's isotropy (``isotropy_symmetry``:
  the subgroup of the symmetric space's group on which the sector's character is 1, e.g. "s2" for
  (-1, 1)), by ``solvers.bifurcation.switch_branch`` (sub/supercritical from the a2 fit) and the existing
  pseudo-arclength continuation, every point labelled by ``solvers.stability.label`` in the full space.
* ``TwoParameterFamily`` / ``fold_curve`` / ``branch_point_curve``: a fold or a branch point continued
  in a second parameter p2 (``continue_singular_curve``), the contact gap an event on the curve (where a
  fold reaches the contact boundary its hysteresis closes: a codimension-two point).  The constraints'
  reference state (``Constraints.clamp_ref``: the F = 0 steady state of ``model.reference_model()``,
  which the twist clamps) follows p2: at each p2 it is re-solved by Newton from the nearest one solved,
  so that "at each p2, the experiment on that p2's reference" is what the curve continues (the same
  experiment as a grid of one-parameter runs, each of which starts from its own reference).
* ``curve_at``: a curve evaluated at a given p2 by a fixed-p2 correction of its nearest point.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.optimize import brentq

from ..model.base import Model, ParameterError
from ..model.dofs import SYMMETRIES, full_jacobian
from ..model.problem import Constraints, Problem
from ..solvers.bifurcation import (
    BranchSwitch,
    CurveEvent,
    SingularCurve,
    continue_singular_curve,
    locate_singular,
    switch_branch,
)
from ..solvers.bordered import BorderedCorrector
from ..solvers.errors import SolverError
from ..solvers.palc import Event, pseudo_arclength
from ..solvers.stability import label as stability_label
from ..solvers.stability import rigid_modes, stability, zero_modes
from ..solvers.steady import SteadySolver
from .base import ExperimentResult, Table, no_progress, set_null
from .continuation import Continuation, ModelFamily, Segment, continue_model
from .states import start_state

CONFIRM_STAGE = "branch point confirmation"
VANISH = 1e-6  # a sector's eigenvalue vanishes at a located point if |lambda| <= VANISH x rate_scale
SAME_POINT = 1e-7  # points of two sectors are one point if their parameters agree to this x the parameter's scale


# --- sector blocks ---------------------------------------------------------------------------------


class SectorBlock:
    """M(y, p): the ``sector``'s block of the full-space Jacobian at the family's symmetric state (y, p).

    At a state invariant under the symmetry group the full-space Jacobian splits into one block per
    sector (``Constraints(sector=...)``); a symmetry-breaking bifurcation is where one of them is singular.
    """

    def __init__(self, family: ModelFamily, sector: tuple[int, int]) -> None:
        self.family, self.sector = family, tuple(sector)
        self.constraints = family.constraints.with_(sector=self.sector)
        self._problems: dict[float, Problem] = {}

    def problem(self, p: float) -> Problem:
        p = float(p)
        pr = self._problems.get(p)
        if pr is None:
            pr = Problem(self.family.problem(p).model, self.constraints)
            if len(self._problems) >= 8:
                self._problems.pop(next(iter(self._problems)))
            self._problems[p] = pr
        return pr

    def __call__(self, y: np.ndarray, p: float) -> sp.csc_matrix:
        return self.problem(p).jac_matrix_at(self.family.full(y, p))

    def dependence(self) -> sp.csr_matrix:
        """Which symmetric unknowns each row of M depends on, from the model's stencil (``neighbours``).

        Row i belongs to a site j; the forces on j (hence their derivatives) depend on the sites of
        j's stencil only, and those sites' coordinates on the symmetric unknowns ``col_of``.
        """
        sym = self.family.ref.dofs
        sec = self.problem(getattr(self.family.model, self.family.parameter)).dofs
        nbr = self.family.model.neighbours()  # (S, n_sites)
        sites = nbr[:, sec.rows // 3].T  # (m, S)
        cols = sym.col_of.reshape(-1, 3)[sites]  # (m, S, 3)
        rows = np.broadcast_to(np.arange(sec.n)[:, None, None], cols.shape)
        ok = cols >= 0
        return sp.csr_matrix((np.ones(ok.sum(), bool), (rows[ok], cols[ok])), shape=(sec.n, sym.n))

    def gradient(self, y: np.ndarray, p: float, v: np.ndarray, w: np.ndarray, step: float = 1e-6) -> np.ndarray:
        """d(w.M(y, p) v)/dy with v, w fixed: two Jacobians' rows instead of a coloured difference of M.

        With W = S^T w and V = A v (the sector's row selection and map, as full vectors), w.M v = W.J(r) V,
        and as D^2 f is symmetric its gradient in r is [d/de J(r + e V)]^T W (one central difference);
        r = A_sym y + b maps it to the symmetric unknowns (A_sym^T).  Only the sector's rows of J are
        computed (``_RowsTransposed``; W vanishes on the others), summed in the order of a full sparse
        J^T W, so the result is the full product's bit for bit.
        """
        pr = self.problem(p)
        d = pr.dofs
        r = self.family.full(y, p)
        V = d.A @ np.asarray(v, float)
        h = step * self.family.model.length_scale / max(float(np.max(np.abs(V))), 1e-300)
        plan = _RowsTransposed.of(pr.model, d.rows)
        if plan is None:  # a stencil with repeated sites: the full sparse product
            W = np.zeros(V.size)
            W[d.rows] = w
            rp, rm = r + h * V.reshape(r.shape), r - h * V.reshape(r.shape)
            dJ = full_jacobian(pr.model, rp) - full_jacobian(pr.model, rm)
            return self.family.ref.dofs.A.T @ (dJ.T @ W) / (2.0 * h)
        g = plan.difference_t(pr.model, r + h * V.reshape(r.shape), r - h * V.reshape(r.shape), w)
        return self.family.ref.dofs.A.T @ g / (2.0 * h)

    def mode_full(self, v: np.ndarray, p: float) -> np.ndarray:
        """A sector vector as a perturbation of the full state (n_sites, 3)."""
        dofs = self.problem(p).dofs
        return (dofs.A @ np.asarray(v, float)).reshape(dofs.N, 3)


class _RowsTransposed:
    """(J(r+) - J(r-))^T W for W supported on given rows of the full Jacobian, from those rows' blocks only.

    The terms are summed per column in increasing row order, as scipy's sparse J^T W sums them, which
    makes the result equal to the full sparse product bit for bit (entries of W off the rows are 0).
    Needs a stencil whose slots of a site are distinct sites (else ``of`` returns None).
    """

    _cache: dict[tuple, _RowsTransposed | None] = {}

    def __init__(self, nbr: np.ndarray, rows: np.ndarray) -> None:
        S = nbr.shape[0]
        order = np.sort(np.asarray(rows, np.int64))
        self.sites = np.unique(order // 3)
        j = np.searchsorted(self.sites, order // 3)  # each row's site among self.sites
        a = order % 3
        k, b = np.meshgrid(np.arange(S), np.arange(3), indexing="ij")
        k, b = k.ravel(), b.ravel()
        ns = self.sites.size
        # flat positions in jacobian_blocks(r, sites) (S, ns, 3, 3), rows ascending, then slots
        self.take = (k[None, :] * ns * 9 + j[:, None] * 9 + a[:, None] * 3 + b[None, :]).ravel()
        self.cols = (3 * nbr[k[None, :], self.sites[j][:, None]] + b[None, :]).ravel()
        self.w_at = np.repeat(np.argsort(np.asarray(rows, np.int64), kind="stable"), S * 3)
        self.n = 3 * nbr.shape[1]

    @classmethod
    def of(cls, model: Model, rows: np.ndarray) -> _RowsTransposed | None:
        key = (model.structure_key(), np.asarray(rows).tobytes())
        if key not in cls._cache:
            nbr = np.asarray(model.neighbours())
            s = np.sort(nbr, axis=0)
            distinct = bool(np.all(s[1:] != s[:-1])) if nbr.shape[0] > 1 else True
            if len(cls._cache) >= 16:
                cls._cache.pop(next(iter(cls._cache)))
            cls._cache[key] = cls(nbr, rows) if distinct else None
        return cls._cache[key]

    def difference_t(self, model: Model, r_plus: np.ndarray, r_minus: np.ndarray, w: np.ndarray) -> np.ndarray:
        """(J(r_plus) - J(r_minus))^T W with W = w on the rows (in the rows' given order), 0 elsewhere."""
        bp = model.jacobian_blocks(r_plus, self.sites).ravel()[self.take]
        bm = model.jacobian_blocks(r_minus, self.sites).ravel()[self.take]
        return np.bincount(self.cols, (bp - bm) * np.asarray(w, float)[self.w_at], minlength=self.n)


def _grad1(block: SectorBlock) -> Callable:
    """``SectorBlock.gradient`` in the signature of ``SingularityTest``'s ``grad`` (one parameter)."""
    return lambda y, ps, v, w: block.gradient(y, ps[0], v, w)


def isotropy_symmetry(model: Model, symmetry: str, sector: tuple[int, int]) -> str | None:
    """The symmetry (a name of ``model.symmetry_group``) whose group is the isotropy of ``sector``'s modes:
    the elements of ``symmetry``'s group on which the sector's character is 1.  None if the model has none."""
    _, group = model.symmetry_group(symmetry)
    keep = {ab for _, _, ab in group if sector[0] ** ab[0] * sector[1] ** ab[1] == 1}
    for name in SYMMETRIES:
        try:
            _, g = model.symmetry_group(name)
        except (ParameterError, ValueError):
            continue
        if {ab for _, _, ab in g} == keep:
            return name
    return None


# --- branch points ------------------------------------------------------------------------------


@dataclass
class BranchPoint:
    """A located symmetry-breaking singular point of a symmetric branch."""

    parameter: str
    p: float
    X: float
    sector: tuple[int, int]  # the sector it was located in (the first in the model's order)
    sectors: list[tuple[int, int]]  # every sector whose eigenvalue vanishes there
    eigenvalues: dict[tuple[int, int], float]  # per sector, the eigenvalue nearest 0 there
    at_fold: bool  # (1, 1) among the vanishing sectors: the point is also a fold of the branch
    y: np.ndarray  # the symmetric unknowns
    mode: np.ndarray  # the critical mode in the sector's unknowns (unit)
    mode_full: np.ndarray  # the same as a perturbation of the full state (n_sites, 3)
    segment: int  # index of the segment in the continuation
    index: int  # between branch points index and index + 1
    residual: float
    g: float
    confirmed_by: dict = field(default_factory=dict)
    family: ModelFamily | None = field(default=None, repr=False)
    bracket: tuple | None = field(default=None, repr=False)  # (ya, pa, yb, pb, sector block): for ``confirm``

    def summary(self) -> dict:
        p = self.parameter
        return {
            p: self.p,
            "X": self.X,
            "sector": list(self.sector),
            "sectors": [list(s) for s in self.sectors],
            "eigenvalues": {f"{s[0]:+d},{s[1]:+d}": lam for s, lam in self.eigenvalues.items()},
            "at_fold": self.at_fold,
            "segment": self.segment,
            "residual": self.residual,
            "confirmed_by": self.confirmed_by,
        }


def _nearest_zero(problem: Problem, r: np.ndarray, k: int) -> float:
    """The eigenvalue nearest 0 among the ``k`` leading ones (zero modes removed)."""
    ev = stability(problem, r, k).eigenvalues
    return float(ev[np.argmin(np.abs(ev))].real) if ev.size else math.nan


def _chord_point(corr: BorderedCorrector, ya, pa, yb, pb, w: float) -> tuple[np.ndarray, float]:
    dy, dp = yb - ya, pb - pa
    nrm = corr.norm(dy, dp)
    res = corr.solve(ya + w * dy, pa + w * dp, dy / nrm, dp / nrm, polish=2)
    return res.y, res.p


def leading_eigenvalue_root(
    fam: ModelFamily,
    block: SectorBlock,
    ya: np.ndarray,
    pa: float,
    yb: np.ndarray,
    pb: float,
    k: int = 6,
    xtol: float = 1e-13,
) -> tuple[float, dict]:
    """Brent on the sector's leading eigenvalue along the branch between (ya, pa) and (yb, pb).

    The branch between them is parametrised by the chord (points on the hyperplanes normal to it);
    returns the parameter where the leading eigenvalue crosses 0 and how it was found.
    """
    corr = fam.corrector()

    def lead(w: float) -> float:
        y, p = (ya, pa) if w == 0.0 else (yb, pb) if w == 1.0 else _chord_point(corr, ya, pa, yb, pb, w)
        return stability(block.problem(p), fam.full(y, p), k).leading.real

    la, lb = lead(0.0), lead(1.0)
    if not la * lb < 0:
        raise SolverError(
            CONFIRM_STAGE,
            None,
            f"the leading eigenvalue of sector {block.sector} does not change "
            f"sign between {pa:.10g} and {pb:.10g} ({la:.3e}, {lb:.3e})",
        )
    w, info = brentq(lead, 0.0, 1.0, xtol=xtol, rtol=4 * np.finfo(float).eps, full_output=True)
    _, p = _chord_point(corr, ya, pa, yb, pb, w)
    return float(p), {"evaluations": int(info.function_calls), "bracket": [pa, pb], "eigenvalues": [la, lb]}


def branch_points(
    cont: Continuation,
    sectors: Sequence[tuple[int, int]] | None = None,
    *,
    segments: str = "free",
    k: int = 6,
    confirm: bool = True,
    confirm_tol: float = 1e-6,
    first: bool = False,
) -> list[BranchPoint]:
    """Every symmetry-breaking singular point on the continuation's segments (``segments``: "free" or "all").

    ``sectors``: the sectors scanned (default every non-symmetric sector of the unknowns' symmetry).
    Sorted along the continuation.  With ``confirm`` each is checked by ``leading_eigenvalue_root``.
    ``first``: the points up to ``primary``'s only: the scan of one sector ends at the first located point
    not at a fold (several sectors are scanned whole, their points being merged by place), and the segments
    after it are not scanned; the whole scan if that finds no primary point (scanned again only if a sector's
    scan was cut short: else it was the whole scan).
    """
    out: list[BranchPoint] = []
    cut: list[bool] = []  # a sector's scan ended early (``_segment_branch_points``' stop)
    for si, seg in enumerate(cont.segments):
        if segments == "free" and seg.kind != "free":
            continue
        out += _segment_branch_points(cont.parameter, si, seg, sectors, k, confirm, confirm_tol, cut if first else None)
        if first and primary(out) is not None:
            return out
    if cut:
        return branch_points(cont, sectors, segments=segments, k=k, confirm=confirm, confirm_tol=confirm_tol)
    return out


def _segment_branch_points(
    parameter: str, si: int, seg: Segment, sectors, k: int, confirm: bool, confirm_tol: float, cut: list | None = None
) -> list[BranchPoint]:
    """The branch points of one segment; ``cut`` (a list): scan one sector only up to its first point not at
    a fold (``branch_points(first=True)``), appending True to ``cut`` where that ended a scan early."""
    fam, b = seg.family, seg.branch
    m = fam.model
    states, ps = b.states, b.p
    if len(ps) < 2 or any(s is None for s in states):
        return []
    c = fam.constraints
    all_sectors = m.sectors(c.symmetry)
    scan = [s for s in (sectors or all_sectors) if tuple(s) != (1, 1)]
    scale = m.parameter_scale(parameter)
    found: list[tuple[Any, tuple[int, int], SectorBlock]] = []
    stop = None
    if cut is not None and len(scan) == 1:  # a point whose symmetric eigenvalue does not vanish: not at a fold

        def stop(q) -> bool:
            if not math.isfinite(q.p):
                return False
            sym = Problem(fam.problem(q.p).model, c.with_(sector=(1, 1)))
            ends = not abs(_nearest_zero(sym, fam.full(q.y, q.p), k)) <= VANISH * m.rate_scale
            if ends:
                cut.append(True)
            return ends

    for sec in scan:
        block = SectorBlock(fam, tuple(sec))
        pts = locate_singular(
            fam.G,
            fam.J,
            fam.Gp,
            states,
            ps,
            M=block,
            grad=_grad1(block),
            y_scale=m.length_scale,
            p_scale=scale,
            f_scale=m.force_scale,
            ftol=1e-10,
            stop=stop,
        )
        for q in pts:
            if not math.isfinite(q.p):
                raise SolverError(
                    "branch point (extended system)",
                    None,
                    f"sector {sec} between {ps[q.index]:.6g} and {ps[q.index + 1]:.6g}: {q.stats.get('error')}",
                )
            found.append((q, tuple(sec), block))
    found.sort(key=lambda e: (e[0].index, e[0].p))
    groups: list[list] = []
    for e in found:
        for g in groups:
            if abs(g[0][0].p - e[0].p) <= SAME_POINT * scale and abs(g[0][0].index - e[0].index) <= 1:
                g.append(e)
                break
        else:
            groups.append([e])
    out = []
    for g in groups:
        q, sec, block = min(g, key=lambda e: all_sectors.index(e[1]))
        r = fam.full(q.y, q.p)
        pr = fam.problem(q.p)
        lam = {s: _nearest_zero(Problem(pr.model, c.with_(sector=s)), r, k) for s in all_sectors}
        vanish = [s for s in all_sectors if abs(lam[s]) <= VANISH * m.rate_scale]
        v = q.v / np.linalg.norm(q.v)
        bp = BranchPoint(
            parameter,
            float(q.p),
            fam.X(q.y, q.p),
            sec,
            vanish,
            lam,
            (1, 1) in vanish,
            q.y.copy(),
            v,
            block.mode_full(v, q.p),
            si,
            q.index,
            q.residual,
            q.g,
            family=fam,
            bracket=(states[q.index], ps[q.index], states[q.index + 1], ps[q.index + 1], block),
        )
        if sec not in vanish:
            raise SolverError(
                CONFIRM_STAGE,
                None,
                f"located in sector {sec} at {parameter} = {q.p:.10g}, but its "
                f"eigenvalue nearest 0 there is {lam[sec]:.3e} (rate scale {m.rate_scale:.3e})",
            )
        if confirm:
            confirm_point(bp, k, confirm_tol)
        out.append(bp)
    return out


def confirm_point(bp: BranchPoint, k: int = 6, confirm_tol: float = 1e-6) -> None:
    """``bp.confirmed_by``: ``leading_eigenvalue_root`` between the two branch points that bracket ``bp``;
    SolverError if it and the extended system differ by more than ``confirm_tol`` x the parameter's scale."""
    ya, pa, yb, pb, block = bp.bracket
    parameter, scale = bp.parameter, bp.family.model.parameter_scale(bp.parameter)
    p_e, info = leading_eigenvalue_root(bp.family, block, ya, pa, yb, pb, k)
    diff = p_e - bp.p
    bp.confirmed_by = {
        "method": f"Brent on the leading eigenvalue of sector {bp.sector} along the branch",
        parameter: p_e,
        "difference": diff,
        **info,
    }
    if not abs(diff) <= confirm_tol * scale:
        raise SolverError(
            CONFIRM_STAGE,
            None,
            f"extended system {parameter} = {bp.p:.12g}, leading "
            f"eigenvalue {p_e:.12g}: they differ by {diff:.2e} > {confirm_tol:g} x {scale:g}",
        )


def primary(points: Sequence[BranchPoint]) -> BranchPoint | None:
    """The first branch point along the continuation that is not also a fold."""
    for bp in points:
        if not bp.at_fold:
            return bp
    return None


# --- branch switching ------------------------------------------------------------------------------


@dataclass
class Switch:
    """The bifurcating branch at a branch point, in the fixed space of the mode's isotropy."""

    point: BranchPoint
    sector: tuple[int, int]
    symmetry: str
    result: BranchSwitch
    family: ModelFamily
    folds: list[dict] = field(default_factory=list)
    contacts: list[dict] = field(default_factory=list)
    returns: list[dict] = field(default_factory=list)  # where a half came back to the branch point
    stats: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        return self.result.label

    def summary(self) -> dict:
        r = self.result
        m = self.family.model
        scaled = r.a2 * self.family.n * m.length_scale**2 / m.parameter_scale(self.point.parameter)
        return {
            "sector": list(self.sector),
            "symmetry": self.symmetry,
            "bifurcation": r.label,
            "a2": r.a2,
            "a2_scaled": scaled,
            "a2_sides": {str(k): v for k, v in r.a2_sides.items()},
            "a2_normal_form": r.a2_normal_form,
            "coefficients": [float(x) for x in r.coeffs],
            "critical_eigenvalue": {str(k): v for k, v in r.critical_eigenvalue.items()},
            "unstable_side": r.unstable_side,
            "message": r.message,
            "folds": self.folds,
            "contacts": self.contacts,
            "returns": self.returns,
            "branches": {str(s): {"points": len(b), "status": b.status} for s, b in r.branches.items()},
            "stats": {k: v for k, v in self.stats.items() if k != "wall"},  # the wall time: time_switch_* in stats
        }


def switch(
    bp: BranchPoint,
    sector: tuple[int, int] | None = None,
    *,
    max_steps: int = 80,
    ds: float = 0.02,
    ds_max: float = 0.05,
    p_range: tuple[float, float] | None = None,
    k: int = 6,
    stop_at_return: bool = True,
) -> Switch:
    """Switch onto the branch bifurcating at ``bp`` along its mode in ``sector`` (default ``bp.sector``).

    The larger space is the fixed space of the mode's isotropy (``isotropy_symmetry``), where the kernel
    at the point is one-dimensional even when two sectors are isospectral.  Both halves are continued
    (``max_steps`` each) with the full-space label of ``solvers.stability.label`` per point, folds
    located, and the model's contact gap an event (a contact only where the neck radius vanishes there).
    ``stop_at_return``: a half (amplitude s = v.(y - y*) of one sign at its start) ends where s crosses 0
    towards that sign again: it came back through the branch point from the other side, so the
    bifurcating branch is a closed loop through the point (its first crossing, the other way, is ignored).
    """
    wall0 = time.perf_counter()
    fam = bp.family
    m = fam.model
    parameter = bp.parameter
    sec = tuple(sector or bp.sector)
    if sec not in bp.sectors:
        raise ValueError(f"sector {sec} does not vanish at the branch point (its sectors: {bp.sectors})")
    sym = isotropy_symmetry(m, fam.constraints.symmetry, sec)
    if sym is None:
        raise ValueError(f"the model has no symmetry with the isotropy group of sector {sec}")
    big = ModelFamily(m.with_(**{parameter: bp.p}), parameter, fam.constraints.with_(symmetry=sym, sector=(1, 1)))
    pr = big.problem(bp.p)
    r = fam.full(bp.y, bp.p)
    block = SectorBlock(fam, sec)
    y_star = pr.free(r)
    v = pr.free(block.mode_full(bp.mode, bp.p))
    zero = zero_modes(big.J(y_star, bp.p), rigid_modes(pr, r))
    if zero:
        raise ValueError(f"the space {sym!r} keeps the zero mode(s) {zero}: pin them to switch branches there")

    def labeller(warm: bool) -> Callable[[np.ndarray, float], dict]:
        """The full-space label per point; ``warm``: each from the previous one (along a half, in order:
        the same verdicts, eigen-solves only where a tracked determinant may have changed sign)."""
        last: list = [None]

        def lab(y: np.ndarray, p: float) -> dict:
            q = big.shape_problem(p)
            L = stability_label(q, q.full(y), full_space=True, k=k, warm=last[0])
            if warm:
                last[0] = L
            return {
                "stable": bool(L.stable_full),
                "leading": L.leading_full,
                "stable_in_space": L.stable,
                "leading_in_space": L.leading,
                "sectors": [list(s) for s in L.sectors],
            }

        return lab

    a = 1e-2 * m.length_scale  # the amplitude of the first points (switch_branch's default)
    lo, hi = p_range or m.parameter_range(parameter)
    corr = big.corrector()
    res = switch_branch(
        big.G,
        big.J,
        big.Gp,
        y_star,
        bp.p,
        v,
        amplitude=a,
        y_scale=m.length_scale,
        p_scale=m.parameter_scale(parameter),
        f_scale=m.force_scale,
        stability=labeller(warm=False),  # the symmetric branch on both sides: computed labels
    )
    v_unit = res.v

    def amplitude(y: np.ndarray, p: float) -> float:
        return float(v_unit @ (y - y_star))

    for sgn in (-1, 1):  # each half from its point at amplitude 2 a, away from the branch point
        events = [Event("contact", big.gap, False, 0)]
        if stop_at_return:  # the amplitude crossing 0 towards this half's side: back through the point
            events.append(Event("return", amplitude, True, sgn))
        _, p0, y0 = res.points[3] if sgn > 0 else res.points[0]
        res.branches[sgn] = pseudo_arclength(
            big.G,
            big.J,
            big.Gp,
            y0,
            p0,
            ds=ds,
            ds_min=1e-7,
            ds_max=ds_max,
            p_range=(lo, hi),
            max_steps=max_steps,
            events=events,
            stability=labeller(warm=True),
            observable=amplitude,
            corrector=corr,
            tangent0=(sgn * v_unit, 0.0),
        )
    out = Switch(bp, sec, sym, res, big)
    tiny = 1e-8 * m.length_scale
    for side, br in res.branches.items():
        for h in br.folds:
            out.folds.append(
                {
                    "side": side,
                    parameter: h.p,
                    "X": big.X(h.y, h.p),
                    "stable": None if h.label is None else h.label["stable"],
                }
            )
        for e in br.events:
            X = big.X(e.y, e.p)
            if e.kind == "contact" and X <= tiny:
                out.contacts.append({"side": side, parameter: e.p, "X": X})
            elif e.kind == "return":
                out.returns.append({"side": side, parameter: e.p, "X": X})
    out.stats = {"wall": time.perf_counter() - wall0, "n": big.n, "points": sum(len(b) for b in res.branches.values())}
    return out


# --- curves in two parameters ------------------------------------------------------------------------


def _reference_constraints(base: Model) -> Constraints:
    """The unknowns ``states.reference_state`` solves the reference in (quarter where the model allows)."""
    try:
        base.symmetry_group("quarter")
        return Constraints(symmetry="quarter")
    except ValueError:
        return Constraints(symmetry="half")


def _uses_reference(model: Model, c: Constraints) -> bool:
    """Whether the model's pins depend on the constraints' reference state (the twist clamps do)."""
    ref = np.asarray(c.clamp_ref, float)
    _, a = model.pins(c)
    _, b = model.pins(c.with_(clamp_ref=ref + 1.0))
    return not np.array_equal(a, b)


class TwoParameterFamily:
    """G(y, p1, p2) = ``ModelFamily(model.with_(p2=p2), p1, constraints)``.G(y, p1), the reference followed.

    If the constraints have a reference state (``clamp_ref``), it is the F = 0 steady state of
    ``model.with_(p2=p2).reference_model()``, re-solved at each p2 by Newton from the nearest one
    solved (so the twist clamps follow K').  Caches are bounded.
    """

    def __init__(
        self,
        model: Model,
        p1: str,
        p2: str,
        constraints: Constraints,
        solver: SteadySolver | None = None,
        cache: int = 24,
    ) -> None:
        self.model, self.p1, self.p2, self.constraints = model, p1, p2, constraints
        self.solver = solver or SteadySolver()
        self.cache = int(cache)
        self._fams: dict[float, ModelFamily] = {}
        self._refs: dict[float, np.ndarray] = {}
        self._blocks: dict[tuple, SectorBlock] = {}
        if constraints.clamp_ref is not None:
            self._refs[float(getattr(model, p2))] = np.asarray(constraints.clamp_ref, float)
        self.follows = constraints.clamp_ref is not None and _uses_reference(model, constraints)
        self.counts = {"references": 0}

    def _put(self, d: dict, key, value) -> None:
        if len(d) >= self.cache:
            d.pop(next(iter(d)))
        d[key] = value

    def reference(self, q: float) -> np.ndarray:
        q = float(q)
        if not self.follows:
            return self.constraints.clamp_ref
        r = self._refs.get(q)
        if r is None:
            near = min(self._refs, key=lambda x: abs(x - q))
            base = self.model.with_(**{self.p2: q}).reference_model()
            st = self.solver.polish_only(base, self._refs[near], _reference_constraints(base))
            r = st.r
            self.counts["references"] += 1
            self._put(self._refs, q, r)
        return r

    def family(self, q: float) -> ModelFamily:
        q = float(q)
        f = self._fams.get(q)
        if f is None:
            c = self.constraints
            if c.clamp_ref is not None:
                c = c.with_(clamp_ref=self.reference(q))
            f = ModelFamily(self.model.with_(**{self.p2: q}), self.p1, c)
            self._put(self._fams, q, f)
        return f

    def G(self, y: np.ndarray, a: float, b: float) -> np.ndarray:
        return self.family(b).G(y, a)

    def J(self, y: np.ndarray, a: float, b: float):
        return self.family(b).J(y, a)

    def gap(self, y: np.ndarray, a: float, b: float) -> float:
        return self.family(b).gap(y, a)

    def X(self, y: np.ndarray, a: float, b: float) -> float:
        return self.family(b).X(y, a)

    def full(self, y: np.ndarray, a: float, b: float) -> np.ndarray:
        return self.family(b).full(y, a)

    def sector(self, sector: tuple[int, int]) -> Callable:
        """M(y, p1, p2): the sector block at (y, p1) of the family at p2."""

        def M(y: np.ndarray, a: float, b: float):
            return self._block(b, sector)(y, a)

        return M

    def _block(self, b: float, sector: tuple[int, int]) -> SectorBlock:
        key = (float(b), tuple(sector))
        blk = self._blocks.get(key)
        if blk is None:
            blk = SectorBlock(self.family(b), sector)
            self._put(self._blocks, key, blk)
        return blk

    def sector_gradient(self, sector: tuple[int, int]) -> Callable:
        """d(w.M v)/dy of ``sector``'s block (``SectorBlock.gradient``) as ``SingularityTest``'s ``grad``."""
        return lambda y, ps, v, w: self._block(ps[1], sector).gradient(y, ps[0], v, w)

    def dependence(self, sector: tuple[int, int]) -> sp.csr_matrix:
        return SectorBlock(self.family(getattr(self.model, self.p2)), sector).dependence()


@dataclass
class Curve:
    """A continued fold or branch-point curve in (p1, p2), with its family and the settings to re-correct."""

    kind: str  # "fold" or "branch point"
    family: TwoParameterFamily
    curve: SingularCurve
    sector: tuple[int, int] | None
    options: dict

    @property
    def p1(self) -> np.ndarray:
        return self.curve.p1

    @property
    def p2(self) -> np.ndarray:
        return self.curve.p2

    def X(self) -> np.ndarray:
        return np.array([self.family.X(y, a, b) for y, a, b in zip(self.curve.states, self.p1, self.p2, strict=True)])


def _curve(
    fam: TwoParameterFamily,
    kind: str,
    y0: np.ndarray,
    a0: float,
    b0: float,
    sector,
    *,
    p1_range,
    p2_range,
    direction: int = 1,
    ds: float = 0.05,
    ds_max: float = 0.2,
    max_steps: int = 400,
    contact: bool = True,
    cusp: bool = False,
    ftol: float = 1e-10,
) -> Curve:
    m = fam.model
    opts = dict(
        p1_range=tuple(p1_range),
        p2_range=tuple(p2_range),
        y_scale=m.length_scale,
        p_scale=(m.parameter_scale(fam.p1), m.parameter_scale(fam.p2)),
        f_scale=m.force_scale,
        ftol=ftol,
    )
    if sector is not None:
        opts.update(M=fam.sector(sector), grad=fam.sector_gradient(sector))
    evs = [CurveEvent("contact", fam.gap, terminal=True, direction=-1)] if contact else []
    cv = continue_singular_curve(
        fam.G,
        fam.J,
        None,
        y0,
        a0,
        b0,
        ds=ds,
        ds_max=ds_max,
        max_steps=max_steps,
        direction=direction,
        events=evs,
        cusp=cusp and sector is None,
        **opts,
    )
    return Curve(kind, fam, cv, sector, opts)


def fold_curve(fam: TwoParameterFamily, y0: np.ndarray, p1: float, p2: float, **kw) -> Curve:
    """The fold through (y0, p1) at p2 continued in (p1, p2) (M = J); the contact gap a terminal event."""
    return _curve(fam, "fold", y0, p1, p2, None, **kw)


def branch_point_curve(
    fam: TwoParameterFamily, y0: np.ndarray, p1: float, p2: float, sector: tuple[int, int], **kw
) -> Curve:
    """The branch point of ``sector`` through (y0, p1) at p2 continued in (p1, p2) (M = the sector block)."""
    return _curve(fam, "branch point", y0, p1, p2, tuple(sector), **kw)


def curve_at(cv: Curve, q: float) -> tuple[float, np.ndarray] | None:
    """(p1, y) on the curve at p2 = q: the nearest curve point corrected at fixed p2 (None if q is off it)."""
    c = cv.curve
    if not len(c) or not (c.p2.min() - 1e-12 * abs(q) <= q <= c.p2.max() + 1e-12 * abs(q)):
        return None
    i = int(np.argmin(np.abs(c.p2 - q)))
    o = {k: v for k, v in cv.options.items()}
    one = continue_singular_curve(
        cv.family.G, cv.family.J, None, c.states[i], float(c.p1[i]), float(q), max_steps=0, **o
    )
    if not len(one):
        return None
    return float(one.p1[0]), one.states[0]


# --- studies (the panel kinds ``branch_point`` and ``fold_curve``) ------------------------------------


def _start(
    model: Model,
    parameter: str,
    solver: SteadySolver,
    symmetry: str,
    p_max: float | None,
    *,
    ds_max: float,
    labels: bool,
    full_space: bool = False,
    until: Callable[[Continuation], bool] | None = None,
) -> tuple[Continuation, Constraints, float]:
    """The continuation in ``parameter`` from 0 (the experiments' start state), as ``continuation_study``.

    ``until``: the first segment alone is kept if ``until(it)`` holds, else all are continued.  A segment does
    not depend on how many follow it, so what ``until`` found on the first is what the whole continuation
    has first (its first fold, its first branch point: the held segment after the contact is then skipped).
    """
    r0, c = start_state(model, solver, symmetry)
    m0 = model.with_(**{parameter: 0.0})
    st = solver.solve(m0, r0, c)
    hi = float(p_max or model.parameter_range(parameter)[1])
    kw = dict(
        p_range=(0.0, hi),
        ds_max=ds_max,
        labels=labels,
        full_space=full_space,
        ftol=solver.options.tol,
        locate_onsets=False,
    )
    if until is not None:
        first = continue_model(m0, parameter, st, max_segments=1, **kw)
        if until(first):
            return first, c, hi
    return continue_model(m0, parameter, st, **kw), c, hi


def _sector_key(s: Sequence[int]) -> str:
    return f"{int(s[0]):+d},{int(s[1]):+d}"


def branch_point_study(
    model: Model,
    parameter: str,
    solver: SteadySolver,
    symmetry: str,
    *,
    p_max: float | None = None,
    ds_max: float = 0.05,
    full_space: bool = False,
    sectors: Sequence[tuple[int, int]] | None = None,
    switch_branches: bool = True,
    switch_sectors: str = "first",
    switch_steps: int = 80,
    switch_ds_max: float = 0.05,
    stop_at_return: bool = True,
    confirm_tol: float = 1e-6,
) -> ExperimentResult:
    """The symmetric branch from ``parameter`` = 0, its symmetry-breaking branch points and the bifurcating
    branch at the first one (``branch_points``, ``switch``).

    Results: ``branch_point_<parameter>``, ``branch_point_X``, ``branch_point_sector`` (located in),
    ``branch_point_sectors`` (every sector vanishing there), ``branch_point_eigenvalues``,
    ``branch_point_confirmed_by`` (the second method and the difference), ``bifurcation`` ("subcritical" /
    "supercritical" from the bifurcating branch), ``a2`` (p - p* = a2 s^2, s = v.(y - y*), |v| = 1),
    ``a2_scaled`` (p - p* = a2_scaled (rms(y - y*) / length scale)^2 in the parameter's scale), ``a2_normal_form``,
    ``bifurcating`` (per switched sector: folds, returns, contacts), ``branch_points`` (all located points).
    """
    out = ExperimentResult()
    wall0 = time.perf_counter()
    cont, _, hi = _start(model, parameter, solver, symmetry, p_max, ds_max=ds_max, labels=True, full_space=full_space)
    unit = model.parameter_unit(parameter)
    t = Table(
        "symmetric_branch",
        ["segment", parameter, "X", "stable", "stable_full"],
        ["0 free/1 held", unit, "length", "bool", "bool"],
    )
    for seg in cont.segments:
        for i, p in enumerate(seg.branch.p):
            lab = seg.branch.labels[i] or {}
            t.add(
                seg.kind == "held",
                p,
                model.neck_radius(seg.r(i)),
                float(lab.get("stable", np.nan)),
                float(lab.get("stable_full", np.nan)),
            )
    out.tables.append(t)
    t_cont = time.perf_counter() - wall0
    pts = branch_points(cont, sectors, confirm_tol=confirm_tol)
    t_bp = time.perf_counter() - wall0 - t_cont
    res: dict[str, Any] = {
        "branch_points": [bp.summary() for bp in pts],
        "symmetric_folds": [{parameter: f[parameter], "X": f["X"]} for f in cont.folds],
    }
    bt = Table(
        "branch_points",
        [parameter, "X", "chi1", "chi2", "at_fold", f"{parameter}_eigenvalue_root", "difference"],
        [unit, "length", "1", "1", "bool", unit, unit],
    )
    for bp in pts:
        for s_ in bp.sectors:
            if s_ != (1, 1):
                bt.add(
                    bp.p,
                    bp.X,
                    s_[0],
                    s_[1],
                    bp.at_fold,
                    bp.confirmed_by.get(parameter, np.nan),
                    bp.confirmed_by.get("difference", np.nan),
                )
    out.tables.append(bt)
    bp = primary(pts)
    out.stats.update(time_continuation=t_cont, time_branch_points=t_bp)
    if bp is None:
        res.update({f"branch_point_{parameter}": None, "bifurcation": None})
        out.results = res
        return out
    res.update(
        {
            f"branch_point_{parameter}": bp.p,
            "branch_point_X": bp.X,
            "branch_point_sector": list(bp.sector),
            "branch_point_sectors": [list(s_) for s_ in bp.sectors],
            "branch_point_eigenvalues": {_sector_key(s_): v for s_, v in bp.eigenvalues.items()},
            "branch_point_confirmed_by": bp.confirmed_by,
            "branch_point_residual": bp.residual,
            "branch_point_degenerate": len([s_ for s_ in bp.sectors if s_ != (1, 1)]) > 1,
        }
    )
    mt = Table("critical_mode", ["i", "dx", "dy", "dz"], ["1", "length", "length", "length"])
    idx = np.arange(1, bp.mode_full.shape[0] + 1)
    mt.extend(np.column_stack([idx, bp.mode_full / np.abs(bp.mode_full).max()]))
    out.tables.append(mt)
    out.plot_data["branch_point_state"] = bp.family.full(bp.y, bp.p).tolist()
    if switch_branches:
        secs = [s_ for s_ in bp.sectors if s_ != (1, 1)]
        secs = secs[:1] if switch_sectors == "first" else secs
        st_ = Table(
            "bifurcating_branch",
            ["chi1", "chi2", "side", parameter, "X", "amplitude", "stable"],
            ["1", "1", "1", unit, "length", "length", "bool"],
        )
        sw_all = {}
        for s_ in secs:
            sw = switch(
                bp, s_, max_steps=switch_steps, ds_max=switch_ds_max, p_range=(0.0, hi), stop_at_return=stop_at_return
            )
            sw_all[_sector_key(s_)] = sw.summary()
            for side, br in sw.result.branches.items():
                stable = br.stable
                for j, p in enumerate(br.p):
                    st_.add(s_[0], s_[1], side, p, sw.family.X(br.states[j], p), br.observable[j], stable[j])
            out.stats[f"time_switch_{_sector_key(s_)}"] = sw.stats["wall"]
        out.tables.append(st_)
        first = sw_all[_sector_key(secs[0])]
        labels = {v["bifurcation"] for v in sw_all.values()}
        res.update(
            {
                "bifurcation": first["bifurcation"]
                if len(labels) == 1
                else "mixed: " + ", ".join(f"{k} {v['bifurcation']}" for k, v in sw_all.items()),
                "a2": first["a2"],
                "a2_scaled": first["a2_scaled"],
                "a2_normal_form": first["a2_normal_form"],
                "bifurcating": sw_all,
            }
        )
    else:
        res["bifurcation"] = None
    out.results = res
    out.stats["time_branch_point_study"] = time.perf_counter() - wall0
    return out


def _against_curve(
    res: dict,
    key: str,
    cv: Curve,
    second: str,
    values: Sequence[float],
    located: Callable[[float], tuple[float | None, str]],
    table: Table,
    name: str = "grid",
) -> tuple[list[float], bool]:
    """The curve at each value of ``second`` against an independent one-parameter result ``located(v)``
    -> (value or None, why): rows {second, "curve", name, "difference"} in ``res[key]`` (each null with its
    reason) and in ``table``.  Returns the |differences| and whether both sides are null at the same values."""
    c_ = cv.curve
    span = f"{second} in [{float(c_.p2.min()):g}, {float(c_.p2.max()):g}]" if len(c_) else "no point"
    rows, diffs, consistent = [], [], True
    for i, v in enumerate(values):
        at = curve_at(cv, float(v))
        a = at[0] if at is not None else None
        g, why_g = located(float(v))
        d = (a - g) if (a is not None and g is not None) else None
        consistent &= (a is None) == (g is None)
        why = {"curve": f"{second} = {float(v):g} is off the computed curve ({span})", name: why_g}
        missing = [k for k, x in (("curve", a), (name, g)) if x is None]
        for k in missing:
            set_null(res, f"{key}.{i}.{k}", why[k])
        if d is None:
            set_null(res, f"{key}.{i}.difference", "; ".join(why[k] for k in missing))
        else:
            diffs.append(abs(d))
        rows.append({second: float(v), "curve": a, name: g, "difference": d})
        table.add(v, *[np.nan if x is None else x for x in (a, g, d)])
    res[key] = rows
    return diffs, consistent


def fold_curve_study(
    model: Model,
    parameter: str,
    second: str,
    p2_range: tuple[float, float],
    solver: SteadySolver,
    symmetry: str,
    *,
    p_max: float | None = None,
    grid: Sequence[float] = (),
    ds: float = 0.05,
    ds_max: float = 0.2,
    max_steps: int = 400,
    X_points: int = 40,
    branch_point: bool = False,
    branch_point_check: Sequence[float] = (),
    progress=no_progress,
) -> ExperimentResult:
    """The fold of the branch in ``parameter`` continued in ``second`` over ``p2_range`` (and optionally the
    first branch point), from the one-parameter continuation at ``second`` = p2_range[0].

    The contact gap is a terminal event: where the fold reaches the contact boundary (X = 0) the
    hysteresis closes, ``cusp_<second>`` (and ``cusp_<second>_scaled`` in the parameter's scale).  At each
    value of ``grid`` the curve (fixed-p2 correction of its nearest point) is compared with the
    one-parameter fold of ``studies.critical_point`` (the grid of a ``critical_vs`` panel):
    ``grid_max_difference``.  ``branch_point``: the first symmetry-breaking branch point continued likewise,
    compared at ``branch_point_check`` with branch points located on one-parameter continuations.
    """
    from .studies import critical_point

    out = ExperimentResult()
    wall0 = time.perf_counter()
    lo, hi2 = float(p2_range[0]), float(p2_range[1])
    m_lo = model.with_(**{second: lo})
    found: list[tuple[Continuation, Any, BranchPoint | None]] = []  # (continuation, sectors, its primary point)

    def first_point(cv_: Continuation, sectors: Sequence[tuple[int, int]] | None = None) -> BranchPoint | None:
        """``primary(branch_points(cv_, sectors))`` (it alone confirmed: the others are not used), once per
        continuation."""
        for cv2, s2, q in found:
            if cv2 is cv_ and s2 == sectors:
                return q
        q = primary(branch_points(cv_, sectors, confirm=False, first=True))
        if q is not None:
            confirm_point(q)
        found.append((cv_, sectors, q))
        return q

    t_lo = [0.0]  # the branch points at p2_range[0], found at the start: timed with the branch-point curve

    def has_all(cv_: Continuation) -> bool:  # the fold and (if asked) the branch point on the first segment
        if not cv_.folds or not branch_point:
            return bool(cv_.folds)
        t = time.perf_counter()
        q = first_point(cv_)
        t_lo[0] += time.perf_counter() - t
        return q is not None

    cont, c, hi = _start(m_lo, parameter, solver, symmetry, p_max, ds_max=0.05, labels=False, until=has_all)
    if not cont.folds:
        raise SolverError("fold curve", None, f"no fold in {parameter} at {second} = {lo:g}")
    fold = cont.folds[0]
    fam = TwoParameterFamily(m_lo.with_(**{parameter: 0.0}), parameter, second, c, solver)
    y0 = fam.family(lo).problem(fold[parameter]).free(fold["r"])
    kw = dict(p1_range=(0.0, hi), p2_range=(lo, hi2), ds=ds, ds_max=ds_max, max_steps=max_steps)
    cv = fold_curve(fam, y0, fold[parameter], lo, **kw)
    out.stats["time_fold_curve"] = time.perf_counter() - wall0 - t_lo[0]
    u1, u2 = model.parameter_unit(parameter), model.parameter_unit(second)
    ft = Table("fold_curve", [second, parameter, "X", "s"], [u2, u1, "length", "1"])
    ft.extend(np.column_stack([cv.p2, cv.p1, cv.X(), cv.curve.s]))
    out.tables.append(ft)
    c_ = cv.curve
    res: dict[str, Any] = {
        "fold_curve": {
            "status": c_.status.name,
            "message": c_.message,
            "points": len(c_),
            f"{second}_first": float(c_.p2[0]),
            f"{second}_last": float(c_.p2[-1]),
            f"{parameter}_first": float(c_.p1[0]),
            f"{parameter}_last": float(c_.p1[-1]),
            "max_abs_g": float(np.max(np.abs(c_.g))),
        }
    }
    hits = c_.hits("contact")
    if hits:
        h = hits[0]
        res.update(
            {
                f"cusp_{second}": h.p2,
                f"cusp_{second}_scaled": h.p2 / model.parameter_scale(second),
                f"cusp_{parameter}": h.p1,
                "cusp_X": fam.X(h.y, h.p1, h.p2),
            }
        )
    else:
        set_null(
            res, f"cusp_{second}", f"the fold curve reached no contact boundary (X = 0): {c_.status.name}, {c_.message}"
        )
    if grid:
        gt = Table("fold_curve_grid", [second, "curve", "grid", "difference"], [u2, u1, u1, u1])

        def one_parameter_fold(v: float) -> tuple[float | None, str]:
            row = critical_point(model, second, v, parameter, solver, symmetry, X_points, p_max)
            return row["upper"], row["nulls"].get("upper", "the one-parameter fold is null")

        values = progress(list(grid), total=len(grid), desc="fold curve vs grid")
        diffs, consistent = _against_curve(res, "grid", cv, second, values, one_parameter_fold, gt)
        out.tables.append(gt)
        res.update(
            {
                "grid_max_difference": max(diffs) if diffs else None,
                "grid_points_compared": len(diffs),
                "grid_consistent": bool(consistent),
            }
        )
        out.stats["time_grid"] = time.perf_counter() - wall0 - t_lo[0] - out.stats["time_fold_curve"]
    if branch_point:
        t0 = time.perf_counter()
        bp = first_point(cont)
        if bp is None:
            raise SolverError("branch point curve", None, f"no branch point in {parameter} at {second} = {lo:g}")
        bc = branch_point_curve(fam, bp.y, bp.p, lo, bp.sector, **kw)
        bt = Table("branch_point_curve", [second, parameter, "X", "s"], [u2, u1, "length", "1"])
        bt.extend(np.column_stack([bc.p2, bc.p1, bc.X(), bc.curve.s]))
        out.tables.append(bt)
        b_ = bc.curve
        res["branch_point_curve"] = {
            "sector": list(bp.sector),
            "status": b_.status.name,
            "message": b_.message,
            "points": len(b_),
            f"{second}_first": float(b_.p2[0]),
            f"{second}_last": float(b_.p2[-1]),
            f"{parameter}_first": float(b_.p1[0]),
            f"{parameter}_last": float(b_.p1[-1]),
            "max_abs_g": float(np.max(np.abs(b_.g))),
        }
        if branch_point_check:
            ct = Table("branch_point_check", [second, "curve", "located", "difference"], [u2, u1, u1, u1])

            def one_parameter_branch_point(v: float) -> tuple[float | None, str]:
                cv_v, _, _ = _start(
                    model.with_(**{second: v}),
                    parameter,
                    solver,
                    symmetry,
                    p_max,
                    ds_max=0.05,
                    labels=False,
                    until=lambda cv_: first_point(cv_, [bp.sector]) is not None,
                )
                q = first_point(cv_v, [bp.sector])
                why = f"no branch point in sector {bp.sector} on the continuation in {parameter} at {second} = {v:g}"
                return (q.p if q else None), why

            diffs, _ = _against_curve(
                res, "branch_point_check", bc, second, branch_point_check, one_parameter_branch_point, ct, "located"
            )
            out.tables.append(ct)
            res["branch_point_check_max_difference"] = max(diffs) if diffs else None
        out.stats["time_branch_point_curve"] = time.perf_counter() - t0 + t_lo[0]
    res["references_solved"] = fam.counts["references"]
    out.results = res
    out.stats["time_fold_curve_study"] = time.perf_counter() - wall0
    return out


__all__ = [
    "BranchPoint",
    "Curve",
    "SectorBlock",
    "Switch",
    "TwoParameterFamily",
    "branch_point_curve",
    "branch_point_study",
    "branch_points",
    "confirm_point",
    "curve_at",
    "fold_curve",
    "fold_curve_study",
    "isotropy_symmetry",
    "leading_eigenvalue_root",
    "primary",
    "switch",
]
