"""Drawing of one panel's axes: one function per panel kind, reading the panel's tables by column name.

Every function takes a ``View`` (the panel, its model, its tables by name, its plot data,
its summary results, a title tag) and the axes the layout gave it.

The marker language below is the only one: every panel (and the movie figures) draws a
state of a kind with the same style, and no style means two things.

=============  ===========================================================================
``STABLE``     open blue diamond: a stationary state, stable (in the symmetric sector)
``UNSTABLE``   red plus: a stationary state, unstable
``BROKEN``     black cross over a point: unstable in the full space (symmetry-breaking)
``UNLABELLED`` grey dot: a stationary state whose stability was not computed
``HELD``       thick purple line: the held (contact, X = 0) branch
``UP``         open green triangle up: a quasi-static sweep leg with the parameter increasing
``DOWN``       open orange triangle down: the leg back (parameter decreasing)
``ABORTED``    grey dot on a grey line: a sweep leg cut short
``FOLD``       black star: the fold (upper critical value)
``RELEASE``    open black square: the release of the held state (lower critical value)
``ZERO``       open black circle: a zero of v(X) (a stationary state of the fixed-X scan)
``THEORY``     dashed black line: a closed form
``GRID``       dotted grey vertical line: a critical value on a sweep's grid
``PATH``       thin grey line: the continuation's path joining its points
``CLOSING``    dash-dotted grey vertical line: where the hysteresis closes (fold meets release)
``BAND``       black dot: the constricted particles 1 and N/2 + 1 (profiles, 3D views)
=============  ===========================================================================

Curves at several parameter values (profiles, v(X) curves, movie snapshots) take their
colour from ``sequence(j, n)`` (``SEQUENCE``, viridis) in the order of the values.

``finish(fig)`` makes a drawn figure readable: it fits titles into their axes, thins out
tick labels that overlap (2D and 3D axes) and moves every legend off the plotted data
(another corner, a corner made free by raising
the top of the y axis, or under the axes).
"""

from __future__ import annotations

import math
import textwrap
import warnings
from dataclasses import dataclass, field
from typing import Any

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib import cbook  # noqa: E402
from matplotlib.ticker import FixedLocator, FuncFormatter, MaxNLocator, NullFormatter, NullLocator  # noqa: E402
from matplotlib.transforms import ScaledTranslation  # noqa: E402

from ..experiments.base import Table  # noqa: E402
from ..model.base import Model  # noqa: E402

LABEL = {"F": "$F$", "phi0": r"$\phi_0$", "P": "$P$", "K_prime": "$K'$", "N": "$N$"}

# ---------------------------------------------------------------------------------------------
# the marker language (see the module docstring)

STABLE = dict(marker="D", ms=3.5, mfc="none", mew=0.9, color="tab:blue", ls="none")
UNSTABLE = dict(marker="+", ms=5.0, mew=1.0, color="tab:red", ls="none")
BROKEN = dict(marker="x", ms=3.5, mew=0.8, color="k", ls="none")
UNLABELLED = dict(marker=".", ms=3.0, color="0.45", ls="none")
HELD = dict(color="tab:purple", lw=2.5, ls="-", marker="none", alpha=0.75, solid_capstyle="butt")
UP = dict(marker="^", ms=3.5, mfc="none", mew=0.8, color="tab:green", ls="none")
DOWN = dict(marker="v", ms=3.5, mfc="none", mew=0.8, color="tab:orange", ls="none")
ABORTED = dict(marker=".", ms=3.0, color="0.5", ls="-", lw=0.5)
FOLD = dict(marker="*", ms=9.0, color="k", ls="none")
RELEASE = dict(marker="s", ms=5.5, mfc="none", mew=1.2, color="k", ls="none")
ZERO = dict(marker="o", ms=4.0, mfc="white", mec="k", mew=1.0, ls="none")
THEORY = dict(color="k", ls="--", lw=0.8, marker="none")
GRID = dict(color="0.55", lw=0.7, ls=":")
PATH = dict(color="0.75", lw=0.8, ls="-", marker="none")
CLOSING = dict(color="0.3", lw=0.8, ls="-.")
BAND = dict(marker="o", ms=3.0, color="k", ls="none")
LEGEND_FONT = 7
SEQUENCE = "viridis"


def sequence(j: int, n: int):
    """``SEQUENCE``: the colour of the j-th of n curves at increasing parameter values."""
    return matplotlib.colormaps[SEQUENCE](0.85 * j / max(n - 1, 1))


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


def legend(ax, **kw):
    """The axes' legend in small type; ``finish`` later moves it off the data if it covers any."""
    handles, _ = ax.get_legend_handles_labels()
    if not handles:
        return None
    return ax.legend(**{"fontsize": LEGEND_FONT, "loc": "best", "framealpha": 0.85, "handlelength": 1.6, **kw})


# ---------------------------------------------------------------------------------------------
# the panel kinds


def profiles(ax, states: dict, model: Model, parameter: str) -> None:
    """Closed profiles (``Model.profile_2d``) of the states keyed by parameter value."""
    n = len(states)
    for j, (key, r) in enumerate(states.items()):
        r = np.asarray(r)
        x, y = model.profile_2d(r)
        ax.plot(
            np.append(x, x[0]), np.append(y, y[0]), lw=1.2, color=sequence(j, n), label=f"{label(parameter)} = {key}"
        )
        N = x.size  # the drawn chain (the outer one of a bilayer)
        ax.plot(x[[0, N // 2]], y[[0, N // 2]], **BAND)
    ax.set_xlabel(model.profile_xlabel)
    ax.set_ylabel("$y_i$")
    ax.set_aspect("equal", adjustable="datalim")
    legend(ax)


def draw_radius(axes, v: View) -> None:
    ax, ax2 = axes
    circles = v.data.get("radius_profiles", {})
    for j, (key, r) in enumerate(circles.items()):
        r = np.asarray(r)
        ax.plot(
            np.append(r[:, 0], r[0, 0]),
            np.append(r[:, 1], r[0, 1]),
            lw=1.2,
            color=sequence(j, len(circles)),
            label=f"$P$ = {key}",
        )
    ax.set_xlabel("$x_i$")
    ax.set_ylabel("$y_i$")
    ax.set_aspect("equal", adjustable="datalim")
    legend(ax)
    ax.set_title(f"{v.panel.id}: circles", fontsize=9)
    t = v.table("radius")
    if t is not None:
        ax2.plot(t.column("P"), t.column("R_continuum"), **THEORY, label="$PN^2/(4K\\pi^2)$ (Eq. 3)")
        ax2.plot(t.column("P"), t.column("R"), **STABLE, label="stable (relaxed circle)")
    ax2.set_xlabel("$P$")
    ax2.set_ylabel("$R$")
    legend(ax2)
    ax2.set_title(f"{v.panel.id}: R versus P", fontsize=9)


def draw_profiles(axes, v: View) -> None:
    from .movie import membrane_3d

    ax = axes[0]
    states = v.data.get("profiles", {})
    profiles(ax, states, v.model, v.panel.parameter)
    ax.set_title(f"{v.panel.id}: profiles{v.tag}", fontsize=9)
    if states and len(axes) > 1:
        key = list(states)[-1]
        membrane_3d(
            axes[1], v.model.chains(np.asarray(states[key]))[0], axes=True, color=sequence(len(states) - 1, len(states))
        )
        axes[1].set_title(f"{v.panel.id}: the membrane at {label(v.panel.parameter)} = {key}", fontsize=9)


def _held_spans(p: np.ndarray, held: np.ndarray) -> list[tuple[float, float]]:
    """The parameter intervals of consecutive held points (in table order)."""
    out, start = [], None
    for k in range(p.size + 1):
        on = k < p.size and held[k]
        if on and start is None:
            start = k
        elif not on and start is not None:
            seg = p[start:k]
            out.append((float(seg.min()), float(seg.max())))
            start = None
    return out


def draw_sweep(axes, v: View) -> None:
    (ax,) = axes
    parameter = v.panel.parameter
    legs = {"sweep_up": (UP, "sweep up"), "sweep_down": (DOWN, "sweep down"), "sweep_aborted": (ABORTED, "aborted")}
    spans, broken = [], []
    for name, (style, lab) in legs.items():
        t = v.table(name)
        if t is None:
            continue
        p, X, held = t.column(parameter), t.column("X"), t.column("held") == 1
        stable_full = t.column("stable_full")  # NaN where not labelled
        ax.plot(p, X, **style, label=lab, zorder=2)
        spans += _held_spans(p, held)
        unstable = np.isfinite(stable_full) & (stable_full == 0) & ~held
        broken += list(zip(p[unstable], X[unstable], strict=True))
    for k, (a, b) in enumerate(spans):
        ax.plot([a, b], [0.0, 0.0], **HELD, zorder=1, label="_" if k else "held (contact)")
    if broken:
        ax.plot(*np.array(broken).T, **BROKEN, label="symmetry-breaking unstable", zorder=3)
    grid_label = "critical values on the grid"
    for k in (f"upper_critical_{parameter}", f"lower_critical_{parameter}"):
        if v.results.get(k) is not None:
            ax.axvline(v.results[k], **GRID, label=grid_label)
            grid_label = "_"
    ax.set_xlabel(label(parameter))
    ax.set_ylabel("$X$")
    legend(ax)
    ax.set_title(f"{v.panel.id}: quasi-static sweep{v.tag}", fontsize=9)


def _stationary(ax, p: np.ndarray, X: np.ndarray, stable: np.ndarray, stable_full: np.ndarray | None) -> None:
    """Stationary states in the marker language: stable, unstable, unlabelled, full-space unstable."""
    known = np.isfinite(stable)
    st, un = known & (stable == 1), known & (stable == 0)
    if st.any():
        ax.plot(p[st], X[st], **STABLE, label="stable", zorder=3)
    if un.any():
        ax.plot(p[un], X[un], **UNSTABLE, label="unstable", zorder=3)
    if (~known).any():
        ax.plot(p[~known], X[~known], **UNLABELLED, label="stability not computed", zorder=3)
    if stable_full is not None:
        broken = st & np.isfinite(stable_full) & (stable_full == 0)
        if broken.any():
            ax.plot(p[broken], X[broken], **BROKEN, label="symmetry-breaking unstable", zorder=4)


def _fold_release(ax, res: dict, parameter: str, digits: int = 5) -> None:
    fp = res.get(f"fold_{parameter}")
    if fp is not None and res.get("fold_X") is not None:
        ax.plot([fp], [res["fold_X"]], **FOLD, label=f"fold {fp:.{digits}f}", zorder=5)
    rp = res.get(f"release_{parameter}")
    if rp is not None:
        ax.plot([rp], [0.0], **RELEASE, label=f"release {rp:.{digits}f}", zorder=5)


def draw_fixed_x(axes, v: View) -> None:
    parameter, res = v.panel.parameter, v.results
    if len(axes) == 2:
        ax1 = axes[0]
        curves = v.data.get("v_curves", {})
        ax1.axhline(0.0, color="k", lw=0.6)
        for j, (key, (Xs, vs)) in enumerate(curves.items()):
            ax1.plot(Xs, vs, lw=1.2, color=sequence(j, len(curves)), label=f"{label(parameter)} = {key}")
        zs = [z for key in curves for z in res.get("zeros", {}).get(key, [])]
        if zs:
            ax1.plot(zs, np.zeros(len(zs)), **ZERO, label="zeros: stationary states", zorder=4)
        ax1.set_xlabel("$X$")
        ax1.set_ylabel("$v = dx_1/dt$")
        legend(ax1)
        ax1.set_title(f"{v.panel.id}: v(X), fixed-X condition{v.tag}", fontsize=9)
    ax2 = axes[-1]
    t = v.table("stationary_branch")
    right = []
    if t is not None:
        p = t.column(parameter)
        _stationary(ax2, p, t.column("X"), t.column("stable"), t.column("stable_full"))
        right = list(p[np.isfinite(p)])
    rp = res.get(f"release_{parameter}")
    if rp is not None:
        fp = res.get(f"fold_{parameter}")
        end = max([rp * 1.02, *right, *([fp] if fp is not None else [])])
        ax2.plot([rp, end], [0.0, 0.0], **HELD, label="held (contact)", zorder=2)
    _fold_release(ax2, res, parameter)
    ax2.set_xlabel(label(parameter))
    ax2.set_ylabel("stationary $X$")
    legend(ax2)
    ax2.set_title(f"{v.panel.id}: stationary branches{v.tag}", fontsize=9)


def draw_continuation(axes, v: View) -> None:
    (ax,) = axes
    parameter = v.panel.parameter
    t = v.table("branch")
    free_max = None
    if t is not None:
        seg, p, X, st = t.column("segment"), t.column(parameter), t.column("X"), t.column("stable")
        free, held = seg == 0, seg == 1
        ax.plot(np.where(free, p, np.nan), np.where(free, X, np.nan), **PATH, zorder=1)
        _stationary(ax, p[free], X[free], st[free], None)
        hp = p[held]
        if hp.size:
            free_max = float(np.nanmax(p[free])) if free.any() else None
            far = free_max is not None and hp.max() > 1.5 * free_max
            lab = f"held (contact), to {label(parameter)} = {hp.max():.3g}" if far else "held (contact)"
            for a, b in _held_spans(p, held):
                ax.plot([a, b], [0.0, 0.0], **HELD, label=lab, zorder=2)
                lab = "_"
            un = held & (st == 0)
            if un.any():
                ax.plot(p[un], X[un], **UNSTABLE, zorder=3)
            if far:  # the held branch is X = 0 up to p_max: keep the interesting part in view
                lo = float(np.nanmin(p))
                ax.set_xlim(lo - 0.03 * (free_max - lo), free_max + 0.12 * (free_max - lo))
    _fold_release(ax, v.results, parameter, digits=6)
    ax.set_xlabel(label(parameter))
    ax.set_ylabel("$X$")
    legend(ax)
    ax.set_title(f"{v.panel.id}: pseudo-arclength continuation{v.tag}", fontsize=9)


def draw_critical(axes, v: View) -> None:
    (ax,) = axes
    parameter = v.panel.parameter
    rows = v.data.get(f"critical_vs_{parameter}", [])
    val = np.array([r[parameter] for r in rows], float)
    up = np.array([np.nan if r["upper"] is None else r["upper"] for r in rows], float)
    lo = np.array([np.nan if r["lower"] is None else r["lower"] for r in rows], float)
    th = [r.get("theory_NP_2pi") for r in rows]
    if rows and all(x is not None for x in th):
        ax.plot(val, th, **THEORY, label="$NP/2\\pi$ (Eq. 5)")
    ax.plot(val, up, **{**FOLD, "ls": "-", "lw": 1.0, "ms": 7}, label="upper: fold (exact)")
    ax.plot(val, lo, **{**RELEASE, "ls": "-", "lw": 1.0, "ms": 4.5}, label="lower: release (exact)")
    if parameter == "N" and val.size and val.min() > 0 and val.max() > 4 * val.min():
        ax.set_xscale("log")  # N doubles from value to value: ticks at the values, as integers
        ax.xaxis.set_major_locator(FixedLocator(val))
        ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f"{x:.0f}"))
        ax.xaxis.set_minor_locator(NullLocator())
    kc = v.results.get(f"closing_{parameter}")
    if kc is not None:
        ax.axvline(kc, **CLOSING, label=f"hysteresis closes, {label(parameter)} = {kc:.4g}")
    ax.set_xlabel(label(parameter))
    ax.set_ylabel(f"critical {label(getattr(v.panel, 'driven', ''))}")
    legend(ax)
    ax.set_title(f"{v.panel.id}: critical values{v.tag}", fontsize=9)


# ---------------------------------------------------------------------------------------------
# readability: titles, tick labels, legends


def tick_labels(axis, minor: bool = False) -> list:
    """The (major or minor) tick labels of ``axis`` drawn: visible, non-empty, inside the view interval."""
    lo, hi = sorted(axis.get_view_interval())
    eps = 1e-9 * max(hi - lo, 1e-300)
    out = []
    for tick in axis.get_minor_ticks() if minor else axis.get_major_ticks():
        if not lo - eps <= tick.get_loc() <= hi + eps:
            continue
        out += [t for t in (tick.label1, tick.label2) if t.get_visible() and t.get_text().strip()]
    return out


def axes_axes(ax) -> list:
    """The axes' axis objects that are drawn: x and y (and z in 3D); none when the axes are switched off."""
    on = getattr(ax, "_axis3don", ax.axison)  # 3D axes keep their on/off state apart from the 2D frame
    if not on:
        return []
    return [ax.xaxis, ax.yaxis] + ([ax.zaxis] if hasattr(ax, "zaxis") else [])


def _overlap(a, b, pad: float = -2.0) -> bool:
    """Whether two display boxes overlap; with ``pad`` < 0 a gap narrower than -pad pixels counts too."""
    return a.x0 < b.x1 - pad and b.x0 < a.x1 - pad and a.y0 < b.y1 - pad and b.y0 < a.y1 - pad


def _clash(boxes: list) -> bool:
    return any(_overlap(boxes[i], boxes[j]) for i in range(len(boxes)) for j in range(i + 1, len(boxes)))


def _thin(axis, n: int) -> None:
    """Fewer ticks on ``axis`` than its ``n`` labels; with two or fewer, smaller type, then no labels."""
    if n > 2:
        k = max(1, n - 2)
        axis.set_major_locator(MaxNLocator(nbins=k, steps=[1, 2, 2.5, 5, 10], min_n_ticks=1 if k == 1 else 2))
        return
    size = axis.get_ticklabels()[0].get_fontsize() if axis.get_ticklabels() else 6
    if size > 5.5:
        axis.set_tick_params(labelsize=size - 1)
    else:
        axis.set_major_formatter(NullFormatter())


def _thin_ticks(ax, renderer) -> bool:
    """Thin out the ticks of every axis of ``ax`` whose labels overlap (each other or another axis');
    move axis labels that sit on tick labels away from their axis."""
    boxes = {axis: [t.get_window_extent(renderer) for t in tick_labels(axis)] for axis in axes_axes(ax)}
    minor = False
    for axis in boxes:  # minor tick labels (log axes) that touch any other label go
        small = [t.get_window_extent(renderer) for t in tick_labels(axis, minor=True)]
        if small and _clash(small + boxes[axis]):
            axis.set_minor_formatter(NullFormatter())
            minor = True
    crowded = {axis for axis, bb in boxes.items() if _clash(bb)}
    axes_ = list(boxes)
    for i, a in enumerate(axes_):
        for b in axes_[i + 1 :]:
            if any(_overlap(p, q) for p in boxes[a] for q in boxes[b]):
                crowded.add(a if len(boxes[a]) >= len(boxes[b]) else b)
    for axis in crowded:
        _thin(axis, len(boxes[axis]))
    moved = False
    everything = [b for bb in boxes.values() for b in bb]
    for axis in boxes:  # an axis label on top of tick labels moves away from the axis
        lab = axis.label
        if (
            lab.get_visible()
            and lab.get_text()
            and axis.labelpad < 24
            and any(_overlap(lab.get_window_extent(renderer), b) for b in everything)
        ):
            axis.labelpad += 3
            moved = True
    return bool(crowded) or minor or moved


def _fit_title(ax, renderer) -> bool:
    """Break a title wider than its axes onto two lines (once)."""
    title = ax.title
    text = title.get_text()
    if not text or "\n" in text or title.get_window_extent(renderer).width <= 1.08 * ax.bbox.width:
        return False
    title.set_text(_wrap(text, 2))
    return True


def _wrap(text: str, lines: int) -> str:
    """``text`` on ``lines`` lines of about equal length (the shortest width that needs no more lines)."""
    for width in range(max(10, -(-len(text) // lines)), len(text) + 1):
        parts = textwrap.wrap(text, width=width)
        if len(parts) <= lines:
            return "\n".join(parts)
    return text


def _fit_suptitle(fig, renderer) -> bool:
    """Break a figure title wider than the figure onto as many lines as it needs (once)."""
    title = getattr(fig, "_suptitle", None)
    if title is None or "\n" in title.get_text() or not title.get_text():
        return False
    w = title.get_window_extent(renderer).width
    if w <= 0.98 * fig.bbox.width:
        return False
    text = title.get_text()
    lines = math.ceil(w / (0.9 * fig.bbox.width))
    title.set_text(_wrap(text, lines))
    return True


def data_points(ax, step: float = 2.0, references: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Display coordinates of the data drawn in ``ax`` and the radius (px) each one covers.

    Markers, and points every ``step`` px along lines; a marker covers half its size, a line
    half its width.  ``references`` adds the lines not in data coordinates (``axvline``,
    ``axhline``).  Only what lies inside the axes.
    """
    px = ax.figure.dpi / 72.0
    pts, rad = [np.empty((0, 2))], [np.empty(0)]
    for line in ax.get_lines():
        if not line.get_visible() or (not references and line.get_transform() is not ax.transData):
            continue
        xy = line.get_transform().transform(np.asarray(line.get_xydata(), float))
        if line.get_marker() not in (None, "None", "none", "", " "):
            m = xy[np.isfinite(xy).all(axis=1)]
            pts.append(m)
            rad.append(np.full(len(m), 0.5 * line.get_markersize() * px))
        if line.get_linestyle() not in ("None", "none", "", " ") and len(xy) > 1:
            a, b = xy[:-1], xy[1:]
            ok = np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1)
            a, b = a[ok], b[ok]
            n = np.maximum(1, np.ceil(np.hypot(*(b - a).T) / step).astype(int))
            s = np.concatenate([np.arange(k) / k for k in n]) if n.size else np.empty(0)
            i = np.repeat(np.arange(a.shape[0]), n)
            seg = np.vstack([a[i] + s[:, None] * (b[i] - a[i]), b])
            pts.append(seg)
            rad.append(np.full(len(seg), 0.5 * line.get_linewidth() * px))
    p, r = np.vstack(pts), np.concatenate(rad)
    bb = ax.bbox
    inside = (p[:, 0] >= bb.x0) & (p[:, 0] <= bb.x1) & (p[:, 1] >= bb.y0) & (p[:, 1] <= bb.y1)
    return p[inside], r[inside]


def legend_covers(ax, renderer, points: tuple[np.ndarray, np.ndarray] | None = None, pad: float = 1.0) -> int:
    """How many of the axes' data points (with their marker size) lie under its legend (0 without one)."""
    leg = ax.get_legend()
    if leg is None:
        return 0
    p, r = data_points(ax) if points is None else points
    b = leg.get_window_extent(renderer)
    e = r + pad
    return int(
        np.count_nonzero((p[:, 0] >= b.x0 - e) & (p[:, 0] <= b.x1 + e) & (p[:, 1] >= b.y0 - e) & (p[:, 1] <= b.y1 + e))
    )


LOCATIONS = (
    "upper right",
    "upper left",
    "lower left",
    "lower right",
    "center right",
    "center left",
    "upper center",
    "lower center",
    "center",
)


def _below(ax, renderer) -> None:
    """The legend of ``ax`` under its x axis (tick labels and label), in as many columns as fit its width."""
    xa = ax.xaxis.get_tightbbox(renderer)
    drop = (ax.bbox.y0 - xa.y0 if xa is not None else 0.0) + 3.0  # px under the axes taken by the x axis
    anchor = ax.transAxes + ScaledTranslation(0.0, -drop / ax.figure.dpi, ax.figure.dpi_scale_trans)
    n = len(ax.get_legend().texts)
    for ncols in range(min(n, 3), 0, -1):
        leg = legend(ax, loc="upper center", bbox_to_anchor=(0.5, 0.0), bbox_transform=anchor, ncols=ncols)
        if leg.get_window_extent(renderer).width <= 1.1 * ax.bbox.width:
            break


def _free_location(ax, renderer, points, locations) -> bool:
    leg = ax.get_legend()
    for loc in locations:
        leg.set_loc(loc)
        if not legend_covers(ax, renderer, points):
            return True
    return False


def _place_legend(ax, renderer) -> bool:
    """Move the legend of ``ax`` off the plotted data (and off reference lines where it can).

    In this order: a corner free of everything, a corner free of data points (reference
    lines may pass under it), a corner made free by raising the top of the y axis, under
    the axes.  Returns whether it moved the legend.
    """
    leg = ax.get_legend()
    if leg is None:
        return False
    everything, data = data_points(ax), data_points(ax, references=False)
    if not legend_covers(ax, renderer, everything):
        return False
    loc = leg._loc
    if not legend_covers(ax, renderer, data):  # only reference lines under it: a better corner, else stay
        if _free_location(ax, renderer, everything, LOCATIONS):
            return True
        leg.set_loc(loc)
        return False
    if _free_location(ax, renderer, everything, LOCATIONS) or _free_location(ax, renderer, data, LOCATIONS):
        return True
    if _headroom(ax, renderer):
        return True
    _below(ax, renderer)
    return True


def _headroom(ax, renderer) -> bool:
    """Raise the top of a (free-aspect, linear) y axis by the legend's height and put the legend there."""
    leg = ax.get_legend()
    if ax.get_aspect() != "auto" or ax.get_yscale() != "linear" or ax.get_autoscaley_on() is False:
        return False
    y0, y1 = ax.get_ylim()
    f = (leg.get_window_extent(renderer).height + 8.0) / ax.bbox.height
    if f >= 0.5:
        return False
    ax.set_ylim(y0, y1 + (y1 - y0) * f / (1.0 - f))
    top = ("upper right", "upper left", "upper center")
    if _free_location(ax, renderer, data_points(ax, references=False), top):
        return True
    ax.set_ylim(y0, y1)
    return False


def finish(fig, *, layout: bool = True, rounds: int = 8, raster: bool = False) -> bool:
    """Make a drawn figure readable: titles fitted, no overlapping tick labels, no legend over data.

    ``layout`` runs ``tight_layout`` each round (figures laid out by hand pass False).  Each round
    draws the figure to measure it; ``raster`` makes the draws after the first real Agg draws (as
    ``savefig`` makes them), and the result is True when the last draw saw nothing to change, so
    the canvas already holds the finished image (``plots.render`` writes it without drawing the
    figure once more: the same pixels, and the same bytes, as ``savefig``).  Else False.
    """
    for i in range(rounds):
        if layout:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)
                fig.tight_layout()
        rastered = raster and i > 0  # the first round nearly always changes something: no pixels for it
        if rastered:
            with cbook._setattr_cm(fig.canvas, _is_saving=True):  # as savefig draws
                fig.canvas.draw()
        else:
            fig.draw_without_rendering()  # the layout (tick positions, text extents) without rasterising
        renderer = fig.canvas.get_renderer()
        changed = _fit_suptitle(fig, renderer)
        for ax in fig.axes:
            changed |= _fit_title(ax, renderer)
            changed |= _thin_ticks(ax, renderer)
        for ax in fig.axes:
            changed |= _place_legend(ax, renderer)
        if not changed:  # (the checks leave the figure exactly as drawn: a legend tried elsewhere goes back)
            return rastered
    if layout:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            fig.tight_layout()
    return False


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
            ax.plot(
                p[k],
                X[k],
                "-",
                color="tab:green",
                lw=1.0 if s > 0 else 0.6,
                label="bifurcating branch" if s > 0 else None,
            )
        ax.plot(p[st], X[st], "o", ms=2, mfc="none", color="tab:green", ls="none", label="bifurcating, stable")
    bp = res.get(f"branch_point_{parameter}")
    if bp is not None:
        tag = res.get("bifurcation") or ""
        ax.plot(
            [bp],
            [res["branch_point_X"]],
            "k*",
            ms=9,
            label=f"branch point {bp:.8f} {_sectors_text(res.get('branch_point_sectors'))} {tag}",
        )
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
        ax.plot(
            g.column(p2),
            g.column("grid"),
            "D",
            ms=4,
            mfc="none",
            color="k",
            ls="none",
            label="one-parameter folds (grid)",
        )
    b = v.table("branch_point_curve")
    if b is not None:
        ax.plot(
            b.column(p2), b.column(p1), "--", color="tab:red", lw=1.0, label="branch point (full-space stability lost)"
        )
    c = v.table("branch_point_check")
    if c is not None:
        ax.plot(
            c.column(p2),
            c.column("located"),
            "x",
            ms=5,
            color="tab:red",
            ls="none",
            label="one-parameter branch points",
        )
    cusp = res.get(f"cusp_{p2}")
    if cusp is not None:
        ax.plot([cusp], [res[f"cusp_{p1}"]], "k*", ms=9, label=f"fold meets contact: {label(p2)} = {cusp:.6f}")
    ax.set_xlabel(label(p2))
    ax.set_ylabel(label(p1))
    ax.legend(fontsize=7)
    ax.set_title(f"{panel.id}: fold curve{v.tag}", fontsize=9)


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
    ax.loglog(
        q,
        t.column("bending_theory"),
        "k-",
        lw=0.8,
        label=f"lattice theory, $\\kappa$ = {v.results.get('kappa_eff_theory', float('nan')):.4g}",
    )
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
