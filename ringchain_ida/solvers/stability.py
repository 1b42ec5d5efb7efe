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

Along a branch (sweeps, scans, continuation) a label is warm-started from the previous
point's (``warm=``): a block of shift-inverted subspace iteration from the previous point's
invariant subspace (one compiled band LU of J - sigma I, a few block solves, a small Rayleigh-Ritz
eigenproblem), accepted only when the leading Ritz pair has a residual |J x - theta x| <=
1e-9 rate_scale |x| (the threshold of the stability verdict) and the other kept pairs 1e-4
rate_scale, with MARGIN extra vectors beyond the kept ones; otherwise ARPACK runs as from
scratch.  A nearby state's slow eigenvectors are a near-
invariant subspace, so two or three iterations suffice: about one Newton solve's cost.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numba import njit

from ..model.dofs import csc_bandwidths
from ..model.problem import Problem, on_pattern


@dataclass
class Stability:
    """Leading eigenvalues (largest real part first) with the zero modes removed."""

    eigenvalues: np.ndarray
    zero_modes: list[str]
    rate_scale: float
    start: np.ndarray | None = None  # a Krylov start vector for the next, nearby state
    sector: tuple[int, int] | None = None  # the symmetry sector of the leading eigenvalue (full space)
    sectors: list[tuple[int, int]] = field(default_factory=list)  # every sector tied with the leading one
    modes: np.ndarray | None = field(default=None, repr=False)  # the slow eigenvectors (n, m), or a real basis
    per_sector: dict = field(default_factory=dict, repr=False)  # full space: each sector's result
    method: str = "arpack"
    candidates: tuple[str, ...] = ()  # the rigid motions the unknowns represent (the zero modes among them)
    _orthonormal: bool = field(default=False, repr=False)

    @property
    def basis(self) -> np.ndarray | None:
        """An orthonormal real basis of the slow subspace (for warm starts; computed on first use)."""
        if self.modes is None:
            return None
        if not self._orthonormal:
            self.modes = _qr(self.modes)
            self._orthonormal = True
        return self.modes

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
        out = {
            "stable": self.stable,
            "leading_eigenvalue": self.leading.real,
            "leading_imag": self.leading.imag,
            "zero_modes": self.zero_modes,
            "marginal": self.marginal,
        }
        if self.sector is not None:
            out["leading_sector"] = list(self.sector)
            out["leading_sectors"] = [list(x) for x in self.sectors]
        return out


RIGID = ("translation_x", "translation_y", "translation_z", "rotation_z", "rotation_y", "rotation_x")


def _rigid_stack(r: np.ndarray) -> np.ndarray:
    """The rigid motions RIGID of the state r (N, 3) as per-site fields, stacked: (6, N, 3)."""
    V = np.zeros((len(RIGID), r.shape[0], 3))
    x, y, z = r[:, 0], r[:, 1], r[:, 2]
    V[0, :, 0] = V[1, :, 1] = V[2, :, 2] = 1.0  # translations
    V[3, :, 0], V[3, :, 1] = -y, x  # rotation about z
    V[4, :, 0], V[4, :, 2] = z, -x  # about y
    V[5, :, 1], V[5, :, 2] = -z, y  # about x
    return V


def _rigid_candidates(r: np.ndarray, names: tuple[str, ...] = RIGID) -> dict[str, np.ndarray]:
    """The rigid motions ``names`` of the state r (N, 3) as per-site fields: translations and rotations."""
    V = _rigid_stack(r)
    return {name: V[RIGID.index(name)] for name in names}


def rigid_modes(problem: Problem, r: np.ndarray) -> dict[str, np.ndarray]:
    """Rigid motions of r that the unknowns can represent exactly, as vectors in y.

    v is representable when A A^+ v = v: no pinned coordinate moves, and every other coordinate k equals
    sign_of[k] times the unknown it follows (``DofMap.full`` of ``free(v)``, minus b), all six at once."""
    dofs = problem.dofs
    V = _rigid_stack(r).reshape(len(RIGID), -1)  # (6, 3N)
    ok = _representable(V, dofs.col_of, dofs.sign_of, dofs.b, dofs.rows)
    return {name: V[i, dofs.rows] for i, name in enumerate(RIGID) if ok[i]}


@njit(cache=True)
def _representable(
    V: np.ndarray, col_of: np.ndarray, sign_of: np.ndarray, b: np.ndarray, rows: np.ndarray
) -> np.ndarray:  # pragma: no cover - compiled
    """Per row v of V (m, 3N): A A^+ v = v to 1e-12 (1 + max|v|), and A^+ v != 0.  A A^+ v is 0 at a pinned
    coordinate (v may not move it) and sign_of[k] v[rows[col_of[k]]] - b[k] elsewhere (``DofMap.full`` of
    ``DofMap.free(v)``, minus b)."""
    m, n3 = V.shape
    ok = np.ones(m, np.bool_)
    for i in range(m):
        tol = 0.0
        for k in range(n3):
            tol = max(tol, abs(V[i, k]))
        tol = 1e-12 * (1.0 + tol)
        for k in range(n3):
            j = col_of[k]
            back = 0.0 if j < 0 else sign_of[k] * V[i, rows[j]] - b[k]
            if abs(back - V[i, k]) > tol:
                ok[i] = False
                break
        if ok[i]:
            nz = False
            for j in range(rows.size):
                if V[i, rows[j]] != 0.0:
                    nz = True
                    break
            ok[i] = nz
    return ok


DENSE_MAX = 64  # unknowns up to which all eigenvalues are computed densely: O(n^3), 83 ms at n = 248
#                (N = 496) against 3 ms for shift-invert ARPACK on the band, which was why N ~ 500 ran slower
#                than N = 1000; at n = 64 both take ~1 ms

LEADING_K = 6  # eigenvalues sought near 0: with fewer, a positive one farther from the shift than
#               two negative ones can be missed (seen with k = 2 on the twist branch near X -> 0)


_LAYOUTS: dict[tuple, tuple] = {}  # CSC pattern -> its bandwidths (the patterns of a branch repeat)
_LAST_LAYOUT: dict[str, tuple] = {}  # the last pattern's arrays (held, so their ids stay theirs) and bandwidths


def _band_layout(indptr: np.ndarray, indices: np.ndarray) -> tuple[int, int] | None:
    """(ml, mu) of a square CSC pattern; None if the band is wide (ml + mu >= n / 4)."""
    same = _LAST_LAYOUT.get("arrays")
    if same is not None and same[0] is indptr and same[1] is indices:  # a branch's pattern again: no hashing
        return same[2]
    key = (indptr.tobytes(), indices.tobytes())
    got = _LAYOUTS.get(key, False)
    if got is False:
        ml, mu = csc_bandwidths(indptr, indices)
        got = (ml, mu) if ml + mu < (indptr.size - 1) // 4 else None
        if len(_LAYOUTS) >= 32:
            _LAYOUTS.pop(next(iter(_LAYOUTS)))
        _LAYOUTS[key] = got
    _LAST_LAYOUT["arrays"] = (indptr, indices, got)
    return got


@njit(cache=True)
def _band_lu_kernel(
    indptr: np.ndarray,
    indices: np.ndarray,
    data: np.ndarray,
    ml: int,
    mu: int,
    shift: float,
    ab: np.ndarray,
    piv: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """LU with partial pivoting of J - shift I (banded CSC) in band storage, as LAPACK's dgbtf2 (the same
    pivots, the multipliers scaled by the pivot's reciprocal), without its per-column BLAS calls.

    ``ab`` (n, 2 ml + mu + 1), zero on entry: row j holds column j, A[i, j] at ab[j, ml + mu + i - j]; ``piv[j]``
    the row swapped with j.  Returns sign(det(J - shift I)), 0 at an exactly zero or non-finite pivot."""
    n = indptr.size - 1
    kv = ml + mu
    for j in range(n):
        for k in range(indptr[j], indptr[j + 1]):
            ab[j, kv + indices[k] - j] = data[k]
        ab[j, kv] -= shift
    sign = 1
    ju = 0
    for j in range(n):
        km = min(ml, n - 1 - j)
        p = 0
        best = abs(ab[j, kv])
        for t in range(1, km + 1):
            v = abs(ab[j, kv + t])
            if v > best:
                best, p = v, t
        piv[j] = j + p
        if not (best > 0.0) or not np.isfinite(best):
            return 0
        ju = max(ju, min(j + mu + p, n - 1))
        if p != 0:
            sign = -sign
            for c in range(j, ju + 1):
                a, b = kv + j - c, kv + j + p - c
                ab[c, a], ab[c, b] = ab[c, b], ab[c, a]
        pv = ab[j, kv]
        if pv < 0.0:
            sign = -sign
        rp = 1.0 / pv
        for t in range(1, km + 1):
            ab[j, kv + t] *= rp
        for c in range(j + 1, ju + 1):
            f = ab[c, kv + j - c]
            if f != 0.0:
                for t in range(1, km + 1):
                    ab[c, kv + j + t - c] -= ab[j, kv + t] * f
    return sign


@njit(cache=True)
def _band_solve_kernel(ab: np.ndarray, piv: np.ndarray, ml: int, mu: int, B: np.ndarray) -> None:  # pragma: no cover
    """Solve (J - shift I) X = B in place (B (n, m)) with ``_band_lu_kernel``'s factors, as LAPACK's dgbtrs:
    the row interchanges and L by columns, then U (ml + mu superdiagonals) by back substitution."""
    n, m = B.shape
    kv = ml + mu
    for j in range(n - 1):
        lm = min(ml, n - 1 - j)
        p = piv[j]
        if p != j:
            for c in range(m):
                B[j, c], B[p, c] = B[p, c], B[j, c]
        for t in range(1, lm + 1):
            lt = ab[j, kv + t]
            if lt != 0.0:
                for c in range(m):
                    B[j + t, c] -= lt * B[j, c]
    for j in range(n - 1, -1, -1):
        d = ab[j, kv]
        for c in range(m):
            B[j, c] /= d
        for t in range(1, min(kv, j) + 1):
            u = ab[j, kv - t]  # U[j - t, j]
            if u != 0.0:
                for c in range(m):
                    B[j - t, c] -= u * B[j, c]


def _band_factor(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, shift: float) -> tuple | None:
    """(sign det(J - shift I), ab, piv, ml, mu) of a banded CSC J (``_band_lu_kernel``); None if the band is wide."""
    lay = _band_layout(indptr, indices)
    if lay is None:
        return None
    ml, mu = lay
    n = indptr.size - 1
    ab = np.zeros((n, 2 * ml + mu + 1))
    piv = np.empty(n, np.int64)
    sign = _band_lu_kernel(indptr, indices, np.ascontiguousarray(data, float), ml, mu, float(shift), ab, piv)
    return int(sign), ab, piv, ml, mu


def _band_det_sign(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, shift: float) -> int | None:
    """sign(det(J - shift I)) from J's CSC arrays (``_band_lu_kernel``); None if the band is wide."""
    got = _band_factor(indptr, indices, data, shift)
    return None if got is None else got[0]


class ShiftInvert:
    """(J - sigma I)^-1 applied to vectors or blocks: a compiled band LU (``_band_lu_kernel``) on the banded pattern.

    The unknowns' order makes J banded (``DofMap.bandwidths``), so the factorisation is O(n b^2) and each
    solve O(n b), with b ~ 10 whatever N; falls back to SuperLU when the band is wide.
    """

    def __init__(self, J: sp.csc_matrix, sigma: float) -> None:
        J = J.tocsc()
        self.n, self.lu, self.band = J.shape[0], None, None
        got = _band_factor(J.indptr, J.indices, J.data, sigma)
        if got is not None and got[0] != 0:
            self.band = got[1:]
        else:
            self.lu = spla.splu((J - sigma * sp.identity(self.n, format="csc")).tocsc())

    def solve(self, B: np.ndarray) -> np.ndarray:
        if self.band is None:
            return self.lu.solve(B)
        ab, piv, ml, mu = self.band
        X = np.array(B, dtype=float, order="C")  # a copy, solved in place
        _band_solve_kernel(ab, piv, ml, mu, X.reshape(self.n, -1))
        return X

    def operator(self) -> spla.LinearOperator:
        return spla.LinearOperator((self.n, self.n), matvec=self.solve, dtype=float)


WARM_MAX_N = 200_000  # above this many unknowns ARPACK seeks only the kept eigenvalues (no warm-start spares)
MARGIN = 8  # extra subspace vectors beyond the kept eigenvalues (warm starts)
WARM_ITERS = 6
WARM_TOL = 1e-9  # Ritz residual |J x - theta x| / |x| of the leading pair accepted, in units of rate_scale
WARM_TOL_REST = 1e-4  # ... of the other kept pairs (they only order the spectrum; their values are far more
#                       accurate than their residuals: Rayleigh-Ritz errors are quadratic in the residual)


_GEQRF, _ORGQR = sla.lapack.get_lapack_funcs(("geqrf", "orgqr"), (np.zeros((1, 1)),))


def _qr(B: np.ndarray) -> np.ndarray:
    """The orthonormal factor Q of B = Q R (n x m, n >= m): LAPACK dgeqrf + dorgqr, as ``np.linalg.qr`` computes
    it, without its per-call overhead (half of a 500 x 14 block's time)."""
    qr, tau, _, info = _GEQRF(B)
    if info:
        raise np.linalg.LinAlgError(f"dgeqrf: info {info}")
    q, _, info = _ORGQR(qr, tau, overwrite_a=1)
    if info:
        raise np.linalg.LinAlgError(f"dorgqr: info {info}")
    return q


def _warm_eigs(
    J: sp.csc_matrix, sigma: float, basis: np.ndarray, kk: int, scale: float
) -> tuple[np.ndarray, np.ndarray] | None:
    """The kk eigenvalues of J nearest sigma by subspace iteration on (J - sigma)^-1 from ``basis``.

    Returns (eigenvalues, new orthonormal basis) or None when not converged to WARM_TOL.
    """
    n, m = basis.shape
    if m < kk + MARGIN or n != J.shape[0]:
        return None
    lu = ShiftInvert(J, sigma)
    Q = basis
    for it in range(WARM_ITERS):
        Q = _qr(lu.solve(Q))
        if it == 0:
            continue  # one iteration from another point's subspace never reaches WARM_TOL (measured): no Ritz test
        JQ = J @ Q
        theta, S = np.linalg.eig(Q.T @ JQ)
        order = np.argsort(np.abs(theta - sigma))[:kk]
        S, theta = S[:, order], theta[order]
        lead = int(np.argmax(theta.real))
        x = Q @ S[:, lead]
        if np.linalg.norm(JQ @ S[:, lead] - theta[lead] * x) > WARM_TOL * scale * np.linalg.norm(x):
            continue  # the leading pair first: the block's residuals only once it has converged
        X = Q @ S
        res = np.linalg.norm(JQ @ S - X * theta, axis=0) / np.linalg.norm(X, axis=0)
        if res[lead] <= WARM_TOL * scale and res.max() <= WARM_TOL_REST * scale:
            return theta, Q
    return None


def stability(
    problem: Problem, r: np.ndarray, k: int = LEADING_K, v0: np.ndarray | None = None, warm: Stability | None = None
) -> Stability:
    """The k leading eigenvalues of the Jacobian at the steady state r, zero modes removed.

    ``warm``: a nearby state's result in the same unknowns (see the module docstring); ``v0``
    an ARPACK start vector.  Neither changes what is computed, only how fast.
    """
    J = problem.jac_matrix_at(r).tocsc()
    n = J.shape[0]
    scale = problem.model.rate_scale
    rigid = rigid_modes(problem, r)
    zero = zero_modes(J, rigid)
    kk = min(k + len(zero), n - 2)
    start = modes = None
    method = "dense"
    if n <= DENSE_MAX:
        vals = np.linalg.eigvals(J.toarray())
    else:
        sigma = 0.0137 * scale  # off every exact eigenvalue, near the slow end
        got = _warm_eigs(J, sigma, warm.basis, kk, scale) if warm is not None and warm.basis is not None else None
        if got is not None:
            vals, modes = got
            method = "warm"
        else:
            if v0 is None or v0.shape != (n,):
                v0 = (
                    warm.start
                    if warm is not None and warm.start is not None and warm.start.shape == (n,)
                    else _fixed_start(n)
                )
            m = min(kk + MARGIN if n <= WARM_MAX_N else kk, n - 2)  # spares for warm starts (not at huge n)
            opinv = ShiftInvert(J, sigma).operator()
            vals, vecs = spla.eigs(J, k=m, sigma=sigma, which="LM", tol=1e-10, maxiter=5000, v0=v0, OPinv=opinv)
            # the real span of the modes: the real part of each, the imaginary part once per conjugate pair
            modes = np.column_stack([vecs.real, vecs.imag[:, vals.imag > 1e-12 * scale]])
            vals = vals[np.argsort(np.abs(vals - sigma))[:kk]]
            method = "arpack"
        start = np.real(modes @ np.ones(modes.shape[1]))  # a mix of the leading modes
    vals = np.asarray(vals, complex)
    # Remove as many eigenvalues nearest 0 as there are exact zero modes.
    if zero:
        order = np.argsort(np.abs(vals))
        vals = np.delete(vals, order[: len(zero)])
    vals = vals[np.argsort(-vals.real)][:k]
    return Stability(
        vals, zero, scale, start, modes=modes, method=method, candidates=tuple(rigid), _orthonormal=method == "warm"
    )


def _jnorm(J: sp.csc_matrix) -> float:
    """max_j sum_i |J_ij|: the scale of 'J maps v to (nearly) zero'."""
    if not J.nnz:
        return 0.0
    c = np.concatenate(([0.0], np.cumsum(np.abs(J.data))))  # column sums from the CSC arrays, no copies of J
    return float(np.max(c[J.indptr[1:]] - c[J.indptr[:-1]]))


def zero_modes(J: sp.spmatrix, modes: dict[str, np.ndarray]) -> list[str]:
    """The names of the rigid motions ``modes`` (vectors in the unknowns, ``rigid_modes``) that are exact zero
    modes of J: |J v| <= 1e-9 |J|_1 |v|.  The one zero-mode rule (labels, the steady solver, branch switching)."""
    if not modes:
        return []
    J = J if isinstance(J, sp.csc_matrix) else sp.csc_matrix(J)
    jnorm = _jnorm(J)
    return [name for name, v in modes.items() if np.linalg.norm(J @ v) <= 1e-9 * jnorm * np.linalg.norm(v)]


def _fixed_start(n: int) -> np.ndarray:
    """A fixed, generic ARPACK start vector (reproducible results; no mode is missed by symmetry)."""
    return np.random.default_rng(20261216).standard_normal(n)


TIE = 1e-8  # sectors whose leading rates differ by less than TIE x |rate| (+ 1e-10 rate_scale) are tied


def full_space_stability(
    problem: Problem,
    r: np.ndarray,
    k: int = LEADING_K,
    symmetric: Stability | None = None,
    warm: Stability | None = None,
    problems: dict[tuple[int, int], Problem] | None = None,
) -> Stability:
    """Stability in the full space of a mirror-symmetric state r, sector by sector.

    At a state invariant under S1 and S2 the full-space Jacobian is block diagonal in the
    four sectors (chi1, chi2) of perturbations even or odd under each mirror, each block the
    size of the quarter problem.  The leading eigenvalue over the sectors is the full-space
    one, and its sector says which symmetry an instability breaks: (-1, -1) is odd under
    both mirrors, like a rigid rotation about z; (1, -1) like a translation along x.
    ``symmetric``: the (1, 1) result if already computed; ``warm``: a nearby state's full-space result;
    ``problems``: the sectors' problems if already built (``_sector_problems``).
    """
    c = problem.constraints
    vals, zero, leads = [], [], []
    per: dict = {}
    for sec in problem.model.sectors(c.symmetry):
        if sec == (1, 1) and symmetric is not None and c.sector == (1, 1):
            st = symmetric
        else:
            pr = problems.get(sec) if problems is not None else None
            st = stability(
                pr if pr is not None else Problem(problem.model, c.with_(sector=sec)),
                r,
                k,
                warm=warm.per_sector.get(sec) if warm is not None else None,
            )
        per[sec] = st
        vals.append(st.eigenvalues)
        zero += [f"{z} {sec}" for z in st.zero_modes] if sec != (1, 1) else st.zero_modes
        if st.eigenvalues.size:
            leads.append((st.leading.real, sec))
    allv = np.concatenate(vals) if vals else np.zeros(0, complex)
    allv = allv[np.argsort(-allv.real)][:k]
    scale = problem.model.rate_scale
    if not leads:
        return Stability(allv, zero, scale, per_sector=per)
    best = max(leads, key=lambda x: x[0])  # the first sector wins a tie: deterministic
    tol = TIE * abs(best[0]) + 1e-10 * scale
    tied = [sec for lead, sec in leads if best[0] - lead <= tol]
    return Stability(allv, zero, scale, None, best[1], tied, per_sector=per)


DECIDED = 1e-6
"""A computed label may be carried over only if its leading rates are farther than DECIDED x rate_scale from 0
(a state at a fold or a branch point is marginal: its neighbours' verdicts must be computed)."""

REFRESH = 8
"""Along a branch, the eigen-solver runs at least every REFRESH points even when no determinant changed sign."""

ZERO_SHIFT = 0.5 * DECIDED
"""|shift| / rate_scale of the tracked determinant det(J - shift I) of a sector with exact zero modes.

There det J is 0 up to round-off, so its sign says nothing.  det(J - s I) = prod_i (lambda_i - s) instead: the k
exact zero modes contribute (-s)^k, a fixed sign (a Jordan pair too: its two eigenvalues sit at 0), so the sign
flips exactly when a real eigenvalue crosses s.  s is chosen per sector at the computed point, between the
verdict's threshold (1e-9 rate_scale) and DECIDED rate_scale on the side that a change of verdict must cross:
a stable sector (every other eigenvalue below -DECIDED rate_scale) tracks s = -ZERO_SHIFT rate_scale, which a
real eigenvalue rising above 1e-9 rate_scale must cross; an unstable one s = +ZERO_SHIFT rate_scale, which its
positive real eigenvalue must cross to fall to <= 1e-9 rate_scale.  The sign is trusted only while the zero modes
stay exact: their residual |J v| / |v| at most ZERO_RES |s| (round-off far from s) at every carried point."""

ZERO_RES = 1e-2


def det_sign(J: sp.spmatrix, shift: float = 0.0) -> int:
    """sign(det(J - shift I)) from its band LU: the product of U's diagonal signs times the parity of the row
    interchanges; 0 if it is singular to working precision.  The one determinant sign (labels, and the
    brackets of ``bifurcation.locate_singular``: a second eigenvalue crossing can hide behind a pole of the
    bordered test function, the determinant's sign cannot)."""
    J = sp.csc_matrix(J)
    J.sum_duplicates()
    sign = _band_det_sign(J.indptr, J.indices, J.data, shift)
    if sign is None:  # a wide band: SuperLU
        try:
            lu = spla.splu((J - shift * sp.identity(J.shape[0], format="csc")).tocsc())
        except RuntimeError:  # exactly singular
            return 0
        d = lu.U.diagonal()
        return int(np.prod(np.sign(d))) * _parity(lu.perm_r) * _parity(lu.perm_c)
    return sign


def _parity(perm: np.ndarray) -> int:
    """+1 for an even permutation, -1 for an odd one."""
    perm = np.asarray(perm)
    seen = np.zeros(perm.size, bool)
    sign = 1
    for i in range(perm.size):  # cycles (only for the rare wide-band fallback)
        if not seen[i]:
            j, length = i, 0
            while not seen[j]:
                seen[j] = True
                j = perm[j]
                length += 1
            if length % 2 == 0:
                sign = -sign
    return sign


@dataclass(frozen=True)
class SectorDet:
    """What ``label`` tracks in one sector: sign(det(J - shift I)) and the exact zero modes it assumes."""

    sector: tuple[int, int]
    shift: float  # 0 without zero modes, else +/- ZERO_SHIFT rate_scale (see ZERO_SHIFT)
    sign: int
    zero_modes: tuple[str, ...] = ()
    others: tuple[str, ...] = ()  # the rigid motions the unknowns represent that are not zero modes


@dataclass(frozen=True)
class Label:
    """The stability verdict of a steady state: symmetric unknowns and (optionally) the full space.

    ``stable_full`` / ``leading_full`` are None when the full space was not asked for; the
    symmetric spectrum is part of the full one, so the full label is never better.
    ``sectors`` lists every symmetry sector tied for the leading full-space rate.
    ``dets``: per sector computed, the tracked determinant sign (``SectorDet``); only labels whose rates are
    clearly off zero carry over (``decided``); ``inferred``: the verdict was carried over from the
    previous point of a branch because no determinant changed sign (``label``), its rates not computed
    (``leading`` NaN, reported as null).
    """

    stable: bool
    leading: float
    stable_full: bool | None = None
    leading_full: float | None = None
    sectors: tuple[tuple[int, int], ...] = ()
    symmetric: Stability | None = field(default=None, repr=False, compare=False)  # for reuse
    full: Stability | None = field(default=None, repr=False, compare=False)  # for warm starts
    dets: tuple[SectorDet, ...] = ()
    inferred: int = 0  # points carried over since the last eigen-solve
    decided: bool = False  # the computed rates were clearly off zero (DECIDED): a verdict later points may inherit
    problems: dict = field(default_factory=dict, repr=False, compare=False)  # the sectors' problems (for reuse)

    @property
    def start(self) -> np.ndarray | None:
        """A Krylov start vector for the next, nearby state."""
        return self.symmetric.start if self.symmetric is not None else None

    def as_dict(self) -> dict:
        lead = None if self.inferred else self.leading
        out = {"stable": self.stable, "leading": lead}
        if self.stable_full is not None:
            out.update(stable_full=self.stable_full, leading_full=None if self.inferred else self.leading_full)
        return out


def _sector_problems(problem: Problem, full_space: bool, prev: dict | None = None) -> dict[tuple[int, int], Problem]:
    """``problem`` and (with ``full_space``) the other sectors' problems of its model, built once per label;
    ``prev``: the previous label's, reused when they belong to this very ``problem`` (an affine parameter's
    continuation labels every point in one problem)."""
    c = problem.constraints
    if not full_space:
        return {c.sector: problem}
    if prev and prev.get(c.sector) is problem and len(prev) > 1:
        return prev
    return {
        sec: problem if sec == c.sector else Problem(problem.model, c.with_(sector=sec))
        for sec in problem.model.sectors(c.symmetry)
    }


def _sector_det(pr: Problem, r: np.ndarray, d: SectorDet) -> tuple[int, bool]:
    """sign det(J - d.shift I) in ``pr``'s unknowns at r, and whether the zero-mode classification that the sign
    assumes still holds: ``d.zero_modes`` exact to ZERO_RES |shift| (far below the shift), ``d.others`` still
    not zero modes by ``stability``'s test (an eigenvalue reaching 0 there would be removed, not tracked)."""
    pat = pr.pattern
    data = pr.jac_at(r)
    sign = _band_det_sign(pat.indptr, pat.indices, data, d.shift)
    names = d.zero_modes + d.others
    J = on_pattern(pat, data) if sign is None or names else None
    if sign is None:
        sign = det_sign(J, d.shift)
    if not names:
        return sign, True
    cand = _rigid_candidates(r, names)
    for name in d.zero_modes:
        v = pr.free(cand[name])
        if np.linalg.norm(J @ v) > ZERO_RES * abs(d.shift) * np.linalg.norm(v):
            return sign, False
    if zero_modes(J, {name: pr.free(cand[name]) for name in d.others}):
        return sign, False
    return sign, True


def _track(pr: Problem, r: np.ndarray, st: Stability, sec: tuple[int, int], known: dict) -> tuple[SectorDet, bool]:
    """The tracked determinant of a computed sector, and whether its verdict may be carried over.

    ``known``: what a failed carry-over already computed at r (``_carried``)."""
    scale = pr.model.rate_scale
    margin = DECIDED * scale
    lead = st.leading.real
    decided = not st.eigenvalues.size or abs(lead) > margin
    zero = tuple(st.zero_modes)
    shift = 0.0
    if zero:
        shift = (ZERO_SHIFT if lead > 0 else -ZERO_SHIFT) * scale
        # no eigenvalue left near 0 (a Jordan partner of a zero mode would be): its sign would be round-off
        decided = decided and bool(st.eigenvalues.size) and bool(np.min(np.abs(st.eigenvalues)) > margin)
    d = SectorDet(sec, shift, 0, zero, tuple(x for x in st.candidates if x not in zero))
    got = known.get(d)
    sign, ok = got if got is not None else _sector_det(pr, r, d)
    return SectorDet(sec, shift, sign, d.zero_modes, d.others), decided and sign != 0 and ok


def _carried(probs: dict, r: np.ndarray, prev: tuple[SectorDet, ...], known: dict) -> tuple[SectorDet, ...] | None:
    """The previous point's tracked determinants at r, or None where one changed (or can no longer be trusted).

    Fills ``known`` (keyed by the SectorDet with sign 0) with what it computed."""
    out = []
    for d in prev:
        pr = probs.get(d.sector)
        if pr is None:
            return None
        sign, ok = _sector_det(pr, r, d)
        known[SectorDet(d.sector, d.shift, 0, d.zero_modes, d.others)] = (sign, ok)
        if sign != d.sign or not ok:
            return None
        out.append(d)
    return tuple(out)


def label(
    problem: Problem,
    r: np.ndarray,
    *,
    full_space: bool = False,
    symmetric: Stability | None = None,
    v0: np.ndarray | None = None,
    k: int = LEADING_K,
    warm: Label | None = None,
    track: bool = True,
) -> Label:
    """The one stability label: ``stability`` in ``problem``'s unknowns, then sector by sector.

    ``symmetric``: the result in ``problem``'s unknowns if already computed; ``warm``: the label of a
    nearby state in the same unknowns (a warm start, see the module docstring); ``v0`` an ARPACK start.

    With ``warm`` and ``track``, the sign of each sector's det J (det(J - s I) in a sector with exact zero
    modes, see ZERO_SHIFT) is compared with the previous point's: a real eigenvalue crossing zero (a fold, a
    symmetry-breaking pitchfork) flips it.  If none flipped, the verdict is carried over (``inferred``), at
    the cost of one band LU per sector; the eigen-solver runs where a sign changed, at least every
    ``REFRESH`` points, and whenever ``symmetric`` is given.
    A complex pair crossing the imaginary axis keeps the signs: it is caught at the next refresh.
    """
    # Only where the sectors are fully decomposed: a sector pair that is degenerate (the twist's) crosses
    # zero together, and in unknowns that combine them the two sign flips cancel.
    track = track and problem.constraints.symmetry == problem.model.finest_symmetry
    probs = _sector_problems(problem, full_space, warm.problems if warm is not None else None)
    known: dict = {}
    if track and warm is not None and symmetric is None and warm.dets and warm.decided and warm.inferred < REFRESH:
        if bool(warm.stable_full is not None) == full_space and {d.sector for d in warm.dets} == set(probs):
            dets = _carried(probs, r, warm.dets, known)
            if dets is not None:
                nan = float("nan")
                return Label(
                    warm.stable,
                    nan,
                    warm.stable_full,
                    None if warm.stable_full is None else nan,
                    (),
                    warm.symmetric,
                    warm.full,
                    dets,
                    warm.inferred + 1,
                    True,
                    probs,
                )
    sym = symmetric or stability(problem, r, k, v0, warm=warm.symmetric if warm is not None else None)
    sec0 = problem.constraints.sector
    if not full_space:
        dets, decided = (), False
        if track:
            d, decided = _track(problem, r, sym, sec0, known)
            dets = (d,)
        return Label(sym.stable, sym.leading.real, symmetric=sym, dets=dets, decided=decided, problems=probs)
    full = full_space_stability(
        problem, r, k, symmetric=sym, warm=warm.full if warm is not None else None, problems=probs
    )
    lead = max(full.leading.real, sym.leading.real)
    dets, decided = (), False
    if track:
        got = [_track(probs[sec], r, st, sec, known) for sec, st in full.per_sector.items()]
        dets = tuple(d for d, _ in got)
        decided = abs(sym.leading.real) > DECIDED * problem.model.rate_scale and all(ok for _, ok in got)
    return Label(
        sym.stable,
        sym.leading.real,
        bool(full.stable and sym.stable),
        lead,
        tuple(full.sectors),
        symmetric=sym,
        full=full,
        dets=dets,
        decided=decided,
        problems=probs,
    )
