"""The continuation corrector: KINSOL (sundials4py) on the bordered system, band structure kept.

For a family of equilibria G(y, p) = 0 (y in R^n, p a scalar parameter) the
pseudo-arclength corrector solves the n + 1 equations

    G(y, p) = 0,      <t, (y, p) - (y_pred, p_pred)> = 0,

where t = (t_y, t_p) is the unit tangent and <., .> the arclength metric

    <a, b> = sum_k w_y,k^2 a_y,k b_y,k + w_p^2 a_p b_p,   w_y = 1 / (y_scale sqrt(n)),  w_p = 1 / p_scale.

The Newton matrix of the bordered system is M = [[J, G_p], [c_y^T, c_p]] with
J = dG/dy (banded), G_p = dG/dp and c = (w_y^2 t_y, w_p^2 t_p).  M is not banded,
so KINSOL runs an iterative linear solver (SPGMR, right preconditioned) with the
exact product M v, and the preconditioner solves M x = v *exactly* by block
elimination with one band LU of J per Newton step (SUNDIALS band matrix and
``SUNLinSol_Band`` through ``SUNLinSolSetup`` / ``SUNLinSolSolve``):

    J a = G_p (once per setup),  J b = v_y,  x_p = (v_p - c_y.b) / (c_p - c_y.a),  x_y = b - a x_p.

So GMRES converges in one iteration and every Newton step is O(n).  Near a fold J
is nearly singular but M is not; the elimination loses a little accuracy there,
which GMRES removes (a second Krylov iteration at most).  If the band LU meets an
exactly zero pivot, the preconditioner falls back to a sparse LU of M itself
(scipy ``splu``), still O(n) in fill for a banded J with one border.

The same elimination gives the tangent: [[J, G_p], [c(t_prev)^T]] t = (0, 1), so the
new tangent has <t_prev, t> > 0 (the orientation is continued through folds).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from sundials4py import core, kinsol

from ..model.dofs import csc_bandwidths
from .errors import SolverError
from .polish import band_index

STAGE = "continuation corrector (KINSOL)"

GFun = Callable[[np.ndarray, float], np.ndarray]
JFun = Callable[[np.ndarray, float], sp.spmatrix]


def finite_difference_Gp(G: GFun, *, step: float = 1e-6, scale: float = 1.0) -> GFun:
    """dG/dp by a central difference with h = step * max(|p|, scale)."""

    def Gp(y: np.ndarray, p: float) -> np.ndarray:
        h = step * max(abs(p), scale)
        return (np.asarray(G(y, p + h)) - np.asarray(G(y, p - h))) / (2.0 * h)

    return Gp


class BandLU:
    """One band LU of a scipy sparse matrix (fixed pattern), in SUNDIALS band storage.

    The CSC pattern is scattered into band storage through a precomputed index
    (column j, row i -> j * ldim + i - j + smu), as in ``polish``.  A new pattern
    (or wider band) rebuilds the matrix and the solver.
    """

    def __init__(self, ctx, n: int) -> None:
        self.ctx, self.n = ctx, n
        self.x = core.N_VNew_Serial(n, ctx)
        self.b = core.N_VNew_Serial(n, ctx)
        self._key: tuple | None = None
        self.A = self.LS = None
        self.factored = False
        self.factorizations = 0

    def _build(self, J: sp.csc_matrix) -> None:
        ml, mu = csc_bandwidths(J.indptr, J.indices)
        self.A = core.SUNBandMatrix(self.n, mu, ml, self.ctx)  # mu first
        self.LS = core.SUNLinSol_Band(self.x, self.A, self.ctx)
        flag = core.SUNLinSolInitialize(self.LS)
        if flag:
            raise SolverError(STAGE, flag, "SUNLinSolInitialize (band) failed")
        self._index = band_index(J, self.A)
        self.ml, self.mu = ml, mu

    def factor(self, J: sp.spmatrix) -> int:
        """Fill and factor; returns SUNDIALS' flag (0: ok, > 0: zero pivot at that column)."""
        if not isinstance(J, sp.csc_matrix):
            J = sp.csc_matrix(J)
        if not J.has_canonical_format:
            J = J.copy()  # the caller's matrix stays as it was
            J.sum_duplicates()
        key = self._key
        if key is None or not (np.array_equal(key[0], J.indptr) and np.array_equal(key[1], J.indices)):
            self._build(J)
            self._key = (J.indptr.copy(), J.indices.copy())
        data = core.SUNBandMatrix_Data(self.A)
        data[:] = 0.0
        data[self._index] = J.data
        flag = int(core.SUNLinSolSetup(self.LS, self.A))
        self.factored = flag == 0
        self.factorizations += 1
        return flag

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """J^{-1} rhs with the last factorization."""
        core.N_VGetArrayPointer(self.b)[:] = rhs
        flag = core.SUNLinSolSolve(self.LS, self.A, self.x, self.b, 0.0)
        if flag:
            raise SolverError(STAGE, int(flag), "SUNLinSolSolve (band) failed")
        return core.N_VGetArrayPointer(self.x).copy()


@dataclass
class CorrectorResult:
    """A converged corrector solve: the point (y, p) and KINSOL's counters."""

    y: np.ndarray
    p: float
    residual: float  # max |G| / f_scale
    iters: int
    stats: dict = field(default_factory=dict)


class BorderedSystem:
    """The block elimination for M = [[J, G_p], [c_y^T, c_p]] at one point (y, p)."""

    def __init__(self, lu: BandLU, J: sp.spmatrix, Gp: np.ndarray) -> None:
        self.J = J if isinstance(J, sp.csc_matrix) else sp.csc_matrix(J)
        self.Gp = np.asarray(Gp, float)
        self.lu = lu
        self.banded = lu.factor(self.J) == 0
        self.a = lu.solve(self.Gp) if self.banded else None
        self._splu: dict[bytes, object] = {}

    def matvec(self, c_y: np.ndarray, c_p: float, x_y: np.ndarray, x_p: float) -> tuple[np.ndarray, float]:
        """M x."""
        return self.J @ x_y + self.Gp * x_p, float(c_y @ x_y + c_p * x_p)

    def _fallback(self, c_y: np.ndarray, c_p: float, v_y: np.ndarray, v_p: float) -> tuple[np.ndarray, float]:
        key = c_y.tobytes() + np.float64(c_p).tobytes()
        lu = self._splu.get(key)
        if lu is None:
            M = sp.bmat([[self.J, self.Gp[:, None]], [c_y[None, :], np.array([[c_p]])]], format="csc")
            lu = spla.splu(M)
            self._splu = {key: lu}
        x = lu.solve(np.append(v_y, v_p))
        return x[:-1], float(x[-1])

    def solve(
        self, c_y: np.ndarray, c_p: float, v_y: np.ndarray, v_p: float, refine: int = 0
    ) -> tuple[np.ndarray, float]:
        """M^{-1} (v_y, v_p) by block elimination (one band solve), ``refine`` refinement steps."""
        if not self.banded:
            return self._fallback(c_y, c_p, v_y, v_p)
        x_y, x_p = self._eliminate(c_y, c_p, v_y, v_p)
        for _ in range(refine):
            r_y, r_p = self.matvec(c_y, c_p, x_y, x_p)
            d_y, d_p = self._eliminate(c_y, c_p, v_y - r_y, v_p - r_p)
            x_y, x_p = x_y + d_y, x_p + d_p
        return x_y, x_p

    def _eliminate(self, c_y, c_p, v_y, v_p):
        b = self.lu.solve(v_y)
        x_p = (v_p - c_y @ b) / (c_p - c_y @ self.a)
        return b - self.a * x_p, float(x_p)


def new_context():
    """A SUNDIALS context with the error handlers cleared (failures come back as flags)."""
    flag, ctx = core.SUNContext_Create(core.SUN_COMM_NULL)
    if flag:
        raise SolverError(STAGE, flag, "SUNContext_Create failed")
    core.SUNContext_ClearErrHandlers(ctx)
    return ctx


class KrylovNewton:
    """KINSOL Newton on F(u) = 0, u in R^(n+k), with SPGMR right-preconditioned by an exact factorisation and the
    exact Jacobian product: the one SUNDIALS set-up of the bordered solvers (``BorderedCorrector``,
    ``bifurcation.ExtendedNewton``).  A setup per Newton step (exact Newton), eta constant.

    Subclasses give ``_residual(u, f) -> bool`` (fill f; False if not finite: KINSOL may shorten the step),
    ``_setup(u)`` (linearise and factor at u: ``_sys``, ``_sys_u``), ``_precondition(v)`` and ``_product(v, out)``
    (both on the (n+k,) arrays, v in place).  ``counted`` names the ``counts`` entries the callbacks add to.
    Callback exceptions are re-raised after KINSol returns (``_kinsol``).
    """

    counted: dict[str, str] = {}

    def __init__(
        self,
        n: int,
        k: int,
        *,
        u_weight: np.ndarray,
        f_weight: np.ndarray,
        ftol: float,
        max_iters: int,
        maxl: int,
        eta: float,
        stage: str,
    ) -> None:
        self.n, self.k, self.ftol, self.stage = int(n), int(k), float(ftol), stage
        self.ctx = new_context()
        m = self.n + self.k
        self.u = core.N_VNew_Serial(m, self.ctx)
        self.uscale = core.N_VNew_Serial(m, self.ctx)
        self.fscale = core.N_VNew_Serial(m, self.ctx)
        core.N_VGetArrayPointer(self.uscale)[:] = u_weight
        core.N_VGetArrayPointer(self.fscale)[:] = f_weight
        self.lu = BandLU(self.ctx, self.n)
        self.LS = core.SUNLinSol_SPGMR(self.u, core.SUN_PREC_RIGHT, maxl, self.ctx)
        self._sys = None
        self._sys_u: np.ndarray | None = None
        self._error: BaseException | None = None
        count = self._count

        def sysfn(uv, fv, _ud):
            try:
                ok = self._residual(core.N_VGetArrayPointer(uv), core.N_VGetArrayPointer(fv))
                count("residual")
                return 0 if ok else 1
            except Exception as exc:  # noqa: BLE001 - reported after KINSol returns
                self._error = exc
                return -1

        def psetup(uv, _us, _fv, _fs, _ud):
            try:
                self._setup(core.N_VGetArrayPointer(uv).copy())
                count("setup")
                return 0
            except Exception as exc:  # noqa: BLE001
                self._error = exc
                return -1

        def psolve(_uv, _us, _fv, _fs, vv, _ud):
            try:
                self._precondition(core.N_VGetArrayPointer(vv))
                count("precondition")
                return 0
            except Exception as exc:  # noqa: BLE001
                self._error = exc
                return -1

        def jtimes(vv, Jvv, uv, _ud):
            try:
                u = core.N_VGetArrayPointer(uv)
                if self._sys_u is None or not np.array_equal(u, self._sys_u):
                    self._setup(u.copy())
                self._product(core.N_VGetArrayPointer(vv), core.N_VGetArrayPointer(Jvv))
                count("product")
                return 0, 0
            except Exception as exc:  # noqa: BLE001
                self._error = exc
                return -1, 0

        self._callbacks = (sysfn, psetup, psolve, jtimes)
        self.kin = kinsol.KINCreate(self.ctx)
        self.mem = self.kin.get()
        for name, flag in (
            ("KINInit", kinsol.KINInit(self.mem, sysfn, self.u)),
            ("KINSetLinearSolver", kinsol.KINSetLinearSolver(self.mem, self.LS, None)),
            ("KINSetPreconditioner", kinsol.KINSetPreconditioner(self.mem, psetup, psolve)),
            ("KINSetJacTimesVecFn", kinsol.KINSetJacTimesVecFn(self.mem, jtimes)),
            ("KINSetMaxSetupCalls", kinsol.KINSetMaxSetupCalls(self.mem, 1)),  # exact Newton
            ("KINSetFuncNormTol", kinsol.KINSetFuncNormTol(self.mem, ftol)),
            ("KINSetScaledStepTol", kinsol.KINSetScaledStepTol(self.mem, 1e-15)),
            ("KINSetNumMaxIters", kinsol.KINSetNumMaxIters(self.mem, max_iters)),
            ("KINSetEtaForm", kinsol.KINSetEtaForm(self.mem, kinsol.KIN_ETACONSTANT)),
            ("KINSetEtaConstValue", kinsol.KINSetEtaConstValue(self.mem, eta)),
        ):
            if flag < 0:
                raise SolverError(stage, flag, f"{name} failed")

    def _count(self, event: str) -> None:
        key = self.counted.get(event)
        if key is not None:
            self.counts[key] += 1

    def _kinsol(self, u0: np.ndarray) -> tuple[np.ndarray, int, int, int]:
        """KINSOL from u0: (u, flag, Newton iterations, linear iterations); a callback's exception re-raised."""
        core.N_VGetArrayPointer(self.u)[:] = u0
        self._error, self._sys_u = None, None
        flag = int(kinsol.KINSol(self.mem, self.u, kinsol.KIN_NONE, self.uscale, self.fscale))
        self.counts["solves"] += 1
        if self._error is not None:
            err, self._error = self._error, None
            if isinstance(err, SolverError):
                raise err
            raise SolverError(self.stage, flag, f"callback raised {type(err).__name__}: {err}") from err
        iters = int(kinsol.KINGetNumNonlinSolvIters(self.mem)[1])  # counters restart per KINSol
        lin = int(kinsol.KINGetNumLinIters(self.mem)[1])
        self.counts["newton_iters"] += iters
        self.counts["lin_iters"] += lin
        if flag < 0:
            raise SolverError(self.stage, flag, kinsol.KINGetReturnFlagName(flag))
        return core.N_VGetArrayPointer(self.u).copy(), flag, iters, lin


class BorderedCorrector(KrylovNewton):
    """KINSOL Newton on (G(y, p) = 0, <t, z - z_pred> = 0), SPGMR with the exact bordered preconditioner.

    G(y, p) -> (n,), J(y, p) -> scipy sparse (n, n) on a fixed banded pattern,
    Gp(y, p) -> (n,) (default: central difference).  ``y_scale`` (scalar or (n,)),
    ``p_scale`` set the arclength metric and KINSOL's u-scaling; ``f_scale`` the
    residual scale: converged when max|G| / f_scale <= ``ftol``.  All SUNDIALS
    objects live on ``self``; reuse one corrector for a whole branch.
    """

    def __init__(
        self,
        G: GFun,
        J: JFun,
        n: int,
        Gp: GFun | None = None,
        *,
        y_scale: float | np.ndarray = 1.0,
        p_scale: float = 1.0,
        f_scale: float = 1.0,
        ftol: float = 1e-10,
        max_iters: int = 10,
        maxl: int = 5,
        eta: float = 1e-8,
    ) -> None:
        self.G, self.J, self.n = G, J, int(n)
        self.Gp = Gp or finite_difference_Gp(G, scale=p_scale)
        self.ftol, self.f_scale = ftol, float(f_scale)
        self.y_scale = np.broadcast_to(np.asarray(y_scale, float), (self.n,)).copy()
        self.p_scale = float(p_scale)
        self.wy2 = 1.0 / (self.y_scale**2 * max(self.n, 1))  # w_y^2
        self.wp2 = 1.0 / self.p_scale**2
        self.counts = {
            "G": 0,
            "J": 0,
            "Gp": 0,
            "psetup": 0,
            "psolve": 0,
            "jtimes": 0,
            "solves": 0,
            "newton_iters": 0,
            "lin_iters": 0,
            "fallback_lu": 0,
        }
        u_w = np.append(1.0 / self.y_scale, 1.0 / self.p_scale)
        f_w = np.append(np.full(self.n, 1.0 / self.f_scale), 1.0)  # the arclength row is already in units of s
        opts = dict(ftol=ftol, max_iters=max_iters, maxl=maxl, eta=eta, stage=STAGE)
        super().__init__(self.n, 1, u_weight=u_w, f_weight=f_w, **opts)
        # The bordered row and predictor of the current solve.
        self.c_y = np.zeros(self.n)
        self.c_p = 1.0
        self.z_pred = np.zeros(self.n + 1)
        self._last_g: tuple[np.ndarray, np.ndarray] | None = None  # (u, G) of the last system evaluation

    counted = {"setup": "psetup", "precondition": "psolve", "product": "jtimes"}

    def _residual(self, u: np.ndarray, f: np.ndarray) -> bool:
        y, p = u[: self.n], float(u[self.n])
        g = np.asarray(self.G(y, p), float)
        self.counts["G"] += 1
        if not np.all(np.isfinite(g)):
            return False  # recoverable: KINSOL may shorten the step
        f[: self.n] = g
        self._last_g = (u.copy(), g)
        dz = u - self.z_pred
        f[self.n] = self.c_y @ dz[: self.n] + self.c_p * dz[self.n]
        return True

    def _precondition(self, v: np.ndarray) -> None:
        x_y, x_p = self._sys.solve(self.c_y, self.c_p, v[: self.n].copy(), float(v[self.n]))
        v[: self.n] = x_y
        v[self.n] = x_p

    def _product(self, v: np.ndarray, out: np.ndarray) -> None:
        a, b = self._sys.matvec(self.c_y, self.c_p, v[: self.n], float(v[self.n]))
        out[: self.n] = a
        out[self.n] = b

    # --- linear algebra ---------------------------------------------------------
    def _setup(self, u: np.ndarray) -> None:
        y, p = u[: self.n], float(u[self.n])
        J = self.J(y, p)
        Gp = self.Gp(y, p)
        self.counts["J"] += 1
        self.counts["Gp"] += 1
        self._sys = BorderedSystem(self.lu, J, Gp)
        if not self._sys.banded:
            self.counts["fallback_lu"] += 1
        self._sys_u = u

    def metric(self, a_y: np.ndarray, a_p: float, b_y: np.ndarray, b_p: float) -> float:
        """The arclength inner product <a, b>."""
        return float(np.sum(self.wy2 * a_y * b_y) + self.wp2 * a_p * b_p)

    def norm(self, a_y: np.ndarray, a_p: float) -> float:
        return float(np.sqrt(self.metric(a_y, a_p, a_y, a_p)))

    def system(self, y: np.ndarray, p: float) -> BorderedSystem:
        """The factored bordered system at (y, p) (one band LU; none if the last one was at this very point,
        e.g. the tangent at a point whose polishing step was not kept)."""
        u = np.append(np.asarray(y, float), p)
        if self._sys is None or self._sys_u is None or not np.array_equal(u, self._sys_u):
            self._setup(u)
        return self._sys

    def tangent(
        self, y: np.ndarray, p: float, t_prev: tuple[np.ndarray, float] | None = None, direction: int = 1
    ) -> tuple[np.ndarray, float]:
        """The unit tangent at the solution (y, p): null vector of [J G_p].

        With ``t_prev`` it solves [[J, G_p], [c(t_prev)]] t = (0, 1), so <t_prev, t> > 0;
        without, t_prev = (0, direction) (not at a fold).
        """
        if t_prev is None:
            t_prev = (np.zeros(self.n), float(direction))
        sysm = self.system(y, p)
        c_y, c_p = self.wy2 * t_prev[0], self.wp2 * t_prev[1]
        t_y, t_p = sysm.solve(c_y, c_p, np.zeros(self.n), 1.0, refine=1)
        nrm = self.norm(t_y, t_p)
        return t_y / nrm, t_p / nrm

    # --- the Newton solve -----------------------------------------------------------
    def solve(
        self,
        y_pred: np.ndarray,
        p_pred: float,
        t_y: np.ndarray,
        t_p: float,
        y0: np.ndarray | None = None,
        p0: float | None = None,
        polish: int = 0,
    ) -> CorrectorResult:
        """Newton from (y0, p0) (default: the predictor) on G = 0 and <t, z - z_pred> = 0.

        ``polish`` extra Newton steps after KINSOL's convergence (each kept only if it lowers
        max|G|): for located points (folds, events), whose p would otherwise carry the
        residual's error amplified by the near-singular J (|dp| ~ <psi, G> / <psi, G_p>).
        """
        wall0 = time.perf_counter()
        self.c_y = self.wy2 * np.asarray(t_y, float)
        self.c_p = self.wp2 * float(t_p)
        self.z_pred = np.append(np.asarray(y_pred, float), float(p_pred))
        u0 = np.append(y_pred if y0 is None else y0, p_pred if p0 is None else p0)
        self._last_g = None
        u, flag, iters, lin = self._kinsol(u0)
        y, p = u[: self.n], float(u[self.n])
        last = self._last_g
        if last is not None and np.array_equal(last[0], u):  # KINSOL's last residual was at the solution
            g = last[1]
        else:
            g = np.asarray(self.G(y, p), float)
        self._last_g = None
        res = float(np.max(np.abs(g)) / self.f_scale) if g.size else 0.0
        arc = abs(self.c_y @ (y - y_pred) + self.c_p * (p - p_pred))
        if not np.isfinite(res) or res > 10.0 * self.ftol or arc > 10.0 * self.ftol:
            raise SolverError(
                STAGE,
                flag,
                f"{kinsol.KINGetReturnFlagName(flag)}: residual {res:.2e}"
                f" (asked {self.ftol:.0e}), arclength row {arc:.1e}",
            )
        for _ in range(polish):
            sysm = self.system(y, p)
            h_arc = self.c_y @ (y - y_pred) + self.c_p * (p - p_pred)
            d_y, d_p = sysm.solve(self.c_y, self.c_p, g, h_arc, refine=1)
            y2, p2 = y - d_y, p - d_p
            g2 = np.asarray(self.G(y2, p2), float)
            res2 = float(np.max(np.abs(g2)) / self.f_scale)
            if not res2 < res:
                break
            y, p, g, res = y2, p2, g2, res2
        return CorrectorResult(y, p, res, iters, {"lin_iters": lin, "flag": flag, "wall": time.perf_counter() - wall0})

    def solve_at(self, y0: np.ndarray, p: float) -> CorrectorResult:
        """Newton in y at fixed p (the bordered row t = (0, 1)): polish a starting point."""
        return self.solve(np.asarray(y0, float), p, np.zeros(self.n), 1.0)
