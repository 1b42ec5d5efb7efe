"""Drawing of one panel's axes: one function per panel kind, reading the panel's tables by column name.

Every function takes a ``View`` (the panel, its model, its tables by name, its plot data,
its summary results, a title tag) and the axes the layout gave it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402

from ..experiments.base import Table  # noqa: E402
from ..model.base import Model  # noqa: E402

LABEL = {"F": "$F$", "phi0": r"$\phi_0$", "P": "$P$", "K_prime": "$K'$", "N": "$N$"}

# One marker language for every panel: stable open states, unstable ones, full-space (symmetry-breaking)
# instabilities, the held (contact) branch, located points.
STABLE = dict(marker="D", ms=3, mfc="none", color="tab:blue", ls="none")
UNSTABLE = dict(marker="+", ms=4, color="tab:red", ls="none")
BROKEN = dict(marker=".", ms=2, color="k", ls="none")


@dataclass
class View:
    """What a drawing function needs of one panel."""

    panel: Any
    model: Model
    tables: dict[str, Table] = field(default_factory=dict)
    data: dict[str, Any] = field(default_factory=dict)
    results: dict[str, Any] = field(default_factory=dict)
    tag: str = ""

    def table(self, name: str) -> Table | None:
        t = self.tables.get(name)
        return t if t is not None and t.rows else None


def label(name: str) -> str:
    return LABEL.get(name, name)


def profiles(ax, states: dict, model: Model, parameter: str) -> None:
    """Closed profiles (``Model.profile_2d``) of the states keyed by parameter value."""
    for key, r in states.items():
        x, y = model.profile_2d(np.asarray(r))
        ax.plot(np.append(x, x[0]), np.append(y, y[0]), lw=1.2, label=f"{label(parameter)} = {key}")
    ax.set_xlabel(model.profile_xlabel)
    ax.set_ylabel("$y_i$")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7)


def draw_radius(axes, v: View) -> None:
    ax, ax2 = axes
    planar = {k: np.column_stack([np.asarray(r)[:, 0], np.asarray(r)[:, 1]]) for k, r in
              v.data.get("radius_profiles", {}).items()}
    for key, r in planar.items():
        ax.plot(np.append(r[:, 0], r[0, 0]), np.append(r[:, 1], r[0, 1]), lw=1.2, label=f"$P$ = {key}")
    ax.set_xlabel("$x_i$")
    ax.set_ylabel("$y_i$")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7)
    ax.set_title(f"{v.panel.id}: circles", fontsize=9)
    t = v.table("radius")
    if t is not None:
        ax2.plot(t.column("P"), t.column("R"), "D", mfc="none", label="relaxed")
        ax2.plot(t.column("P"), t.column("R_continuum"), "k--", lw=0.8, label="$PN^2/(4K\\pi^2)$")
    ax2.set_xlabel("$P$")
    ax2.set_ylabel("$R$")
    ax2.legend(fontsize=7)
    ax2.set_title(f"{v.panel.id}: R versus P", fontsize=9)


def draw_profiles(axes, v: View) -> None:
    from .movie import membrane_3d

    ax = axes[0]
    states = v.data.get("profiles", {})
    profiles(ax, states, v.model, v.panel.parameter)
    ax.set_title(f"{v.panel.id}: profiles{v.tag}", fontsize=9)
    if states and len(axes) > 1:
        key = list(states)[-1]
        membrane_3d(axes[1], np.asarray(states[key]), axes=True)
        axes[1].set_title(f"{v.panel.id}: the membrane at {label(v.panel.parameter)} = {key}", fontsize=8)


def draw_sweep(axes, v: View) -> None:
    (ax,) = axes
    parameter = v.panel.parameter
    styles = {"sweep_up": ("D", "tab:blue", "up"), "sweep_down": ("+", "tab:red", "down"),
              "sweep_aborted": ("x", "gray", "aborted")}
    for name, (mk, col, lab) in styles.items():
        t = v.table(name)
        if t is None:
            continue
        p, X, held, lead = t.column(parameter), t.column("X"), t.column("held"), t.column("leading_full")
        ax.plot(p, X, mk, ms=3, color=col, mfc="none", label=lab)
        unstable = np.isfinite(lead) & (lead > 0) & (held == 0)
        if unstable.any():
            ax.plot(p[unstable], X[unstable], **BROKEN, label="full-space unstable (symmetry-breaking)")
    for k in (f"upper_critical_{parameter}", f"lower_critical_{parameter}"):
        if v.results.get(k) is not None:
            ax.axvline(v.results[k], color="0.6", lw=0.6, ls=":")
    ax.set_xlabel(label(parameter))
    ax.set_ylabel("$X$")
    ax.legend(fontsize=7)
    ax.set_title(f"{v.panel.id}: quasi-static sweep{v.tag}", fontsize=9)


def draw_fixed_x(axes, v: View) -> None:
    parameter, res = v.panel.parameter, v.results
    if len(axes) == 2:
        ax1 = axes[0]
        for key, (Xs, vs) in v.data.get("v_curves", {}).items():
            ax1.plot(Xs, vs, lw=1.2, label=f"{label(parameter)} = {key}")
            for z in res.get("zeros", {}).get(key, []):
                ax1.plot([z], [0.0], "ko", ms=3)
        ax1.axhline(0.0, color="k", lw=0.6)
        ax1.set_xlabel("$X$")
        ax1.set_ylabel("$v = dx_1/dt$")
        ax1.legend(fontsize=7)
        ax1.set_title(f"{v.panel.id}: v(X), fixed-X condition{v.tag}", fontsize=9)
    ax2 = axes[-1]
    t = v.table("stationary_branch")
    right = []
    if t is not None:
        X, p, st, st_full = t.column("X"), t.column(parameter), t.column("stable") == 1, t.column("stable_full")
        ax2.plot(p[st], X[st], **STABLE, label="stable (symmetric)")
        ax2.plot(p[~st], X[~st], **UNSTABLE, label="unstable")
        broken = st & (st_full == 0)
        if broken.any():
            ax2.plot(p[broken], X[broken], **BROKEN, label="full-space unstable")
        right = list(p)
    fp = res.get(f"fold_{parameter}")
    if fp is not None:
        ax2.plot([fp], [res["fold_X"]], "k*", ms=8, label=f"fold {fp:.5f}")
    rp = res.get(f"release_{parameter}")
    if rp is not None:
        ax2.plot([rp, max([rp * 1.02, *right])], [0.0, 0.0], "-", color="tab:purple", lw=2.0, label="held (contact)")
        ax2.plot([rp], [0.0], "ks", ms=5, mfc="none", label=f"release {rp:.5f}")
    ax2.set_xlabel(label(parameter))
    ax2.set_ylabel("stationary $X$")
    ax2.legend(fontsize=7)
    ax2.set_title(f"{v.panel.id}: stationary branches{v.tag}", fontsize=9)


def draw_continuation(axes, v: View) -> None:
    (ax,) = axes
    parameter = v.panel.parameter
    t = v.table("branch")
    if t is not None:
        p, X, st = t.column(parameter), t.column("X"), t.column("stable") == 1
        ax.plot(p, X, "-", color="0.7", lw=0.8)
        ax.plot(p[st], X[st], **STABLE, label="stable")
        ax.plot(p[~st], X[~st], **UNSTABLE, label="unstable")
    fp = v.results.get(f"fold_{parameter}")
    if fp is not None:
        ax.plot([fp], [v.results["fold_X"]], "k*", ms=8, label=f"fold {fp:.6f}")
    ax.set_xlabel(label(parameter))
    ax.set_ylabel("$X$")
    ax.legend(fontsize=7)
    ax.set_title(f"{v.panel.id}: pseudo-arclength continuation{v.tag}", fontsize=9)


def draw_critical(axes, v: View) -> None:
    (ax,) = axes
    parameter = v.panel.parameter
    rows = v.data.get(f"critical_vs_{parameter}", [])
    val = np.array([r[parameter] for r in rows], float)
    up = np.array([np.nan if r["upper"] is None else r["upper"] for r in rows], float)
    lo = np.array([np.nan if r["lower"] is None else r["lower"] for r in rows], float)
    ax.plot(val, up, "D-", ms=3, mfc="none", label="upper (exact fold)")
    ax.plot(val, lo, "+-", ms=5, label="lower (exact release)")
    th = [r.get("theory_NP_2pi") for r in rows]
    if rows and all(x is not None for x in th):
        ax.plot(val, th, "k--", lw=0.8, label="$NP/2\\pi$ (Eq. 5)")
    ax.set_xlabel(label(parameter))
    ax.set_ylabel("critical value")
    ax.legend(fontsize=7)
    ax.set_title(f"{v.panel.id}: critical values{v.tag}", fontsize=9)


def _sectors_text(secs) -> str:
    return ", ".join(f"({int(a):+d},{int(b):+d})" for a, b in secs or [])


def draw_branch_point(axes, v: View) -> None:
    """The symmetric branch X(p), its branch point, the bifurcating branch; and the critical mode."""
    ax, ax2 = axes
    parameter, res = v.panel.parameter, v.results
    t = v.table("symmetric_branch")
    if t is not None:
        p, X, st, full = t.column(parameter), t.column("X"), t.column("stable") == 1, t.column("stable_full")
        ax.plot(p, X, "-", color="0.7", lw=0.8)
        ax.plot(p[st], X[st], **STABLE, label="stable (symmetric)")
        ax.plot(p[~st], X[~st], **UNSTABLE, label="unstable")
        broken = st & (full == 0)
        if broken.any():
            ax.plot(p[broken], X[broken], **BROKEN, label="full-space unstable")
    b = v.table("bifurcating_branch")
    if b is not None:
        side, p, X, st = b.column("side"), b.column(parameter), b.column("X"), b.column("stable") == 1
        for s in (-1.0, 1.0):
            k = side == s
            ax.plot(p[k], X[k], "-", color="tab:green", lw=1.0 if s > 0 else 0.6,
                    label="bifurcating branch" if s > 0 else None)
        ax.plot(p[st], X[st], "o", ms=2, mfc="none", color="tab:green", ls="none", label="bifurcating, stable")
    bp = res.get(f"branch_point_{parameter}")
    if bp is not None:
        tag = res.get("bifurcation") or ""
        ax.plot([bp], [res["branch_point_X"]], "k*", ms=9,
                label=f"branch point {bp:.8f} {_sectors_text(res.get('branch_point_sectors'))} {tag}")
    for f in res.get("symmetric_folds", []):
        ax.plot([f[parameter]], [f["X"]], "ks", ms=4, mfc="none")
    ax.set_xlabel(label(parameter))
    ax.set_ylabel("$X$")
    ax.legend(fontsize=6)
    ax.set_title(f"{v.panel.id}: symmetry-breaking branch point{v.tag}", fontsize=9)
    m = v.table("critical_mode")
    if m is not None:
        i = m.column("i")
        for c, col in (("dx", "tab:blue"), ("dy", "tab:orange"), ("dz", "tab:green")):
            ax2.plot(i, m.column(c), lw=0.9, color=col, label=f"$\\delta {c[1]}_i$")
        ax2.set_xlabel("$i$")
        ax2.set_ylabel("critical mode (max 1)")
        ax2.legend(fontsize=7)
    ax2.set_title(f"{v.panel.id}: the critical mode {_sectors_text(res.get('branch_point_sectors'))}", fontsize=9)


def draw_fold_curve(axes, v: View) -> None:
    """The fold curve (and the branch-point curve) in the plane of the two parameters, with the grid."""
    (ax,) = axes
    panel, res = v.panel, v.results
    p1, p2 = panel.parameter, panel.second
    t = v.table("fold_curve")
    if t is not None:
        ax.plot(t.column(p2), t.column(p1), "-", color="tab:blue", lw=1.2, label="fold (continued)")
    g = v.table("fold_curve_grid")
    if g is not None:
        ax.plot(g.column(p2), g.column("grid"), "D", ms=4, mfc="none", color="k", ls="none",
                label="one-parameter folds (grid)")
    b = v.table("branch_point_curve")
    if b is not None:
        ax.plot(b.column(p2), b.column(p1), "--", color="tab:red", lw=1.0,
                label="branch point (full-space stability lost)")
    c = v.table("branch_point_check")
    if c is not None:
        ax.plot(c.column(p2), c.column("located"), "x", ms=5, color="tab:red", ls="none",
                label="one-parameter branch points")
    cusp = res.get(f"cusp_{p2}")
    if cusp is not None:
        ax.plot([cusp], [res[f"cusp_{p1}"]], "k*", ms=9, label=f"fold meets contact: {label(p2)} = {cusp:.6f}")
    ax.set_xlabel(label(p2))
    ax.set_ylabel(label(p1))
    ax.legend(fontsize=7)
    ax.set_title(f"{panel.id}: fold curve{v.tag}", fontsize=9)
