"""Newton polish: KINSOL (sundials4py) on S f(A y + b) = 0 with the analytic band Jacobian.

The Jacobian's CSC data (``Problem.jac``) is scattered into SUNDIALS band storage
through a precomputed index (column j, row i -> j * ldim + i - j + smu), so each
Newton step costs one vectorised fill and one band LU.  The function norm is
scaled by 1 / force_scale, so ``ftol`` bounds max|dy/dt| / force_scale.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from sundials4py import core, kinsol

from ..model.problem import Problem
from .errors import SolverError


def band_index(pattern, A) -> np.ndarray:
    """Where each CSC entry of ``pattern`` lies in the storage of the SUNDIALS band matrix ``A``
    (column j, row i -> j * ldim + i - j + smu), for writing a Jacobian straight into it."""
    ldim = core.SUNBandMatrix_LDim(A)
    smu = core.SUNBandMatrix_StoredUpperBandwidth(A)
    cols = np.repeat(np.arange(pattern.shape[1]), np.diff(pattern.indptr))
    return cols * ldim + (pattern.indices - cols + smu)


@dataclass
class PolishResult:
    y: np.ndarray
    residual: float
    stats: dict = field(default_factory=dict)


class NewtonPolisher:
    """A reusable KINSOL setup for one ``Problem`` (all SUNDIALS objects kept alive)."""

    def __init__(
        self,
        problem: Problem,
        *,
        ftol: float = 1e-10,
        max_iters: int = 50,
        line_search: bool = True,
        extra_step: bool = True,
    ) -> None:
        self.problem = problem
        self.ftol = ftol
        self.max_iters = max_iters
        self.extra_step = extra_step
        n = problem.dofs.n
        self.n = n
        flag, self.ctx = core.SUNContext_Create(core.SUN_COMM_NULL)
        if flag:
            raise SolverError("polish (KINSOL)", flag, "SUNContext_Create failed")
        # Failures are reported through the returned flag (SolverError), not printed.
        core.SUNContext_ClearErrHandlers(self.ctx)
        ml, mu = problem.bandwidths()
        self.u = core.N_VNew_Serial(n, self.ctx)
        self.A = core.SUNBandMatrix(n, mu, ml, self.ctx)
        self.LS = core.SUNLinSol_Band(self.u, self.A, self.ctx)
        self._band_index = band_index(problem.pattern, self.A)
        self.njev = 0
        self.nfev = 0

        self._last_u = np.empty(n)
        self._last_f = np.empty(n)

        def sysfn(uv, fv, _):
            self.nfev += 1
            u, f = core.N_VGetArrayPointer(uv), core.N_VGetArrayPointer(fv)
            self.problem.rhs_into(u, f)
            self._last_u[:] = u  # the final residual without another rhs call
            self._last_f[:] = f
            return 0

        def jacfn(uv, fv, J, _ud, _t1, _t2):
            self.njev += 1
            self.problem.jac_into(core.N_VGetArrayPointer(uv), core.SUNBandMatrix_Data(J), self._band_index)
            return 0

        self._sysfn, self._jacfn = sysfn, jacfn
        self.kin = kinsol.KINCreate(self.ctx)
        self.mem = self.kin.get()
        for name, flag in (
            ("KINInit", kinsol.KINInit(self.mem, sysfn, self.u)),
            ("KINSetLinearSolver", kinsol.KINSetLinearSolver(self.mem, self.LS, self.A)),
            ("KINSetJacFn", kinsol.KINSetJacFn(self.mem, jacfn)),
            ("KINSetFuncNormTol", kinsol.KINSetFuncNormTol(self.mem, ftol)),
            ("KINSetScaledStepTol", kinsol.KINSetScaledStepTol(self.mem, 1e-15)),
            ("KINSetMaxSetupCalls", kinsol.KINSetMaxSetupCalls(self.mem, 1)),
            ("KINSetNumMaxIters", kinsol.KINSetNumMaxIters(self.mem, max_iters)),
        ):
            if flag < 0:
                raise SolverError("polish (KINSOL)", flag, f"{name} failed")
        self.strategy = kinsol.KIN_LINESEARCH if line_search else kinsol.KIN_NONE
        self.step = core.N_VNew_Serial(n, self.ctx)  # the extra step's solution and right-hand side
        self.minus_f = core.N_VNew_Serial(n, self.ctx)
        self.uscale = core.N_VNew_Serial(n, self.ctx)
        self.fscale = core.N_VNew_Serial(n, self.ctx)
        self._set_scales()

    def _set_scales(self) -> None:
        model = self.problem.model
        core.N_VConst(1.0 / model.length_scale, self.uscale)
        core.N_VConst(1.0 / model.force_scale, self.fscale)

    def retarget(self, problem: Problem) -> bool:
        """Point this polisher at another problem with the same unknowns; False if it can't."""
        a, b = self.problem.pattern, problem.pattern
        if a is not b and (  # the same cached structure shares its pattern: nothing to compare
            a.shape != b.shape
            or a.nnz != b.nnz
            or not (np.array_equal(a.indptr, b.indptr) and np.array_equal(a.indices, b.indices))
        ):
            return False
        self.problem = problem
        self._set_scales()
        return True

    def solve(self, y0: np.ndarray) -> PolishResult:
        """Newton from y0; raises ``SolverError`` with KINSOL's flag name on failure."""
        wall0 = time.perf_counter()
        problem = self.problem
        if self.n == 0:
            return PolishResult(np.zeros(0), 0.0, {"newton_iters": 0})
        nj0, nf0 = self.njev, self.nfev
        ua = core.N_VGetArrayPointer(self.u)
        ua[:] = y0
        # KINSOL tests the initial guess itself (flag KIN_INITIAL_GUESS_OK).
        flag = kinsol.KINSol(self.mem, self.u, self.strategy, self.uscale, self.fscale)
        y = core.N_VGetArrayPointer(self.u).copy()
        f = self._last_f if np.array_equal(y, self._last_u) else problem.rhs(y)
        res = float(np.max(np.abs(f)) / problem.model.force_scale)
        _, iters = kinsol.KINGetNumNonlinSolvIters(self.mem)
        stats = {
            "newton_iters": int(iters),
            "nfev": self.nfev - nf0,
            "njev": self.njev - nj0,
            "flag": int(flag),
            "wall": time.perf_counter() - wall0,
        }
        if flag < 0 or res > 10.0 * self.ftol:
            raise SolverError(
                "polish (KINSOL)",
                int(flag),
                kinsol.KINGetReturnFlagName(flag) + f": residual {res:.2e} x force scale, asked {self.ftol:.0e}",
            )
        if self.extra_step and iters > 0 and res > 1e-13:
            y, res = self._one_more_step(y, res, f)
            stats["newton_iters"] += 1
        return PolishResult(y, res, stats)

    def _one_more_step(self, y: np.ndarray, res: float, f: np.ndarray) -> tuple[np.ndarray, float]:
        """One further Newton step after convergence (quadratic: the residual drops to round-off).

        Near a fold the Jacobian is nearly singular and a residual at ``ftol`` still moves the
        state by ftol / lambda_min; this step removes that.  Kept only if it lowers the residual.
        The step is KINSOL's full Newton step y - J(y)^-1 f(y), taken here with the same band
        solver: one Jacobian, one LU and one rhs (f = f(y), the last one KINSOL evaluated).
        """
        self.njev += 1
        self.problem.jac_into(y, core.SUNBandMatrix_Data(self.A), self._band_index)
        if core.SUNLinSolSetup(self.LS, self.A):
            return y, res
        np.negative(f, out=core.N_VGetArrayPointer(self.minus_f))
        if core.SUNLinSolSolve(self.LS, self.A, self.step, self.minus_f, 0.0):
            return y, res
        y2 = y + core.N_VGetArrayPointer(self.step)
        self.nfev += 1
        f2 = self.problem.rhs(y2)
        res2 = float(np.max(np.abs(f2)) / self.problem.model.force_scale)
        return (y2, res2) if res2 < res else (y, res)
