"""Linear stability of a steady state: the leading eigenvalues of S J A (sparse shift-invert).

Stable means no eigenvalue, after the exact zero modes are removed, has a
detectably positive real part (> 1e-9 rate_scale).  The pressure term is not
momentum-conserving, so in the full space a translation can come with a Jordan
partner (a shape change that drives a drift): a second, defective zero eigenvalue,
which is counted as ``marginal``, not unstable.  Zero modes are detected, not assumed: a rigid translation
or rotation of the state that the constraints allow and that J maps to (nearly)
zero.  The rates are in units of 1/time; ``rate_scale`` is the model's
(for the ring chain 4 K sin^2(pi/N), the slowest relaxation rate of the free circle).

``label`` is the one stability verdict every path uses (steady solver checks aside):
the symmetric unknowns and, optionally, the full space sector by sector.  ARPACK starts
from a fixed vector, so results are reproducible run to run.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse.linalg as spla

from ..model.problem import Problem


@dataclass
class Stability:
    """Leading eigenvalues (largest real part first) with the zero modes removed."""

    eigenvalues: np.ndarray
    zero_modes: list[str]
    rate_scale: float
    start: np.ndarray | None = None  # a Krylov start vector for the next, nearby state
    sector: tuple[int, int] | None = None  # the symmetry sector of the leading eigenvalue (full space)
    sectors: list[tuple[int, int]] = field(default_factory=list)  # every sector tied with the leading one

    @property
    def leading(self) -> complex:
        return complex(self.eigenvalues[0]) if self.eigenvalues.size else complex("nan")

    @property
    def stable(self) -> bool:
        """No eigenvalue with a detectably positive real part (|Re| <= 1e-9 rate_scale is neutral)."""
        return bool(self.eigenvalues.size) and self.leading.real <= 1e-9 * self.rate_scale

    @property
    def marginal(self) -> int:
        """Eigenvalues left within 1e-9 rate_scale of zero (e.g. the Jordan partner of a drift mode)."""
        return int(np.sum(np.abs(self.eigenvalues) <= 1e-9 * self.rate_scale))

    def summary(self) -> dict:
        out = {"stable": self.stable, "leading_eigenvalue": self.leading.real,
               "leading_imag": self.leading.imag, "zero_modes": self.zero_modes,
               "marginal": self.marginal}
        if self.sector is not None:
            out["leading_sector"] = list(self.sector)
            out["leading_sectors"] = [list(x) for x in self.sectors]
        return out


def rigid_modes(problem: Problem, r: np.ndarray) -> dict[str, np.ndarray]:
    """Rigid motions of r that the unknowns can represent exactly, as vectors in y."""
    N = problem.model.n_sites
    cand = {}
    for c, name in enumerate("xyz"):
        t = np.zeros((N, 3))
        t[:, c] = 1.0
        cand[f"translation_{name}"] = t
    x, y, z = r[:, 0], r[:, 1], r[:, 2]
    zero = np.zeros(N)
    cand["rotation_z"] = np.stack([-y, x, zero], axis=1)
    cand["rotation_y"] = np.stack([z, zero, -x], axis=1)
    cand["rotation_x"] = np.stack([zero, -z, y], axis=1)
    out = {}
    A = problem.dofs.A
    for name, v in cand.items():
        vy = problem.free(v)
        full = (A @ vy).reshape(N, 3)
        if np.linalg.norm(vy) > 0 and np.allclose(full, v, atol=1e-12 * (1 + np.abs(v).max())):
            out[name] = vy
    return out


DENSE_MAX = 64  # unknowns up to which all eigenvalues are computed densely: O(n^3), 83 ms at n = 248
#                (N = 496) against 3 ms for shift-invert ARPACK on the band, which was why N ~ 500 ran slower
#                than N = 1000; at n = 64 both take ~1 ms

LEADING_K = 6  # eigenvalues sought near 0: with fewer, a positive one farther from the shift than
#               two negative ones can be missed (seen with k = 2 on the twist branch near X -> 0)


def stability(problem: Problem, r: np.ndarray, k: int = LEADING_K, v0: np.ndarray | None = None) -> Stability:
    """The k leading eigenvalues of the Jacobian at the steady state r, zero modes removed.

    ``v0``: the ``start`` of a nearby state's result (same unknowns) speeds up ARPACK
    (about 3x along a sweep); it does not change what is computed.
    """
    J = problem.jac_matrix_at(r).tocsc()
    n = J.shape[0]
    scale = problem.model.rate_scale
    jnorm = float(abs(J).sum(axis=0).max())
    zero = [name for name, v in rigid_modes(problem, r).items()
            if np.linalg.norm(J @ v) <= 1e-9 * jnorm * np.linalg.norm(v)]
    kk = min(k + len(zero), n - 2)
    start = None
    if n <= DENSE_MAX:
        vals = np.linalg.eigvals(J.toarray())
    else:
        sigma = 0.0137 * scale  # off every exact eigenvalue, near the slow end
        if v0 is None or v0.shape != (n,):
            v0 = _fixed_start(n)
        vals, vecs = spla.eigs(J, k=kk, sigma=sigma, which="LM", tol=1e-10, maxiter=5000, v0=v0)
        start = np.real(vecs @ np.ones(vecs.shape[1]))  # a mix of the leading modes
    vals = np.asarray(vals, complex)
    # Remove as many eigenvalues nearest 0 as there are exact zero modes.
    if zero:
        order = np.argsort(np.abs(vals))
        vals = np.delete(vals, order[: len(zero)])
    vals = vals[np.argsort(-vals.real)][:k]
    return Stability(vals, zero, scale, start)


def _fixed_start(n: int) -> np.ndarray:
    """A fixed, generic ARPACK start vector (reproducible results; no mode is missed by symmetry)."""
    return np.random.default_rng(20261216).standard_normal(n)


TIE = 1e-8  # sectors whose leading rates differ by less than TIE x |rate| (+ 1e-10 rate_scale) are tied


SECTORS = {"quarter": [(1, 1), (-1, 1), (1, -1), (-1, -1)], "half": [(1, 1), (-1, 1)], "none": [(1, 1)]}


def full_space_stability(problem: Problem, r: np.ndarray, k: int = LEADING_K,
                         symmetric: Stability | None = None) -> Stability:
    """Stability in the full space of a mirror-symmetric state r, sector by sector.

    At a state invariant under S1 and S2 the full-space Jacobian is block diagonal in the
    four sectors (chi1, chi2) of perturbations even or odd under each mirror, each block the
    size of the quarter problem.  The leading eigenvalue over the sectors is the full-space
    one, and its sector says which symmetry an instability breaks: (-1, -1) is odd under
    both mirrors, like a rigid rotation about z; (1, -1) like a translation along x.
    ``symmetric``: the (1, 1) result if already computed.
    """
    c = problem.constraints
    vals, zero, leads = [], [], []
    for sec in SECTORS[c.symmetry]:
        if sec == (1, 1) and symmetric is not None and c.sector == (1, 1):
            st = symmetric
        else:
            st = stability(Problem(problem.model, c.with_(sector=sec)), r, k)
        vals.append(st.eigenvalues)
        zero += [f"{z} {sec}" for z in st.zero_modes] if sec != (1, 1) else st.zero_modes
        if st.eigenvalues.size:
            leads.append((st.leading.real, sec))
    allv = np.concatenate(vals) if vals else np.zeros(0, complex)
    allv = allv[np.argsort(-allv.real)][:k]
    scale = problem.model.rate_scale
    if not leads:
        return Stability(allv, zero, scale)
    best = max(leads, key=lambda x: x[0])  # the first sector wins a tie: deterministic
    tol = TIE * abs(best[0]) + 1e-10 * scale
    tied = [sec for lead, sec in leads if best[0] - lead <= tol]
    return Stability(allv, zero, scale, None, best[1], tied)


@dataclass(frozen=True)
class Label:
    """The stability verdict of a steady state: symmetric unknowns and (optionally) the full space.

    ``stable_full`` / ``leading_full`` are None when the full space was not asked for; the
    symmetric spectrum is part of the full one, so the full label is never better.
    ``sectors`` lists every symmetry sector tied for the leading full-space rate.
    """

    stable: bool
    leading: float
    stable_full: bool | None = None
    leading_full: float | None = None
    sectors: tuple[tuple[int, int], ...] = ()
    symmetric: Stability | None = field(default=None, repr=False, compare=False)  # for reuse

    @property
    def start(self) -> np.ndarray | None:
        """A Krylov start vector for the next, nearby state."""
        return self.symmetric.start if self.symmetric is not None else None

    def as_dict(self) -> dict:
        out = {"stable": self.stable, "leading": self.leading}
        if self.stable_full is not None:
            out.update(stable_full=self.stable_full, leading_full=self.leading_full)
        return out


def label(problem: Problem, r: np.ndarray, *, full_space: bool = False, symmetric: Stability | None = None,
          v0: np.ndarray | None = None, k: int = LEADING_K) -> Label:
    """The one stability label: ``stability`` in ``problem``'s unknowns, then sector by sector.

    ``symmetric``: the result in ``problem``'s unknowns if already computed; ``v0`` a warm start.
    """
    sym = symmetric or stability(problem, r, k, v0)
    if not full_space:
        return Label(sym.stable, sym.leading.real, symmetric=sym)
    full = full_space_stability(problem, r, k, symmetric=sym)
    lead = max(full.leading.real, sym.leading.real)
    return Label(sym.stable, sym.leading.real, bool(full.stable and sym.stable), lead,
                 tuple(full.sectors), symmetric=sym)
