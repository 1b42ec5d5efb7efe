"""Figures: one plotting function per panel kind, all panels of a config in one figure."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..experiments.base import ExperimentResult  # noqa: E402
from .schema import Config  # noqa: E402

LABEL = {"F": "$F$", "phi0": r"$\phi_0$", "P": "$P$", "K_prime": "$K'$"}


def _n_axes(config: Config, panel) -> int:
    return {"radius_vs_P": 2, "profiles": 2, "sweep": 1,
            "fixed_x": 2 if getattr(panel, "curves", None) else 1, "critical_vs": 1,
            "movie": 3, "continuation": 1}[panel.kind]


def _profile_axes(ax, states: dict, twist: bool, parameter: str) -> None:
    for key, r in states.items():
        r = np.asarray(r)
        if twist:
            x, y = np.hypot(r[:, 0], r[:, 2]) * np.sign(np.cos(2 * np.pi * np.arange(r.shape[0]) / r.shape[0])), r[:, 1]
            ax.set_xlabel("$r_i$ (signed by side)")
        else:
            x, y = r[:, 0], r[:, 1]
            ax.set_xlabel("$x_i$")
        ax.plot(np.append(x, x[0]), np.append(y, y[0]), lw=1.2, label=f"{LABEL.get(parameter, parameter)} = {key}")
    ax.set_ylabel("$y_i$")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7)


def _sweep_axes(ax, data: dict, parameter: str, res: dict) -> None:
    styles = {"sweep_up": ("D", "tab:blue", "up"), "sweep_down": ("+", "tab:red", "down"),
              "sweep_aborted": ("x", "gray", "aborted")}
    for name, (mk, col, lab) in styles.items():
        if name not in data:
            continue
        a = np.asarray(data[name], float)
        if a.size:
            ax.plot(a[:, 0], a[:, 1], mk, ms=3, color=col, mfc="none", label=lab)
            unstable = np.isfinite(a[:, 4]) & (a[:, 4] > 0) & (a[:, 3] == 0)
            if unstable.any():
                ax.plot(a[unstable, 0], a[unstable, 1], ".", ms=2, color="k",
                        label="full-space unstable (symmetry-breaking)")
    for k in (f"upper_critical_{parameter}", f"lower_critical_{parameter}"):
        if res.get(k) is not None:
            ax.axvline(res[k], color="0.6", lw=0.6, ls=":")
    ax.set_xlabel(LABEL[parameter])
    ax.set_ylabel("$X$")
    ax.legend(fontsize=7)


def _fixed_x_axes(ax1, ax2, data: dict, parameter: str, res: dict) -> None:
    if ax1 is not None:
        _v_axes(ax1, data, parameter, res)
    _branch_axes(ax2, data, parameter, res)


def _v_axes(ax1, data: dict, parameter: str, res: dict) -> None:
    for key, (Xs, vs) in data.get("v_curves", {}).items():
        ax1.plot(Xs, vs, lw=1.2, label=f"{LABEL[parameter]} = {key}")
        for z in res.get("zeros", {}).get(key, []):
            ax1.plot([z], [0.0], "ko", ms=3)
    ax1.axhline(0.0, color="k", lw=0.6)
    ax1.set_xlabel("$X$")
    ax1.set_ylabel("$v = dx_1/dt$")
    ax1.legend(fontsize=7)


def _branch_axes(ax2, data: dict, parameter: str, res: dict) -> None:
    b = np.asarray(data.get("branch", []), float)
    if b.size:
        st = b[:, 2] == 1
        ax2.plot(b[st, 1], b[st, 0], "D", ms=3, mfc="none", color="tab:blue", label="stable (symmetric)")
        ax2.plot(b[~st, 1], b[~st, 0], "+", ms=4, color="tab:red", label="unstable")
        broken = st & (b[:, 3] == 0)
        if broken.any():
            ax2.plot(b[broken, 1], b[broken, 0], ".", ms=2, color="k", label="full-space unstable")
    fp = res.get(f"fold_{parameter}")
    if fp is not None:
        ax2.plot([fp], [res["fold_X"]], "k*", ms=8, label=f"fold {fp:.5f}")
    rp = res.get(f"release_{parameter}")
    if rp is not None:
        right = max([rp * 1.02, *(b[:, 1] if b.size else [])])
        ax2.plot([rp, right], [0.0, 0.0], "-", color="tab:purple", lw=2.0, label="held (contact)")
        ax2.plot([rp], [0.0], "ks", ms=5, mfc="none", label=f"release {rp:.5f}")
    ax2.set_xlabel(LABEL[parameter])
    ax2.set_ylabel("stationary $X$")
    ax2.legend(fontsize=7)


def _continuation_axes(ax, rows: list, parameter: str, res: dict) -> None:
    a = np.asarray(rows, float).reshape(-1, 4)
    if a.size:
        st = a[:, 2] == 1
        ax.plot(a[:, 0], a[:, 1], "-", color="0.7", lw=0.8)
        ax.plot(a[st, 0], a[st, 1], "D", ms=3, mfc="none", color="tab:blue", label="stable")
        ax.plot(a[~st, 0], a[~st, 1], "+", ms=4, color="tab:red", label="unstable")
    fp = res.get(f"fold_{parameter}")
    if fp is not None:
        ax.plot([fp], [res["fold_X"]], "k*", ms=8, label=f"fold {fp:.6f}")
    ax.set_xlabel(LABEL[parameter])
    ax.set_ylabel("$X$")
    ax.legend(fontsize=7)


def _critical_axes(ax, rows: list[dict], parameter: str) -> None:
    v = np.array([r[parameter] for r in rows], float)
    up = np.array([np.nan if r["upper"] is None else r["upper"] for r in rows], float)
    lo = np.array([np.nan if r["lower"] is None else r["lower"] for r in rows], float)
    ax.plot(v, up, "D-", ms=3, mfc="none", label="upper (exact fold)")
    ax.plot(v, lo, "+-", ms=5, label="lower (exact release)")
    th = [r.get("theory_NP_2pi") for r in rows]
    if all(t is not None for t in th):
        ax.plot(v, th, "k--", lw=0.8, label="$NP/2\\pi$ (Eq. 5)")
    ax.set_xlabel(LABEL.get(parameter, parameter))
    ax.set_ylabel("critical value")
    ax.legend(fontsize=7)


def render(config: Config, result: ExperimentResult, outdir: Path) -> list[Path]:
    """Draw every panel of ``config`` into ``outdir/<name>.png`` (and .pdf if asked)."""
    outdir = Path(outdir)
    counts = [_n_axes(config, p) for p in config.panels]
    n = sum(counts)
    ncols = min(3, n)
    nrows = math.ceil(n / ncols)
    fig = plt.figure(figsize=(4.2 * ncols, 3.6 * nrows))
    gs = fig.add_gridspec(nrows, ncols)
    slots = iter(range(n))

    def next_spec():
        k = next(slots)
        return gs[k // ncols, k % ncols]

    movie_files: list[Path] = []
    for panel in config.panels:
        data = result.plot_data.get(panel.id, {})
        res = result.results.get(panel.key, {}) if panel.key else result.results
        twist = config.model.model_copy(update=panel.model).twist
        tag = f" [{panel.key}]" if panel.key else ""
        if panel.kind == "radius_vs_P":
            ax = fig.add_subplot(next_spec())
            _profile_axes(ax, data.get("radius_profiles", {}), False, "P")
            ax.set_title(f"{panel.id}: circles", fontsize=9)
            ax = fig.add_subplot(next_spec())
            t = np.asarray(data.get("radius_table", []), float)
            if t.size:
                ax.plot(t[:, 0], t[:, 1], "D", mfc="none", label="relaxed")
                ax.plot(t[:, 0], t[:, 3], "k--", lw=0.8, label="$PN^2/(4K\\pi^2)$")
            ax.set_xlabel("$P$")
            ax.set_ylabel("$R$")
            ax.legend(fontsize=7)
            ax.set_title(f"{panel.id}: R versus P", fontsize=9)
        elif panel.kind == "profiles":
            ax = fig.add_subplot(next_spec())
            _profile_axes(ax, data.get("profiles", {}), twist, panel.parameter)
            ax.set_title(f"{panel.id}: profiles{tag}", fontsize=9)
            states = data.get("profiles", {})
            if states:
                from .movie import membrane_3d

                a3 = fig.add_subplot(next_spec(), projection="3d")
                key = list(states)[-1]
                membrane_3d(a3, np.asarray(states[key]), axes=True)
                a3.set_title(f"{panel.id}: the membrane at {LABEL.get(panel.parameter, panel.parameter)} = {key}",
                             fontsize=8)
        elif panel.kind == "sweep":
            ax = fig.add_subplot(next_spec())
            _sweep_axes(ax, data, panel.parameter, res)
            ax.set_title(f"{panel.id}: quasi-static sweep{tag}", fontsize=9)
        elif panel.kind == "fixed_x":
            a1 = fig.add_subplot(next_spec()) if panel.curves else None
            a2 = fig.add_subplot(next_spec())
            _fixed_x_axes(a1, a2, data, panel.parameter, res)
            if a1 is not None:
                a1.set_title(f"{panel.id}: v(X), fixed-X condition{tag}", fontsize=9)
            a2.set_title(f"{panel.id}: stationary branches{tag}", fontsize=9)
        elif panel.kind == "critical_vs":
            ax = fig.add_subplot(next_spec())
            _critical_axes(ax, data.get(f"critical_vs_{panel.parameter}", []), panel.parameter)
            ax.set_title(f"{panel.id}: critical values{tag}", fontsize=9)
        elif panel.kind == "continuation":
            ax = fig.add_subplot(next_spec())
            _continuation_axes(ax, data.get("continuation", []), panel.parameter, res)
            ax.set_title(f"{panel.id}: pseudo-arclength continuation{tag}", fontsize=9)
        elif panel.kind == "movie":
            from .movie import N_AXES, draw_panel

            movie_files += draw_panel(fig, [next_spec() for _ in range(N_AXES)], panel, data, outdir,
                                      dpi=config.output.dpi, title=config.title or config.name)
    title = config.title or config.name
    if result.partial:
        title += f"  (PARTIAL: {result.reason})"
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    paths = [outdir / f"{config.name}.png"]
    fig.savefig(paths[0], dpi=config.output.dpi)
    if config.output.pdf:
        paths.append(outdir / f"{config.name}.pdf")
        fig.savefig(paths[-1])
    plt.close(fig)
    return paths + movie_files
