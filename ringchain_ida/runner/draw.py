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


def draw_mode_spectrum(axes, v: View) -> None:
    """Left: the bending part of the static stiffness of mode q (measured, lattice theory, continuum).
    Right: static stiffness and slowest rate, each relative to the same without bending."""
    ax, ax2 = axes
    t = v.table("mode_spectrum")
    if t is None:
        return
    q = t.column("q")
    tension = t.column("static_tension")
    ax.loglog(q, t.column("bending_measured"), "D", ms=3, mfc="none", label="measured (static)")
    ax.loglog(q, t.column("bending_theory"), "k-", lw=0.8,
              label=f"lattice theory, $\\kappa$ = {v.results.get('kappa_eff_theory', float('nan')):.4g}")
    ax.loglog(q, t.column("static_continuum") - tension, "k--", lw=0.8, label="continuum ring")
    fq = v.results.get("fit_q")
    if fq:
        ax.axvspan(fq[0], fq[1], color="0.92", zorder=0)
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xticks([t for t in (2, 5, 10, 20, 50, 100, 200) if q.min() <= t <= q.max()])
    ax.set_xlabel("mode number $q$")
    ax.set_ylabel("bending part of the static stiffness")
    ax.legend(fontsize=7)
    ax.set_title(f"{v.panel.id}: static stiffness{v.tag}", fontsize=9)
    ax2.plot(q, t.column("static") / tension, "D-", ms=3, mfc="none", label="static stiffness / no bending")
    ax2.plot(q, t.column("rate_slowest") / t.column("rate_tension"), "+-", ms=5, label="slowest rate / no bending")
    ax2.axhline(1.0, color="k", lw=0.6)
    ax2.set_xlabel("mode number $q$")
    ax2.set_ylabel("ratio")
    ax2.legend(fontsize=7)
    ax2.set_title(f"{v.panel.id}: does bending show?{v.tag}", fontsize=9)
