"""Benchmark 3 (issue 6): the Python kernels (forces, Jacobian fill, reductions), and faster variants.

Times ``forces``, ``jacobian_blocks``, ``DofMap.full``, ``DofMap.reduce_jacobian``,
``Problem.rhs`` and ``Problem.jac`` at N = 1000 and 100 000 (planar, quarter symmetry,
at the F = 0.98 steady state, P = 10/N), says what dominates, and measures
alternative implementations that live in this file only (proposals for the package):

  fused      slicing instead of np.roll, the planar cross products u x e_z and
             [e_z]_x (I - u u^T) written out (no cross matrices, no einsum)
  buffers    the same with preallocated output buffers (``out=``)
  local      rhs and Jacobian data straight from y: only the particles whose
             equations are unknowns (N/4 + 1 with the quarter symmetry) and their
             neighbours are gathered and evaluated; the Jacobian map restricted to them
  lean       NewtonPolisher without the residual pre-check (KINSOL tests the initial
             guess itself) and with the final residual read from the last sysfn value

and what they gain end to end (Newton and CVODE relaxation, interleaved).

    python benchmarks/profile_kernels.py          # N = 1000 and 100 000, about 1 minute
    python benchmarks/profile_kernels.py --quick  # tiny, for the test suite
"""

from __future__ import annotations

import argparse
import cProfile
import inspect
import pstats
import sys
import time

import numpy as np
from _common import Clock, fmt_time, interleaved, machine_line, med, nearby_states, table
from sundials4py import core, kinsol

from ringchain_ida import Problem
from ringchain_ida.model import RingChain
from ringchain_ida.solvers.errors import SolverError
from ringchain_ida.solvers.polish import NewtonPolisher, PolishResult
from ringchain_ida.solvers.relax import relax

STEADY_TOL = 1e-7


# --- fused numpy (planar) ----------------------------------------------------------------
def _diff_sum(r: np.ndarray, d: np.ndarray, s: np.ndarray) -> None:
    """d = r_{m+1} - r_{m-1}, s = r_{m+1} + r_{m-1} (cyclic) by slicing."""
    np.subtract(r[2:], r[:-2], out=d[1:-1])
    np.add(r[2:], r[:-2], out=s[1:-1])
    np.subtract(r[1], r[-1], out=d[0])
    np.add(r[1], r[-1], out=s[0])
    np.subtract(r[0], r[-2], out=d[-1])
    np.add(r[0], r[-2], out=s[-1])


def _planar_core(model: RingChain, rc: np.ndarray, d: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Springs, pressure and squeeze in place: f holds r_{m+1} + r_{m-1}, d = r_{m+1} - r_{m-1}."""
    f -= 2.0 * rc
    f *= model.K
    s = model.P / np.sqrt(np.einsum("ij,ij->i", d, d))
    f[:, 0] += s * d[:, 1]
    f[:, 1] -= s * d[:, 0]
    if model.K2:
        f[:, 0] -= model.K2 * rc[:, 0]
        f[:, 2] -= model.K2 * rc[:, 2]
    return f


def forces_fused(model: RingChain, r: np.ndarray) -> np.ndarray:
    """``forces`` for the planar model (e = e_z): slicing, u x e_z = (u_y, -u_x, 0)."""
    N = r.shape[0]
    d, f = np.empty_like(r), np.empty_like(r)
    _diff_sum(r, d, f)
    _planar_core(model, r, d, f)
    f[0, 0] -= model.F
    f[N // 2, 0] += model.F
    return f


class ForcesBuffers:
    """``forces_fused`` with preallocated buffers (the returned array is reused)."""

    def __init__(self, N: int) -> None:
        self.d, self.f, self.t = np.empty((N, 3)), np.empty((N, 3)), np.empty((N, 3))
        self.s, self.w = np.empty(N), np.empty(N)

    def __call__(self, model: RingChain, r: np.ndarray) -> np.ndarray:
        d, f, t, s, w = self.d, self.f, self.t, self.s, self.w
        N = r.shape[0]
        _diff_sum(r, d, f)
        np.multiply(r, 2.0, out=t)
        f -= t
        f *= model.K
        np.multiply(d, d, out=t)
        np.sum(t, axis=1, out=s)
        np.sqrt(s, out=s)
        np.divide(model.P, s, out=s)
        np.multiply(s, d[:, 1], out=w)
        f[:, 0] += w
        np.multiply(s, d[:, 0], out=w)
        f[:, 1] -= w
        if model.K2:
            f[:, 0] -= model.K2 * r[:, 0]
            f[:, 2] -= model.K2 * r[:, 2]
        f[0, 0] -= model.F
        f[N // 2, 0] += model.F
        return f


def _planar_dg(model: RingChain, d: np.ndarray) -> tuple[np.ndarray, ...]:
    """The varying entries of dg = -P [e_z]_x (I - u u^T) / |d| (rows 0 and 1; row 2 is 0)."""
    inv = 1.0 / np.sqrt(np.einsum("ij,ij->i", d, d))
    ux, uy, uz = d[:, 0] * inv, d[:, 1] * inv, d[:, 2] * inv
    pi = model.P * inv
    a = -ux * uy * pi
    return a, (1.0 - uy * uy) * pi, -uy * uz * pi, -(1.0 - ux * ux) * pi, -a, ux * uz * pi


def jacobian_blocks_fused(model: RingChain, r: np.ndarray) -> np.ndarray:
    """``jacobian_blocks`` for the planar model, entries written out (no einsum of 3x3 blocks)."""
    N = r.shape[0]
    B = np.zeros((3, N, 3, 3))
    _fill_constant(model, B)
    d = np.empty_like(r)
    np.subtract(r[2:], r[:-2], out=d[1:-1])
    d[0], d[-1] = r[1] - r[-1], r[0] - r[-2]
    _fill_dg(model, B, _planar_dg(model, d))
    return B


def _fill_constant(model: RingChain, B: np.ndarray) -> None:
    """The state-independent entries: spring diagonal and the squeeze."""
    K = model.K
    for c in range(3):
        B[0, :, c, c] = -2.0 * K
    B[0, :, 0, 0] -= model.K2
    B[0, :, 2, 2] -= model.K2
    B[1, :, 2, 2] = K
    B[2, :, 2, 2] = K


def _fill_dg(model: RingChain, B: np.ndarray, dg: tuple[np.ndarray, ...]) -> None:
    """B[1] = K I + dg and B[2] = K I - dg on rows 0 and 1."""
    K = model.K
    for (i, j), v in zip(((0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2)), dg, strict=True):
        kd = K if i == j else 0.0
        np.add(kd, v, out=B[1, :, i, j])
        np.subtract(kd, v, out=B[2, :, i, j])


class JacBuffers:
    """``jacobian_blocks_fused`` into a preallocated B whose constant entries are set once."""

    def __init__(self, model: RingChain) -> None:
        N = model.N
        self.B = np.zeros((3, N, 3, 3))
        _fill_constant(model, self.B)
        self.d = np.empty((N, 3))

    def __call__(self, model: RingChain, r: np.ndarray) -> np.ndarray:
        d = self.d
        np.subtract(r[2:], r[:-2], out=d[1:-1])
        np.subtract(r[1], r[-1], out=d[0])
        np.subtract(r[0], r[-2], out=d[-1])
        _fill_dg(model, self.B, _planar_dg(model, d))
        return self.B


def full_gather(problem: Problem):
    """DofMap.full as a gather, r = sign * y[col] + b (instead of the sparse matvec A y + b)."""
    dm = problem.dofs
    col = np.where(dm.col_of >= 0, dm.col_of, dm.n)
    sign, b, N = dm.sign_of, dm.b, dm.N
    yext = np.zeros(dm.n + 1)

    def full(y: np.ndarray) -> np.ndarray:
        yext[:-1] = y
        return (yext[col] * sign + b).reshape(N, 3)

    return full


# --- local kernels: only the particles whose equations are unknowns ------------------------
class LocalKernels:
    """rhs and Jacobian CSC data of a planar Problem from the representative particles only."""

    def __init__(self, problem: Problem) -> None:
        if (problem.model.kind == "twist"):
            raise ValueError("the local kernels are written for the planar model")
        dm, N = problem.dofs, problem.model.N
        self.model, self.n = problem.model, dm.n
        Q = np.unique(dm.rows // 3)  # particles with own equations
        q = Q.size
        G = np.stack([(Q - 1) % N, Q, (Q + 1) % N])  # (3, q) neighbourhood
        flat = 3 * G[..., None] + np.arange(3)  # (3, q, 3)
        self.col = np.where(dm.col_of[flat] >= 0, dm.col_of[flat], dm.n)
        self.sign, self.b = dm.sign_of[flat], dm.b[flat]
        self.yext = np.zeros(dm.n + 1)
        pos = -np.ones(N, int)
        pos[Q] = np.arange(q)
        self.rows_local = 3 * pos[dm.rows // 3] + dm.rows % 3
        self.force_at = [(int(pos[m]), s) for m, s in ((0, -1.0), (N // 2, 1.0)) if pos[m] >= 0]
        # The Jacobian map restricted to the blocks of Q.  Older DofMaps map the blocks of
        # all N particles (column ((k N + m) 3 + i) 3 + j); newer ones those of dm.particles.
        J = dm._jac_map
        if J.shape[1] == 27 * N and q != N:
            k, qi, i, j = np.meshgrid(np.arange(3), np.arange(q), np.arange(3), np.arange(3), indexing="ij")
            orig = (((k * N + Q[qi]) * 3 + i) * 3 + j).ravel()
            M = J.tocsc()[:, orig].tocsr()
        elif J.shape[1] == 27 * q and np.array_equal(getattr(dm, "particles", Q), Q):
            M = J.tocsr()
        else:
            raise AssertionError("unknown layout of DofMap._jac_map")
        if M.nnz != J.nnz:
            raise AssertionError("Jacobian map has entries outside the representative blocks")
        self.M = M
        # The same map as at most `width` gathers (most slots have one source, a few two).
        cnt = np.diff(M.indptr)
        width = int(cnt.max())
        self.src = np.full((width, M.shape[0]), M.shape[1])
        self.w = np.zeros((width, M.shape[0]))
        for s in range(width):
            has = cnt > s
            self.src[s, has] = M.indices[M.indptr[:-1][has] + s]
            self.w[s, has] = M.data[M.indptr[:-1][has] + s]
        self.Bext = np.zeros(27 * q + 1)
        self.B = self.Bext[:-1].reshape(3, q, 3, 3)
        _fill_constant(self.model, self.B)

    def _local_r(self, y: np.ndarray) -> np.ndarray:
        self.yext[:-1] = y
        return self.yext[self.col] * self.sign + self.b  # (3, q, 3): r_{m-1}, r_m, r_{m+1}

    def rhs(self, y: np.ndarray) -> np.ndarray:
        m = self.model
        rl = self._local_r(y)
        rm, rc, rp = rl[0], rl[1], rl[2]
        f = _planar_core(m, rc, rp - rm, rp + rm)
        for qi, sg in self.force_at:
            f[qi, 0] += sg * m.F
        return f.reshape(-1)[self.rows_local]

    def blocks(self, y: np.ndarray) -> np.ndarray:
        rl = self._local_r(y)
        _fill_dg(self.model, self.B, _planar_dg(self.model, rl[2] - rl[0]))
        return self.B

    def jac(self, y: np.ndarray) -> np.ndarray:
        """CSC data by the restricted sparse map."""
        self.blocks(y)
        return self.M @ self.Bext[:-1]

    def jac_gather(self, y: np.ndarray) -> np.ndarray:
        """CSC data by `width` weighted gathers instead of the sparse matvec."""
        self.blocks(y)
        out = self.w[0] * self.Bext[self.src[0]]
        for s in range(1, self.src.shape[0]):
            out += self.w[s] * self.Bext[self.src[s]]
        return out


class FastProblem(Problem):
    """A Problem whose rhs and jac are the local kernels (planar only)."""

    def __init__(self, model: RingChain, constraints=None, gather: bool = True) -> None:
        super().__init__(model, constraints)
        self._k = LocalKernels(self)
        self._jacfn = self._k.jac_gather if gather else self._k.jac

    def rhs(self, y: np.ndarray) -> np.ndarray:
        return self._k.rhs(y)

    def jac(self, y: np.ndarray) -> np.ndarray:
        return self._jacfn(y)


class _LastRhs:
    """A Problem proxy that remembers its last rhs evaluation (y, f)."""

    def __init__(self, problem: Problem) -> None:
        self._p = problem
        self.last: tuple[np.ndarray, np.ndarray] | None = None

    def __getattr__(self, name: str):
        return getattr(self._p, name)

    def rhs(self, y: np.ndarray) -> np.ndarray:
        f = self._p.rhs(y)
        self.last = (y.copy(), f)
        return f


class LeanPolisher(NewtonPolisher):
    """NewtonPolisher without the residual pre-check, final residual from the last sysfn value."""

    def __init__(self, problem: Problem, **kw) -> None:
        super().__init__(problem, **kw)
        self.problem = _LastRhs(problem)  # the sysfn looks up self.problem at call time

    def solve(self, y0: np.ndarray) -> PolishResult:
        ua = core.N_VGetArrayPointer(self.u)
        ua[:] = y0
        self.problem.last = None
        flag = kinsol.KINSol(self.mem, self.u, self.strategy, self.uscale, self.fscale)
        y = ua.copy()
        last = self.problem.last
        if last is not None and np.array_equal(last[0], y):
            res = float(np.max(np.abs(last[1]))) / self.problem.model.force_scale
        else:
            res = self.problem.residual(y)
        _, iters = kinsol.KINGetNumNonlinSolvIters(self.mem)
        if flag < 0 or res > 10.0 * self.ftol:
            raise SolverError("polish (KINSOL)", int(flag), kinsol.KINGetReturnFlagName(flag))
        return PolishResult(y, res, {"newton_iters": int(iters), "flag": int(flag)})


# --- what dominates inside a kernel ---------------------------------------------------------
def profile_breakdown(fn, calls: int, top: int = 6) -> list[tuple[str, float, float]]:
    """cProfile a kernel: (function, time per kernel call in s, share of the total) for the top entries."""
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(calls):
        fn()
    prof.disable()
    st = pstats.Stats(prof)
    total = sum(v[2] for v in st.stats.values())  # tottime
    rows = sorted(((_fname(k), v[2]) for k, v in st.stats.items()), key=lambda kv: -kv[1])[:top]
    return [(name, t / calls, t / total) for name, t in rows]


def _fname(key: tuple) -> str:
    """'module:function' of a pstats key (file, line, name)."""
    file, _, name = key
    mod = file.rsplit("/", 1)[-1].removesuffix(".py") if file != "~" else ""
    return f"{mod}:{name}" if mod else name.strip("<>")


# --- main ----------------------------------------------------------------------------------
def check(a: np.ndarray, b: np.ndarray, scale: float | None = None) -> float:
    """Max difference of two arrays relative to ``scale`` (default max|b|)."""
    scale = float(np.max(np.abs(b))) if scale is None else scale
    return float(np.max(np.abs(a - b)) / max(scale, 1e-300))


def kernels_at(N: int, rounds: int) -> tuple[list[list[object]], list[list[object]], list[list[object]]]:
    """Kernel table rows, breakdown rows, end-to-end rows at N."""
    m1, _, r098, _ = nearby_states(N, 10.0 / N)
    p = Problem(m1)
    fp = FastProblem(m1)
    y = p.free(r098)
    r = p.full(y)
    B = m1.jacobian_blocks(r)
    # Newer package versions evaluate forces/blocks at dofs.particles only (as Problem does).
    rows_arg = inspect.signature(m1.forces).parameters.get("rows") is not None
    prt = p.dofs.particles if rows_arg else None

    def pkg_forces() -> np.ndarray:
        return m1.forces(r, prt) if rows_arg else m1.forces(r)

    def pkg_blocks() -> np.ndarray:
        return m1.jacobian_blocks(r, prt) if rows_arg else m1.jacobian_blocks(r)

    Bp = pkg_blocks()
    fb, jb, fg = ForcesBuffers(N), JacBuffers(m1), full_gather(p)
    k = fp._k
    # Correctness of every alternative against the package.
    fs = m1.K * float(np.max(np.abs(r)))  # the size of the terms that cancel in f
    errs = {
        "forces fused": check(forces_fused(m1, r), m1.forces(r), fs),
        "forces buffers": check(fb(m1, r), m1.forces(r), fs),
        "jacobian_blocks fused": check(jacobian_blocks_fused(m1, r), B),
        "jacobian_blocks buffers": check(jb(m1, r), B),
        "full gather": check(fg(y), p.full(y)),
        "rhs local": check(k.rhs(y), p.rhs(y), fs),
        "jac local (sparse map)": check(k.jac(y), p.jac(y)),
        "jac local (gathers)": check(k.jac_gather(y), p.jac(y)),
    }
    bad = {kk: v for kk, v in errs.items() if not v < 1e-12}
    if bad:
        raise AssertionError(f"alternative kernels differ: {bad}")
    groups = {
        "forces": {"package forces": lambda: m1.forces(r), "fused": lambda: forces_fused(m1, r),
                   "fused + buffers": lambda: fb(m1, r)},
        "jacobian_blocks": {"package jacobian_blocks": lambda: m1.jacobian_blocks(r),
                            "fused": lambda: jacobian_blocks_fused(m1, r),
                            "fused + buffers": lambda: jb(m1, r)},
        "DofMap.full": {"package A @ y + b": lambda: p.full(y), "gather": lambda: fg(y)},
        "DofMap.reduce_jacobian": {"package (sparse map)": lambda: p.dofs.reduce_jacobian(Bp),
                                   "restricted map (local)": lambda: k.M @ k.Bext[:-1],
                                   "gathers (local)": lambda: _gathers(k)},
        "Problem.rhs": {"package rhs": lambda: p.rhs(y), "local": lambda: k.rhs(y)},
        "Problem.jac": {"package jac": lambda: p.jac(y), "local, sparse map": lambda: k.jac(y),
                        "local, gathers": lambda: k.jac_gather(y)},
    }
    if rows_arg:
        groups["forces"]["package, rows=dofs.particles"] = pkg_forces
        groups["jacobian_blocks"]["package, rows=dofs.particles"] = pkg_blocks
    number = 200 if N <= 5000 else 3
    rows = []
    for g, cases in groups.items():
        times = interleaved(cases, rounds, {kk: number for kk in cases})
        ref = None
        for name, ts in times.items():
            t = med(ts)
            ref = ref or t
            rows.append([N, g, name, f"{t * 1e6:.1f}", f"{ref / t:.2f}x"])
    brows = []
    for kern, fn in (("jacobian_blocks", pkg_blocks), ("forces", pkg_forces)):
        for name, t, share in profile_breakdown(fn, number):
            brows.append([N, f"{kern} > {name}", f"{t * 1e6:.1f}", f"{100 * share:.0f}%"])
    # Share of the pieces in rhs and jac (package).
    parts = interleaved({"full": lambda: p.full(y), "forces": pkg_forces,
                         "reduce_forces": lambda: p.dofs.reduce_forces(pkg_forces()),
                         "jacobian_blocks": pkg_blocks,
                         "reduce_jacobian": lambda: p.dofs.reduce_jacobian(Bp)},
                        rounds, {kk: number for kk in ("full", "forces", "reduce_forces",
                                                       "jacobian_blocks", "reduce_jacobian")})
    pm = {kk: med(v) for kk, v in parts.items()}
    pm["reduce_forces"] = max(pm["reduce_forces"] - pm["forces"], 0.0)
    rhs_t = pm["full"] + pm["forces"] + pm["reduce_forces"]
    jac_t = pm["full"] + pm["jacobian_blocks"] + pm["reduce_jacobian"]
    for name, t, tot in (("rhs: full", pm["full"], rhs_t), ("rhs: forces", pm["forces"], rhs_t),
                         ("rhs: reduce_forces", pm["reduce_forces"], rhs_t),
                         ("jac: full", pm["full"], jac_t), ("jac: jacobian_blocks", pm["jacobian_blocks"], jac_t),
                         ("jac: reduce_jacobian", pm["reduce_jacobian"], jac_t)):
        brows.append([N, name, f"{t * 1e6:.1f}", f"{100 * t / tot:.0f}%"])
    # End to end: Newton and CVODE with the package kernels vs the local ones.
    pol, fpol = NewtonPolisher(p), NewtonPolisher(fp)
    lpol, lfpol = LeanPolisher(p), LeanPolisher(fp)
    for pl in (pol, fpol, lpol, lfpol):
        res = pl.solve(y)
        assert res.residual <= 1e-9, res.residual
    e2e = {"Newton, package": lambda: pol.solve(y), "Newton, local kernels": lambda: fpol.solve(y),
           "Newton, lean polisher": lambda: lpol.solve(y),
           "Newton, local kernels + lean": lambda: lfpol.solve(y),
           "CVODE sparse, package": lambda: relax(p, y, tol=STEADY_TOL, t_max=1e9),
           "CVODE sparse, local kernels": lambda: relax(fp, y, tol=STEADY_TOL, t_max=1e9)}
    steps = {"CVODE sparse, package": relax(p, y, tol=STEADY_TOL, t_max=1e9).stats["steps"],
             "CVODE sparse, local kernels": relax(fp, y, tol=STEADY_TOL, t_max=1e9).stats["steps"]}
    ne = {kk: (5 if N <= 5000 else 1) for kk in e2e if kk.startswith("Newton")}
    et = interleaved(e2e, max(3, rounds // 2) if N > 5000 else rounds, ne)
    erows = []
    for name, ts in et.items():
        ref = med(et["Newton, package"]) if name.startswith("Newton") else med(et["CVODE sparse, package"])
        erows.append([N, name, fmt_time(med(ts)), f"{ref / med(ts):.2f}x",
                      f"{steps[name]} steps" if name in steps else ""])
    return rows, brows, erows


def _gathers(k: LocalKernels) -> np.ndarray:
    """The weighted gathers of ``LocalKernels.jac_gather`` on the current blocks."""
    out = k.w[0] * k.Bext[k.src[0]]
    for s in range(1, k.src.shape[0]):
        out += k.w[s] * k.Bext[k.src[s]]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--N", type=int, nargs="+", default=[1000, 100000])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--quick", action="store_true", help="tiny sizes for the test suite")
    a = ap.parse_args(argv)
    if a.quick:
        a.N, a.rounds = [64], 2
    clock = Clock()
    print(machine_line())
    print("planar, quarter symmetry, K = 64, P = 10/N, F = 1.0 at the F = 0.98 steady state; medians of "
          "interleaved rounds;\nevery alternative checked against the package (max diff < 1e-12 relative to "
          "max|result|, for forces to K max|r|)\n")
    krows, brows, erows = [], [], []
    for N in a.N:
        t0 = time.perf_counter()
        kr, br, er = kernels_at(N, a.rounds)
        krows += kr
        brows += br
        erows += er
        print(f"  N = {N}: done in {time.perf_counter() - t0:.1f} s", flush=True)
    print("\nKernels (time per call; speed-up against the first row of each group):")
    print(table(["N", "kernel", "implementation", "us", "speed-up"], krows))
    print("\nWhat dominates (package; cProfile self time per kernel call of the top functions inside "
          "jacobian_blocks and forces, then the pieces of rhs and jac):")
    print(table(["N", "piece", "us", "share"], brows))
    print("\nEnd to end (F = 0.98 state -> F = 1.0; speed-up against the package row):")
    print(table(["N", "solver", "median", "speed-up", ""], erows))
    print("\n" + clock.line())
    return 0


if __name__ == "__main__":
    sys.exit(main())

