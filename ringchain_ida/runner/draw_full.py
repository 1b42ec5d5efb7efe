"""Drawing of the ``full_space`` panel: the symmetric loop beside the full-space loop, and the states reached.

Axes: (a) the loop in the symmetric unknowns (as Fig. 6c), points that are unstable in the
full space marked; (b) the same loop in the full space (X = distance of i = 1 from the axis;
states held at a neck anywhere marked, with the neck positions on a second axis); (c) the
profiles (r_i, y_i) of the states the full-space loop jumps to, necks marked; (d) the first
of them in 3D.  Tables are read by column name (``draw``).
"""

from __future__ import annotations

import numpy as np

from .draw import BROKEN, View, label


def _loop(ax, v: View, prefix: str, title: str) -> None:
    parameter = v.panel.parameter
    styles = {
        f"{prefix}_up": ("D", "tab:blue", "up"),
        f"{prefix}_down": ("+", "tab:red", "down"),
        f"{prefix}_aborted": ("x", "gray", "aborted"),
    }
    for name, (mk, col, lab) in styles.items():
        t = v.table(name)
        if t is None:
            continue
        p, X, held, lead = t.column(parameter), t.column("X"), t.column("held"), t.column("leading_full")
        ax.plot(p, X, mk, ms=3, color=col, mfc="none", label=lab)
        unstable = np.isfinite(lead) & (lead > 0) & (held == 0)
        if unstable.any() and prefix == "symmetric":
            ax.plot(p[unstable], X[unstable], **BROKEN, label="unstable in the full space" if lab == "up" else None)
        if prefix == "full" and (held == 1).any():
            ax.plot(
                p[held == 1],
                X[held == 1],
                "s",
                ms=4,
                mfc="none",
                color="tab:purple",
                label="held at a neck" if lab == "up" else None,
            )
    ax.set_xlabel(label(parameter))
    ax.set_ylabel("$X$ (particle $i = 1$)")
    ax.legend(fontsize=7)
    ax.set_title(f"{v.panel.id}: {title}{v.tag}", fontsize=9)


def draw_full_space(axes, v: View) -> None:
    from .movie import membrane_3d

    a1, a2, a3, a4 = axes
    _loop(a1, v, "symmetric", "loop, symmetric unknowns")
    _loop(a2, v, "full", "loop, full space (perturbed)")
    for k in (f"full_space_upper_critical_{v.panel.parameter}",):
        if v.results.get(k) is not None:
            a2.axvline(v.results[k], color="0.6", lw=0.6, ls=":")
    landing = [d for d in v.data.get("landing", []) if d["kind"] != "end"] or v.data.get("landing", [])
    start = v.data.get("start_state")
    if start is not None:
        x, y = v.model.profile_2d(np.asarray(start))
        a3.plot(np.append(x, x[0]), np.append(y, y[0]), lw=0.8, ls="--", color="0.6", label="symmetric start")
    parameter = v.panel.parameter
    for d in landing:
        r = np.asarray(d["r"])
        x, y = v.model.profile_2d(r)
        (line,) = a3.plot(
            np.append(x, x[0]),
            np.append(y, y[0]),
            lw=1.1,
            label=f"{d['leg']} {d['kind']} at {label(parameter)} = {d[parameter]:g}",
        )
        for yn in d.get("necks", []):
            a3.plot([0.0], [yn], "o", ms=4, mfc="none", color=line.get_color())
    a3.set_xlabel(v.model.profile_xlabel)
    a3.set_ylabel("$y_i$")
    a3.set_aspect("equal", adjustable="datalim")
    a3.legend(fontsize=6)
    a3.set_title(f"{v.panel.id}: states the full space reaches (necks circled)", fontsize=9)
    if landing:
        d = landing[0]
        membrane_3d(a4, np.asarray(d["r"]), axes=True)
        a4.set_title(f"{v.panel.id}: {d['leg']} {d['kind']} at {label(parameter)} = {d[parameter]:g}, 3D", fontsize=8)
