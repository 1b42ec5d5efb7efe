"""Bordered singularity test functions (Govaerts' minimally augmented systems, as in MatCont).

For a square matrix M (m x m, sparse, banded) and bordering vectors b, c (the previous
point's left and right null vectors) solve

    [[M, b], [c^T, 0]] [v; g] = [0; 1],      [[M^T, c], [b^T, 0]] [w; g'] = [0; 1].

g = g' = det M / det [[M, b], [c^T, 0]] is smooth, zero exactly where M is singular (a
simple zero eigenvalue; the bordered matrix stays regular while b, c are not orthogonal
to the left / right null vectors) and changes sign there.  v, w are then the right and
left null vectors (c^T v = 1, b^T w = 1).  Differentiating M v + b g = 0 and using
w^T M = -g c^T, c^T dv = 0, w^T b = 1:

    dg/dz = -w^T (dM/dz) v          (z any unknown or parameter).

For M = J = dG/dy the y-gradient is one directional difference (D^2 G is symmetric):

    grad_y (w^T J(y) v) = [d/de J(y + e v)]^T w.

For a general matrix function M(y) (a symmetry sector's block of the Jacobian is not the
Jacobian of the equations solved) the gradient of y -> w^T M(y) v is a compressed
(coloured) difference over the dependence pattern of M's rows on y, a full difference,
or an analytic callback.  Near an eigenvalue lambda -> 0 with right / left eigenvectors
phi, psi, g ~ -lambda (c.phi)(psi.b) / (psi.phi): with b ~ w, c ~ v the sign of g is
-sign(lambda) sign(w.v).

The bordered solves use the bordering lemma with one SUNDIALS band LU of M (``BandLU``;
one of M^T for the transposed system) plus iterative refinement on the bordered matrix;
a zero pivot falls back to a sparse LU of the bordered matrix, and m <= ``dense_max``
uses a dense LU.  Updating b <- w / |w|, c <- v / |v| keeps the orientation (b_old.w = 1
> 0), so g keeps a continuous sign along a path.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .bordered import BandLU, new_context
from .errors import SolverError

STAGE = "singularity test function"
DENSE_MAX = 64  # m <= DENSE_MAX: dense LU of the bordered matrix

MFun = Callable[..., sp.spmatrix]  # M(y, *params) -> (m, m) sparse, fixed pattern
GradFun = Callable[[np.ndarray, tuple, np.ndarray, np.ndarray], np.ndarray]  # (y, params, v, w) -> d(w.M v)/dy


def _csc(M: sp.spmatrix) -> sp.csc_matrix:
    """M as a scipy CSC matrix: M itself if it is one (no second wrapper and format check)."""
    return M if type(M) is sp.csc_matrix else sp.csc_matrix(M)


def _well_conditioned(S: np.ndarray) -> bool:
    """cond(S) < 1e14; a 1 x 1 S without the SVD (its condition number is 1, or inf / nan at 0 / nan)."""
    if S.shape == (1, 1):
        s = float(S[0, 0])
        return s != 0.0 and math.isfinite(s)
    return bool(np.linalg.cond(S) < 1e14)


def _dense_lu(K: np.ndarray):
    """scipy's LU of a dense K; an exactly singular K raises SolverError."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", sla.LinAlgWarning)
        try:
            return sla.lu_factor(K, check_finite=False)
        except sla.LinAlgWarning as exc:
            raise SolverError(STAGE, None, f"bordered matrix singular: {exc}") from exc


class Bordered:
    """K = [[M, B], [C^T, D]] (M m x m sparse banded, B, C m x k, D k x k) by the bordering lemma.

    With the band LU of M: X = M^{-1} B, S = D - C^T X (k x k), then

        x_q = S^{-1} (r_q - C^T M^{-1} r_y),      x_y = M^{-1} r_y - X x_q,

    and ``refine`` steps of iterative refinement on K (near a singular M the elimination
    loses digits along the null vector; refinement restores them).  Falls back to a sparse
    LU of K on a zero pivot, an unconverged refinement or without ``lu``; m <= ``dense_max``
    uses a dense LU of K.
    """

    def __init__(
        self,
        M: sp.spmatrix,
        B: np.ndarray,
        C: np.ndarray,
        D: np.ndarray,
        lu: BandLU | None = None,
        dense_max: int = DENSE_MAX,
        rtol: float = 1e-11,
    ) -> None:
        self.M = _csc(M)
        m = self.M.shape[0]
        self.B = np.asarray(B, float).reshape(m, -1)
        k = self.B.shape[1]
        self.C = np.asarray(C, float).reshape(m, k)
        self.D = np.asarray(D, float).reshape(k, k)
        self.m, self.k, self.rtol = m, k, rtol
        self._lu = None
        self._kn: float | None = None
        if m <= dense_max:
            self.mode = "dense"
            self._lu = _dense_lu(self._dense())
        elif lu is not None and lu.factor(self.M) == 0:
            self.mode = "band"
            self.band = lu
            self.X = np.column_stack([lu.solve(self.B[:, j]) for j in range(k)])
            self.S = self.D - self.C.T @ self.X
            if not (np.all(np.isfinite(self.X)) and _well_conditioned(self.S)):
                self._sparse_lu()  # M numerically singular in a direction the borders do not fix
        else:
            self._sparse_lu()

    def _dense(self) -> np.ndarray:
        return np.block([[self.M.toarray(), self.B], [self.C.T, self.D]])

    def _sparse_lu(self) -> None:
        self.mode = "splu"
        K = sp.bmat([[self.M, sp.csc_matrix(self.B)], [sp.csc_matrix(self.C.T), sp.csc_matrix(self.D)]], format="csc")
        try:
            self._lu = spla.splu(K)
        except RuntimeError as exc:  # exactly singular
            raise SolverError(STAGE, None, f"bordered matrix singular: {exc}") from exc

    def _knorm(self) -> float:
        """max row sum of |K| (computed once)."""
        if self._kn is None:
            self._kn = self._row_sum_max()
        return self._kn

    def _row_sum_max(self) -> float:
        # |M|'s row sums from the CSC arrays, summed column by column as scipy's abs(M).sum(axis=1) does
        rows = np.bincount(self.M.indices, np.abs(self.M.data), minlength=self.m)
        top = rows + np.abs(self.B).sum(axis=1)
        bottom = np.abs(self.C).sum(axis=0) + np.abs(self.D).sum(axis=1)
        return float(max(top.max(initial=0.0), bottom.max(initial=0.0)))

    def matvec(self, x_y: np.ndarray, x_q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """K x."""
        return self.M @ x_y + self.B @ x_q, self.C.T @ x_y + self.D @ x_q

    def _eliminate(self, r_y: np.ndarray, r_q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        b = self.band.solve(r_y)
        rhs = r_q - self.C.T @ b
        x_q = rhs / self.S[0, 0] if self.k == 1 else np.linalg.solve(self.S, rhs)  # LAPACK's 1 x 1 solve divides
        return b - self.X @ x_q, x_q

    def solve(self, r_y: np.ndarray, r_q, refine: int = 2, check: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """K^{-1} (r_y, r_q); returns (x_y, x_q) with x_q of length k.  ``check``: verify the residual
        (else fall back to the sparse LU); off for a preconditioner, whose errors the Krylov solver removes."""
        r_y = np.asarray(r_y, float)
        r_q = np.atleast_1d(np.asarray(r_q, float))
        if self.mode != "band":
            if self.mode == "dense":
                x = sla.lu_solve(self._lu, np.append(r_y, r_q), check_finite=False)
            else:
                x = self._lu.solve(np.append(r_y, r_q))
            return x[: self.m], x[self.m :]
        x_y, x_q = self._eliminate(r_y, r_q)
        for _ in range(refine):
            a_y, a_q = self.matvec(x_y, x_q)
            d_y, d_q = self._eliminate(r_y - a_y, r_q - a_q)
            x_y, x_q = x_y + d_y, x_q + d_q
        if not check:
            return x_y, x_q
        a_y, a_q = self.matvec(x_y, x_q)
        err = max(np.max(np.abs(r_y - a_y)), np.max(np.abs(r_q - a_q)))
        size = self._knorm() * max(np.max(np.abs(x_y)), np.max(np.abs(x_q))) + max(
            np.max(np.abs(r_y)), np.max(np.abs(r_q))
        )
        if not np.isfinite(err) or err > self.rtol * size:
            self._sparse_lu()  # the elimination did not converge (M too close to singular)
            return self.solve(r_y, r_q)
        return x_y, x_q

    def transpose(self, lu: BandLU | None = None, dense_max: int = DENSE_MAX) -> Bordered:
        """K^T = [[M^T, C], [B^T, D^T]] (its own LU of M^T)."""
        if self.mode == "dense":
            out = object.__new__(Bordered)
            out.M, out.B, out.C, out.D = self.M.T.tocsc(), self.C, self.B, self.D.T
            out.m, out.k, out.rtol, out.mode = self.m, self.k, self.rtol, "dense"
            out._lu, out._kn = _dense_lu(out._dense()), None
            return out
        return Bordered(self.M.T, self.C, self.B, self.D.T, lu=lu, dense_max=dense_max, rtol=self.rtol)


@dataclass
class BorderedValue:
    """The test function at one matrix: g, right null vector v (c.v = 1), left w (b.w = 1)."""

    g: float
    v: np.ndarray
    w: np.ndarray
    mode: str = ""  # how the bordered systems were solved: dense / band / splu


def bordered_test(
    M: sp.spmatrix,
    b: np.ndarray,
    c: np.ndarray,
    lu: BandLU | None = None,
    lu_t: BandLU | None = None,
    dense_max: int = DENSE_MAX,
) -> BorderedValue:
    """g(M), v, w for the borders b, c (see the module docstring)."""
    m = M.shape[0]
    K = Bordered(M, b, c, np.zeros((1, 1)), lu=lu, dense_max=dense_max)
    v, g = K.solve(np.zeros(m), 1.0)
    w, g2 = K.transpose(lu_t, dense_max).solve(np.zeros(m), 1.0)
    return BorderedValue(float(0.5 * (g[0] + g2[0])), v, w, K.mode)


def param_derivative(
    f: Callable[[list], np.ndarray], params: Sequence[float], j: int, h: float, p_min: float = -np.inf
):
    """d f / d params[j]: central difference, or the one-sided second-order one if params[j] - h < p_min
    (a parameter bounded below, e.g. a stiffness >= 0)."""

    def at(dp: float):
        q = list(params)
        q[j] += dp
        return f(q)

    if params[j] - h < p_min:
        return (-3.0 * at(0.0) + 4.0 * at(h) - at(2.0 * h)) / (2.0 * h)
    return (at(h) - at(-h)) / (2.0 * h)


def dependence_bandwidth(m: int, n: int, q: int) -> sp.csr_matrix:
    """The dependence pattern "row i of M depends on y_k only for |k - i n/m| <= q" (m x n)."""
    centre = np.round(np.arange(m) * (n - 1) / max(m - 1, 1)).astype(int) if m != n else np.arange(m)
    offs = np.arange(-q, q + 1)
    rows = np.repeat(np.arange(m), offs.size)
    cols = (centre[:, None] + offs[None, :]).ravel()
    ok = (cols >= 0) & (cols < n)
    return sp.csr_matrix((np.ones(ok.sum(), bool), (rows[ok], cols[ok])), shape=(m, n))


def probe_dependence(M: MFun, y: np.ndarray, params: Sequence[float], step: float = 1e-6) -> sp.csr_matrix:
    """The dependence pattern of M's rows on y by perturbing one unknown at a time (n + 1 evaluations, once)."""
    y = np.asarray(y, float)
    M0 = sp.csr_matrix(M(y, *params))
    rows, cols = [], []
    for k in range(y.size):
        yk = y.copy()
        yk[k] += step * max(abs(y[k]), 1.0)
        d = (sp.csr_matrix(M(yk, *params)) - M0).tocoo()
        r = np.unique(d.row[d.data != 0.0])
        rows.append(r)
        cols.append(np.full(r.size, k))
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    return sp.csr_matrix((np.ones(rows.size, bool), (rows, cols)), shape=(M0.shape[0], y.size))


def colour_columns(dep: sp.spmatrix) -> tuple[np.ndarray, np.ndarray]:
    """Greedy colouring of y's unknowns so that no two of one colour share a row of ``dep`` (Curtis-Powell-Reid).

    Returns (colour per unknown, owner (ncolours, m): the unknown of that colour row i depends on, -1 if none).
    """
    dep = sp.csc_matrix(dep, dtype=bool)
    m, n = dep.shape
    adj = (dep.T.astype(np.int32) @ dep.astype(np.int32)).tocsr()
    colour = -np.ones(n, int)
    for k in range(n):
        used = colour[adj.indices[adj.indptr[k] : adj.indptr[k + 1]]]
        used = used[used >= 0]
        free = np.setdiff1d(np.arange(used.size + 1), used)
        colour[k] = free[0]
    ncol = int(colour.max()) + 1 if n else 0
    owner = -np.ones((ncol, m), int)
    coo = dep.tocoo()
    owner[colour[coo.col], coo.row] = coo.col
    return colour, owner


class SingularityTest:
    """g(y, params) = the bordered test function of M(y, *params), with its gradient.

    ``grad`` selects d/dy (w^T M(y) v) (with v, w fixed):
      "jacobian"    M = dG/dy: [d/de M(y + e v)]^T w, one central difference (2 M evaluations);
      "dependence"  a general M: compressed central differences over ``dependence`` (an int
                    bandwidth q: row i depends on y_k for |k - i| <= q, or an (m, n) pattern,
                    e.g. from ``probe_dependence``); 2 x (number of colours) M evaluations;
      "full"        one central difference per unknown (small n only);
      a callable    grad(y, params, v, w) -> the gradient (analytic).
    d/dp uses ``grad_p(y, params, v, w)`` if given, else a central difference per parameter.
    ``y_scale``, ``p_scale`` scale the difference steps (``step`` relative); ``p_min`` (per parameter) makes
    the parameter differences one-sided at a lower bound.
    """

    def __init__(
        self,
        M: MFun,
        *,
        grad: str | GradFun = "jacobian",
        dependence: int | sp.spmatrix | None = None,
        grad_p: GradFun | None = None,
        step: float = 1e-6,
        y_scale: float | np.ndarray = 1.0,
        p_scale: float | Sequence[float] = 1.0,
        p_min: float | Sequence[float] = -np.inf,
        dense_max: int = DENSE_MAX,
    ) -> None:
        if grad == "dependence" and dependence is None:
            raise ValueError("grad='dependence' needs a dependence bandwidth or pattern")
        self.M, self.grad, self.grad_p, self.step = M, grad, grad_p, float(step)
        self.dependence = dependence
        self.y_scale, self.p_scale, self.p_min = y_scale, p_scale, p_min
        self.dense_max = int(dense_max)
        self.b = self.c = None
        self.version = 0
        self._lu = self._lu_t = None
        self._colours: tuple | None = None
        self.counts = {"M": 0, "solves": 0}

    # --- borders ------------------------------------------------------------------
    def _band(self, m: int) -> tuple[BandLU | None, BandLU | None]:
        if m <= self.dense_max:
            return None, None
        if self._lu is None or self._lu.n != m:
            self.ctx = new_context()
            self._lu, self._lu_t = BandLU(self.ctx, m), BandLU(self.ctx, m)
        return self._lu, self._lu_t

    def matrix(self, y: np.ndarray, params: Sequence[float]) -> sp.csc_matrix:
        self.counts["M"] += 1
        return _csc(self.M(np.asarray(y, float), *params))

    def initialize(self, y: np.ndarray, params: Sequence[float], M: sp.spmatrix | None = None) -> None:
        """Borders from the singular vectors of M's smallest singular value (dense SVD, or inverse iteration)."""
        M = self.matrix(y, params) if M is None else _csc(M)
        m = M.shape[0]
        if m <= 400:
            U, _, Vt = np.linalg.svd(M.toarray())
            b, c = U[:, -1], Vt[-1]
        else:
            shift = 1e-12 * abs(M).max()
            lu = spla.splu((M + shift * sp.identity(m)).tocsc())
            c = b = np.cos(np.arange(m) + 0.5)
            for _ in range(4):
                c = lu.solve(c)
                c /= np.linalg.norm(c)
                b = lu.solve(b, trans="T")
                b /= np.linalg.norm(b)
        self.set_borders(b, c)

    def set_borders(self, b: np.ndarray, c: np.ndarray) -> None:
        self.b = np.asarray(b, float) / np.linalg.norm(b)
        self.c = np.asarray(c, float) / np.linalg.norm(c)
        self.version += 1  # values cached by callers are stale now

    def update(self, tv: BorderedValue) -> None:
        """New borders b = w / |w|, c = v / |v| (orientation kept: b_old.w = 1)."""
        self.set_borders(tv.w, tv.v)

    # --- value and gradient ---------------------------------------------------------
    def value(self, y: np.ndarray, params: Sequence[float], M: sp.spmatrix | None = None) -> BorderedValue:
        params = tuple(float(p) for p in np.atleast_1d(params))
        M = self.matrix(y, params) if M is None else _csc(M)
        if self.b is None:
            self.initialize(y, params, M)
        lu, lu_t = self._band(M.shape[0])
        self.counts["solves"] += 1
        return bordered_test(M, self.b, self.c, lu, lu_t, self.dense_max)

    def __call__(self, y: np.ndarray, params: Sequence[float]) -> float:
        return self.value(y, params).g

    def _h(self, n: int) -> np.ndarray:
        return self.step * np.broadcast_to(np.asarray(self.y_scale, float), (n,))

    def gradient(self, y: np.ndarray, params: Sequence[float], tv: BorderedValue) -> tuple[np.ndarray, np.ndarray]:
        """(dg/dy, dg/dp) at (y, params) with v, w of ``tv``: -w^T (dM/dz) v."""
        y = np.asarray(y, float)
        params = tuple(float(p) for p in np.atleast_1d(params))
        v, w = tv.v, tv.w
        if callable(self.grad):
            gy = np.asarray(self.grad(y, params, v, w), float)
        elif self.grad == "jacobian":
            h = float(np.max(self._h(y.size))) / max(np.max(np.abs(v)), 1e-300)
            dM = (self.matrix(y + h * v, params) - self.matrix(y - h * v, params)) / (2.0 * h)
            gy = dM.T @ w
        elif self.grad in ("dependence", "full"):
            gy = self._coloured(y, params, v, w)
        else:
            raise ValueError(f"unknown grad {self.grad!r}")
        if self.grad_p is not None:
            gp = np.asarray(self.grad_p(y, params, v, w), float)
        else:
            ps = np.broadcast_to(np.asarray(self.p_scale, float), (len(params),))
            lo = np.broadcast_to(np.asarray(self.p_min, float), (len(params),))
            gp = np.zeros(len(params))
            for j in range(len(params)):
                h = self.step * max(abs(params[j]), ps[j])
                gp[j] = param_derivative(lambda q: w @ (self.matrix(y, q) @ v), params, j, h, lo[j])
        return -gy, -gp

    def _coloured(self, y: np.ndarray, params: tuple, v: np.ndarray, w: np.ndarray) -> np.ndarray:
        n = y.size
        if self._colours is None or self._colours[0].size != n:
            m = w.size
            if self.grad == "full":
                dep = sp.csr_matrix(np.ones((m, n), bool))
            elif isinstance(self.dependence, (int, np.integer)):
                dep = dependence_bandwidth(m, n, int(self.dependence))
            else:
                dep = sp.csr_matrix(self.dependence)
            self._colours = colour_columns(dep)
        colour, owner = self._colours
        h = self._h(n)
        out = np.zeros(n)
        for cidx in range(owner.shape[0]):
            d = np.where(colour == cidx, h, 0.0)
            dMv = (self.matrix(y + d, params) - self.matrix(y - d, params)) @ v / 2.0
            r = w * dMv  # row i: h_k d(w_i (M v)_i)/dy_k for its one unknown k of this colour
            own = owner[cidx]
            ok = own >= 0
            out += np.bincount(own[ok], r[ok], minlength=n)
        return out / h


def quadratic_coefficient(
    J: MFun, y: np.ndarray, params: Sequence[float], v: np.ndarray, w: np.ndarray, step: float = 1e-5
) -> float:
    """w^T D^2 G[v, v] = w^T [d/de J(y + e v)] v (central difference): the fold's quadratic normal-form
    coefficient, normalised by |w| |v|^2; it vanishes (and changes sign) at a cusp."""
    y = np.asarray(y, float)
    h = step / max(np.max(np.abs(v)), 1e-300)
    dJv = (J(y + h * v, *params) @ v - J(y - h * v, *params) @ v) / (2.0 * h)
    return float(w @ dJv) / (np.linalg.norm(w) * np.linalg.norm(v) ** 2)
