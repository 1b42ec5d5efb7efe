"""A model together with its constraints: the ODE dy/dt = S f(A y + b) that solvers see.

Most constraints are affine (``DofMap``: pins, shared coordinates, symmetry).  A contact
that slides (a bond held through the twist's axis) is a quadratic constraint
g(r) = v^T Q v / 2 = 0 on a few coordinates v of r (a ``Link`` from ``Model.links``); the
unknowns then move by the overdamped dynamics projected onto g = 0 (frictionless sliding),

    dy/dt = s - M^-1 G^T mu,   D mu = G s + kappa g,   D = G M^-1 G^T,

with s = S f(A y + b) the free motion, G = dg/dy (one row per link), M = A^T A (the
number of images per unknown) and a Baumgarte term kappa g that keeps g at 0 against
round-off (kappa = ``LINK_RATE`` x the model's rate scale: an extra eigenvalue -kappa of
the normal direction, and a Jacobian that stays regular at g = 0).  Its steady states are
exactly the constrained equilibria (f = M^-1 G^T mu, g = 0).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp

from .base import Model, ParameterError
from .dofs import DofMap, csc_bandwidths

LINK_RATE = 10.0
"""kappa / rate_scale of the Baumgarte term that holds a link's g at 0."""


@dataclass(frozen=True)
class Contact:
    """One hold of the contact rule (``solvers.contacts``) other than the paper's pair hold.

    kind   "site": particle ``sites[0]`` held on the model's obstacle (the twist: x = z = 0, y free);
           "bond": the bond ``sites`` = (a, b) held through it (the twist: a quadratic ``Link``)
    sites  the particles (rows) involved
    side   the memory of the side the contact came from: for a site the azimuth it came
           from (about the twist axis), for a bond the sign of g on its open side
    """

    kind: str
    sites: tuple[int, ...]
    side: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in ("site", "bond"):
            raise ParameterError(f"contact kind must be 'site' or 'bond', got {self.kind!r}")


@dataclass(frozen=True)
class Link:
    """A quadratic constraint g = v^T Q v / 2 = 0 on the full coordinates ``coords`` (flat 3m + c)."""

    coords: np.ndarray
    Q: np.ndarray
    sign: float = 1.0  # the sign of g on the open side (the release is sign * dg/dt > 0)


@dataclass(frozen=True, eq=False)
class Constraints:
    """Which coordinates are held, and the symmetry of the unknowns (see ``dofs``).

    symmetry   "quarter" (default: the paper's mirror-symmetric states), "half", "none"
    sector     (chi1, chi2), characters of the two mirrors: (1, 1) the symmetric states; the
               other sectors are perturbations odd under S1 and/or S2 (spectra only)
    hold       the contact hold (the model's contact sites held on the axis), the paper's
               stand-in for a short-range repulsion
    fixed_X    the fixed-X condition of Figs. 3 and 6b: x_1 = -x_{N/2+1} = X,
               y = z = 0 on both; everything else relaxes
    clamp_ref  the reference state (the F = 0 steady state of ``model.reference_model()``),
               whose end regions the twist model clamps (Eq. 7); other models ignore it
    contacts   the other holds of the contact rule (``Contact``: a particle or a bond held on
               the obstacle anywhere on the chain, e.g. an off-centre neck of the full space)
    """

    symmetry: str = "quarter"
    sector: tuple[int, int] = (1, 1)
    hold: bool = False
    fixed_X: float | None = None
    clamp_ref: np.ndarray | None = None
    contacts: tuple[Contact, ...] = field(default=())

    def __post_init__(self) -> None:
        if (self.hold or self.contacts) and self.fixed_X is not None:
            raise ParameterError("hold and fixed_X exclude each other")
        object.__setattr__(self, "contacts", tuple(self.contacts))

    @property
    def held(self) -> bool:
        """Anything on the hold: the paper's pair or any other contact."""
        return self.hold or bool(self.contacts)

    def hold_key(self) -> tuple:
        """Which holds are on (not their memory): equal keys give the same unknowns."""
        return (self.hold, tuple((c.kind, c.sites) for c in self.contacts))

    def with_(self, **changes) -> Constraints:
        return replace(self, **changes)


def on_pattern(pattern: sp.csc_matrix, data: np.ndarray) -> sp.csc_matrix:
    """The CSC matrix with ``pattern``'s structure and entries ``data`` (pattern.nnz,): a shallow copy, so the
    index arrays are shared, never validated again (15 us at N = 1000) nor copied.  Patterns are canonical,
    so scipy's in-place ``sort_indices``/``sum_duplicates`` are no-ops on the result; nothing here writes
    the index arrays of a Jacobian."""
    J = copy.copy(pattern)
    J.data = data
    return J


class Problem:
    """The reduced ODE of a ``Model`` under ``Constraints``.

    ``rhs(y)`` is dy/dt, ``jac(y)`` the CSC data of its Jacobian on ``dofs.pattern``.
    """

    def __init__(self, model: Model, constraints: Constraints | None = None) -> None:
        c = constraints or Constraints()
        mask, vals = model.pins(c)
        self.model = model
        self.constraints = c
        self.dofs = DofMap.build(model, c.symmetry, mask, vals, c.sector, shares=model.shares(c))
        links = model.links(c)
        self.links = _Links(self.dofs, links, LINK_RATE * model.rate_scale) if links else None

    @property
    def pattern(self) -> sp.csc_matrix:
        """The sparsity pattern of ``jac`` (the DofMap's, widened by any links)."""
        return self.dofs.pattern if self.links is None else self.links.pattern

    def bandwidths(self) -> tuple[int, int]:
        """Lower and upper bandwidth of ``jac`` in the unknowns' order."""
        return csc_bandwidths(self.pattern.indptr, self.pattern.indices)

    # --- the ODE ----------------------------------------------------------------
    def full(self, y: np.ndarray) -> np.ndarray:
        return self.dofs.full(y)

    def free(self, r: np.ndarray) -> np.ndarray:
        return self.dofs.free(r)

    def free_motion(self, y: np.ndarray) -> np.ndarray:
        """S f(A y + b): the motion of the unknowns without the links (the 'free motion')."""
        out = np.empty(self.dofs.n)
        self.model.free_motion_into(self.dofs, y, out)
        return out

    def rhs(self, y: np.ndarray) -> np.ndarray:
        """dy/dt = S f(A y + b), projected onto the links if there are any."""
        s = self.free_motion(y)
        return s if self.links is None else self.links.project(y, s)

    def rhs_into(self, y: np.ndarray, out: np.ndarray) -> None:
        """``rhs(y)`` written into out (e.g. straight into a SUNDIALS vector)."""
        if self.links is None:
            self.model.free_motion_into(self.dofs, y, out)
        else:
            out[:] = self.rhs(y)

    def jac(self, y: np.ndarray) -> np.ndarray:
        """CSC data of d(dy/dt)/dy on ``self.pattern`` (S J A without links)."""
        return self.jac_at(self.dofs.state(y) if self.links is None else self.full(y))

    def jac_into(self, y: np.ndarray, out: np.ndarray, dest: np.ndarray) -> None:
        """The Jacobian written in place: CSC entry k of ``jac(y)`` at out[dest[k]], the rest of out 0
        (e.g. straight into a SUNDIALS band matrix's storage)."""
        if self.links is None:
            self.model.jacobian_into(self.dofs.state(y), self.dofs, out, dest)
        else:
            out[:] = 0.0
            out[dest] = self.jac(y)

    def jac_at(self, r: np.ndarray) -> np.ndarray:
        """CSC data of the Jacobian at the full state r (for a sector, r is the symmetric state)."""
        data = np.empty(self.dofs.pattern.nnz)
        self.model.jacobian_into(r, self.dofs, data, self.dofs._st["identity"])
        if self.links is None:
            return data
        y = self.free(r)
        return self.links.jacobian(y, self.free_motion(y), data)

    def jac_matrix(self, y: np.ndarray):
        """The Jacobian as a scipy CSC matrix."""
        return self.jac_matrix_at(self.full(y))

    def jac_matrix_at(self, r: np.ndarray):
        """The Jacobian at the full state r as a scipy CSC matrix (``on_pattern``)."""
        return on_pattern(self.pattern, self.jac_at(r))

    def link_speeds(self, y: np.ndarray) -> np.ndarray:
        """Per link, sign x dg/dt / |dg/dy| under the free motion: > 0 pulls it off the obstacle."""
        if self.links is None:
            return np.zeros(0)
        return self.links.normal_speeds(y, self.free_motion(y))

    def link_values(self, y: np.ndarray) -> np.ndarray:
        """g of every link at y (0 on the constraint)."""
        return np.zeros(0) if self.links is None else self.links.values(y)

    def reduce(self, d: np.ndarray) -> np.ndarray:
        """A full per-site field (n_sites, 3) (e.g. dG/dp) on the unknowns' rows."""
        return self.dofs.reduce_forces(d)

    # --- diagnostics ------------------------------------------------------------
    def residual(self, y: np.ndarray) -> float:
        """max |dy/dt| over the unknowns, relative to ``model.force_scale``."""
        f = self.rhs(y)
        return float(np.max(np.abs(f)) / self.model.force_scale) if f.size else 0.0


class _Links:
    """The quadratic constraints of a Problem in its unknowns (see the module docstring).

    With v = C y + c the link's coordinates (C = A[coords]), g = v^T Q v / 2 and G = C^T Q v.
    """

    def __init__(self, dofs: DofMap, links: list[Link], kappa: float) -> None:
        self.kappa = kappa
        A = dofs.A.tocsr()
        n = dofs.n
        self.minv = 1.0 / np.maximum(np.asarray(A.multiply(A).sum(axis=0)).ravel(), 1.0)
        self.C = [A[lk.coords] for lk in links]
        self.c = [dofs.b[lk.coords] for lk in links]
        self.Q = [np.asarray(lk.Q, float) for lk in links]
        self.sign = np.array([lk.sign for lk in links], float)
        self.H = [(C.T @ sp.csr_matrix(Q) @ C).tocsr() for C, Q in zip(self.C, self.Q, strict=True)]
        # rows the correction touches: the links' unknowns; columns: their Jacobian rows' columns
        rows = np.unique(np.concatenate([C.indices for C in self.C])) if self.C else np.zeros(0, int)
        base = dofs.pattern.tocsr()
        cols = np.unique(np.concatenate([rows, base[rows].indices]))
        self.rows, self.cols = rows, cols
        block = sp.csc_matrix(
            (np.ones(rows.size * cols.size), (np.repeat(rows, cols.size), np.tile(cols, rows.size))), shape=(n, n)
        )
        union = (dofs.pattern.astype(bool) + block.astype(bool)).tocsc()
        union.sort_indices()
        union.data = np.ones(union.nnz)
        self.pattern = union
        self._base_pos = _positions(union, dofs.pattern)
        self._block_pos = _positions(
            union,
            sp.csc_matrix(
                (
                    np.arange(1, rows.size * cols.size + 1, dtype=float),
                    (np.repeat(rows, cols.size), np.tile(cols, rows.size)),
                ),
                shape=(n, n),
            ),
            values=True,
        )
        self._base_pattern = dofs.pattern

    def _v(self, y: np.ndarray) -> list[np.ndarray]:
        return [C @ y + c for C, c in zip(self.C, self.c, strict=True)]

    def values(self, y: np.ndarray) -> np.ndarray:
        return np.array([0.5 * v @ Q @ v for v, Q in zip(self._v(y), self.Q, strict=True)])

    def _G(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        v = self._v(y)
        G = np.stack([C.T @ (Q @ vv) for C, Q, vv in zip(self.C, self.Q, v, strict=True)])  # (L, n)
        g = np.array([0.5 * vv @ Q @ vv for vv, Q in zip(v, self.Q, strict=True)])
        return G, g

    def _mu(self, G: np.ndarray, g: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        D = (G * self.minv) @ G.T
        return np.linalg.solve(D, G @ s + self.kappa * g), D

    def project(self, y: np.ndarray, s: np.ndarray) -> np.ndarray:
        G, g = self._G(y)
        mu, _ = self._mu(G, g, s)
        return s - self.minv * (G.T @ mu)

    def normal_speeds(self, y: np.ndarray, s: np.ndarray) -> np.ndarray:
        G, _ = self._G(y)
        return self.sign * (G @ s) / np.maximum(np.linalg.norm(G, axis=1), 1e-300)

    def jacobian(self, y: np.ndarray, s: np.ndarray, base_data: np.ndarray) -> np.ndarray:
        """CSC data (on ``pattern``) of d/dy [s - M^-1 G^T mu] from the CSC data of ds/dy."""
        J0 = self._base_pattern.copy()
        J0.data = base_data
        J0 = J0.tocsr()
        G, g = self._G(y)
        mu, D = self._mu(G, g, s)
        rho = self.minv * (G.T @ mu)
        ydot = s - rho
        Hmu = sum(m * H for m, H in zip(mu, self.H, strict=True))
        R = np.stack([H.T @ ydot for H in self.H])  # (L, n): ydot^T H_l (H symmetric)
        J0r = J0[self.rows]  # the rows of ds/dy that the links read
        Gr = G[:, self.rows]
        GJ = (sp.csr_matrix(Gr) @ J0r).toarray()  # (L, n) = G J0
        GMH = (sp.csr_matrix(G * self.minv) @ Hmu).toarray()
        dmu = np.linalg.solve(D, GJ - GMH + self.kappa * G + R)  # (L, n)
        mr = self.minv[self.rows, None]
        blk = -mr * (G[:, self.rows].T @ dmu[:, self.cols]) - mr * Hmu[self.rows][:, self.cols].toarray()
        out = np.zeros(self.pattern.nnz)
        out[self._base_pos] = base_data
        out[self._block_pos[0]] += blk.ravel()[self._block_pos[1]]
        return out


def _positions(union: sp.csc_matrix, part: sp.csc_matrix, values: bool = False):
    """Positions in ``union.data`` of the entries of ``part`` (its CSC order); with ``values`` the
    entries of ``part`` are 1-based indices into a row-major block, returned alongside."""
    u = union.tocoo()
    key_u = u.col.astype(np.int64) * union.shape[0] + u.row
    order = np.argsort(key_u)
    p = part.tocsc()
    p.sort_indices()
    pc = np.repeat(np.arange(p.shape[1]), np.diff(p.indptr))
    key_p = pc.astype(np.int64) * union.shape[0] + p.indices
    # union.tocoo() of a sorted CSC lists entries in data order
    pos = order[np.searchsorted(key_u[order], key_p)]
    if values:
        return pos, (p.data.astype(np.int64) - 1)
    return pos
