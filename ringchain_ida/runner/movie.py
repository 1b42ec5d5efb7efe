"""Movies and 3D views of the membrane: a GIF and an MP4, a PNG strip, the NPZ data.

The membrane is drawn in 3D as the surface of revolution of its profile (r_i, y_i) about the
y axis (r_i = sqrt(x_i^2 + z_i^2); for the planar problems r_i = x_i on the right half) with
the chain drawn on it, and with a few copies of the chain rotated about the y axis (the
meridians of the balloon; in the twist problem they show how the chain winds).  Plot axes
are (x, z, y), so the axis of revolution y points up.

Files of a ``movie`` panel ``<id>`` (written by ``write_movie`` into the results folder):

``<id>.gif``             the animation (matplotlib's Pillow writer)
``<id>.mp4``             the same as H.264 MP4 (matplotlib's FFMpegWriter with the ffmpeg binary that the
                         ``imageio-ffmpeg`` wheel ships; a system ffmpeg on the PATH is the fallback)
``<id>_strip.png``       ``snapshots`` frames side by side: 3D view above, profile below
``<id>_trajectory.npz``  ``t`` (frames,), ``r`` (frames, N, 3), ``held`` (frames,), ``trace``
                         (steps, 5: t, X, r, held, path length), ``parameter``, ``from_value``,
                         ``to_value``, ``kind`` (the model kind); ``numpy.load(path)`` reads it
"""

from __future__ import annotations

import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.animation import FFMpegWriter, PillowWriter  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from . import draw  # noqa: E402
from .draw import BAND, HELD, sequence  # noqa: E402

# the movie's own marks (the states themselves use draw's marker language)
TRACE = dict(lw=1.2, color="k")  # X(t) along the CVODE steps
FRAME = dict(marker=".", ms=3.0, color="0.5", ls="none")  # the output times
SNAPSHOT = dict(marker="o", ms=7.0, mfc="none", mew=1.3, ls="none")  # a snapshot (coloured as its profile)
EVENT = dict(color="0.5", ls=":", lw=0.8)  # a contact / release switch


# ---------------------------------------------------------------------------------------------
# geometry of the views


def meridian(r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The right half of the profile, bottom to top: (r_i, y_i) for i = 3N/4+1 .. N, 1 .. N/4+1."""
    r = np.asarray(r)
    N = r.shape[0]
    idx = np.roll(np.arange(N), N // 4)[: N // 2 + 1]
    return np.hypot(r[idx, 0], r[idx, 2]), r[idx, 1]


def signed_profile(r: np.ndarray, model) -> tuple[np.ndarray, np.ndarray]:
    """The closed 2D profile of the model (``Model.profile_2d``): (x_i, y_i), or (+/- r_i, y_i) when twisted."""
    x, y = model.profile_2d(np.asarray(r))
    return np.append(x, x[0]), np.append(y, y[0])


def extent(states: np.ndarray) -> tuple[float, float, float]:
    """(largest distance from the y axis, min y, max y) over all states (fixed movie limits)."""
    s = np.asarray(states).reshape(-1, np.asarray(states).shape[-2], 3)
    rho = float(np.hypot(s[..., 0], s[..., 2]).max())
    return max(rho, 1e-9), float(s[..., 1].min()), float(s[..., 1].max())


def membrane_3d(
    ax,
    r: np.ndarray,
    *,
    limits: tuple[float, float, float] | None = None,
    color: str = "tab:blue",
    chain_color: str = "k",
    meridians: int = 6,
    n_theta: int = 36,
    n_meridian: int = 101,
    alpha: float = 0.25,
    setup: bool = True,
    axes: bool = False,
) -> list:
    """Draw the membrane of state ``r`` on the 3D axes ``ax``: surface of revolution, chain, meridians.

    ``setup`` sets the limits, aspect and view (skip it when redrawing a movie frame); ``axes``
    keeps the 3D axes, ticks and panes (off by default: the 2D profile carries the scale).
    Returns the artists drawn.
    """
    r = np.asarray(r, float)
    rho, y = meridian(r)
    M = rho.size
    keep = np.unique(np.r_[np.round(np.linspace(0, M - 1, min(n_meridian, M))).astype(int), M // 2])
    th = np.linspace(0.0, 2.0 * np.pi, n_theta)
    R, T = np.meshgrid(rho[keep], th)
    Y = np.broadcast_to(y[keep], R.shape)
    out = [ax.plot_surface(R * np.cos(T), R * np.sin(T), Y, color=color, alpha=alpha, linewidth=0, shade=True)]
    closed = np.vstack([r, r[:1]])
    for k in range(1, meridians):  # the chain rotated about y: meridians (planar) or twisted lines
        a = 2.0 * np.pi * k / meridians
        c, s = np.cos(a), np.sin(a)
        out += ax.plot(
            c * closed[:, 0] + s * closed[:, 2],
            -s * closed[:, 0] + c * closed[:, 2],
            closed[:, 1],
            lw=0.6,
            color="midnightblue",
            alpha=0.35,
        )
    out += ax.plot(closed[:, 0], closed[:, 2], closed[:, 1], lw=1.4, color=chain_color)
    N = r.shape[0]
    out += ax.plot(r[[0, N // 2], 0], r[[0, N // 2], 2], r[[0, N // 2], 1], **BAND)
    if setup:
        setup_3d(ax, limits if limits is not None else extent(r[None]), axes=axes)
    return out


def setup_3d(ax, limits: tuple[float, float, float], *, axes: bool = False) -> None:
    """Limits, equal aspect (``set_box_aspect`` with the data extents), view and ticks of a 3D membrane view.

    Slender shapes (much taller than wide, or much wider than tall) are seen from a lower
    elevation, so their long side is not foreshortened; with ``axes`` the horizontal axes
    carry at most three ticks (``draw.finish`` thins them further if their labels overlap).
    """
    ext, y0, y1 = limits
    height = max(y1 - y0, 1e-9)
    ax.set_xlim(-ext, ext)
    ax.set_ylim(-ext, ext)
    ax.set_zlim(y0, y1)
    slender = max(height / (2 * ext), 2 * ext / height)
    tall = height > 2.2 * 2 * ext  # a larger zoom would clip the top and bottom
    ax.set_box_aspect((2 * ext, 2 * ext, height), zoom=1.0 if axes or tall else 1.1)
    ax.view_init(elev=18 if slender < 2.5 else 10, azim=-55)
    if axes:
        ax.set_xlabel("x", fontsize=7, labelpad=-4)
        ax.set_ylabel("z", fontsize=7, labelpad=-4)
        ax.set_zlabel("y", fontsize=7, labelpad=2)
        ax.tick_params(labelsize=6, pad=-2)
        for axis, n in ((ax.xaxis, 3), (ax.yaxis, 3), (ax.zaxis, 5)):
            axis.set_major_locator(MaxNLocator(nbins=n - 1, steps=[1, 2, 2.5, 5, 10], symmetric=axis is not ax.zaxis))
    else:
        ax.set_axis_off()


def profile_2d(
    ax,
    r: np.ndarray,
    model,
    *,
    limits: tuple[float, float, float] | None = None,
    ref: np.ndarray | None = None,
    setup: bool = True,
    **kw: Any,
) -> list:
    """The 2D profile of ``r`` (and of ``ref``, faint, when ``setup``), with fixed limits if given."""
    out = []
    if ref is not None and setup:
        out += ax.plot(*signed_profile(ref, model), lw=0.8, ls="--", color="0.6")
    xs, ys = signed_profile(r, model)
    out += ax.plot(xs, ys, **{"lw": 1.3, "color": "tab:blue", **kw})
    N = xs.size - 1  # the closed curve of the drawn chain
    out += ax.plot(xs[[0, N // 2]], ys[[0, N // 2]], **BAND)
    if setup:
        if limits is not None:
            ext, y0, y1 = limits
            pad = 0.05 * max(ext, y1 - y0)
            ax.set_xlim(-ext - pad, ext + pad)
            ax.set_ylim(y0 - pad, y1 + pad)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel(model.profile_xlabel, fontsize=8)
        ax.set_ylabel("$y_i$", fontsize=8)
        ax.tick_params(labelsize=7)
    return out


def snapshot_indices(n_frames: int, k: int) -> list[int]:
    """``k`` frame indices spread evenly from the first to the last frame."""
    k = max(1, min(k, n_frames))
    return sorted({int(round(i)) for i in np.linspace(0, n_frames - 1, k)})


def _label(data: dict[str, Any], k: int) -> str:
    t, r = float(data["times"][k]), np.asarray(data["states"][k])
    X = float(np.hypot(r[0, 0], r[0, 2]))
    held = " held" if bool(np.asarray(data["held"])[k]) else ""
    return f"t = {t:.4g}, X = {X:.3f}{held}"


def _what(data: dict[str, Any]) -> str:
    p = data.get("parameter", "")
    return f"{draw.label(p)}: {data.get('from_value', 0):g} $\\to$ {data.get('to_value', 0):g}"


# ---------------------------------------------------------------------------------------------
# files


def write_npz(path: Path, data: dict[str, Any]) -> Path:
    """The trajectory as NPZ (see the module docstring for the arrays)."""
    with open(path, "wb") as f:
        np.savez_compressed(
            f,
            t=np.asarray(data["times"], float),
            r=np.asarray(data["states"], float),
            held=np.asarray(data["held"], bool),
            trace=np.asarray(data["trace"], float),
            parameter=np.asarray(str(data.get("parameter", ""))),
            from_value=np.asarray(float(data.get("from_value", np.nan))),
            to_value=np.asarray(float(data.get("to_value", np.nan))),
            kind=np.asarray(str(data["model"].kind)),
        )
    return path


def animation_figure(data: dict[str, Any], *, title: str = "", dpi: int = 80):
    """The animation's figure and ``show(k)``, which draws frame ``k`` into it (profile left, 3D right)."""
    states, model = np.asarray(data["states"]), data["model"]
    lim = extent(states)
    fig = plt.figure(figsize=(8.0, 4.2), dpi=dpi)
    a1 = fig.add_subplot(1, 2, 1)
    a2 = fig.add_subplot(1, 2, 2, projection="3d")
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.1, top=0.86, wspace=0.05)
    head = fig.suptitle("", fontsize=9)
    drawn: list = []
    shown: list[int] = []

    def show(k: int) -> None:
        nonlocal drawn
        for artist in drawn:
            artist.remove()
        first = not shown
        drawn = profile_2d(a1, states[k], model, limits=lim, ref=states[0], setup=first)
        if first:
            drawn = drawn[1:]  # keep the reference profile
        drawn += membrane_3d(a2, model.chains(states[k])[0], limits=lim, setup=first)
        head.set_text(f"{title}  {_what(data)}:  {_label(data, k)}")
        if first:
            draw.finish(fig, layout=False)
        shown.append(k)

    return fig, show


def write_animation(
    path: Path, data: dict[str, Any], *, fps: int = 12, dpi: int = 80, title: str = "", writer: str = "pillow"
) -> Path:
    """The frames as an animation: profile (left) and 3D membrane (right) at each output time."""
    fig, show = animation_figure(data, title=title, dpi=dpi)
    w = (
        PillowWriter(fps=fps)
        if writer == "pillow"
        else FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    )
    with w.saving(fig, str(path), dpi):
        for k in range(np.asarray(data["states"]).shape[0]):
            show(k)
            w.grab_frame()
    plt.close(fig)
    return path


def strip_figure(data: dict[str, Any], *, snapshots: int = 6, dpi: int = 120, title: str = ""):
    """The strip of snapshots as a figure: 3D membrane above, profile below, time under each."""
    states, model = np.asarray(data["states"]), data["model"]
    lim = extent(states)
    idx = snapshot_indices(states.shape[0], snapshots)
    n = len(idx)
    fig = plt.figure(figsize=(2.4 * n, 5.2), dpi=dpi)
    for j, k in enumerate(idx):
        a = fig.add_subplot(2, n, j + 1, projection="3d")
        membrane_3d(a, model.chains(states[k])[0], limits=lim)
        a.set_title(_label(data, k), fontsize=7)
        b = fig.add_subplot(2, n, n + j + 1)
        profile_2d(b, states[k], model, limits=lim, ref=states[0])
    fig.suptitle(f"{title}  {_what(data)}", fontsize=10)
    fig.subplots_adjust(left=0.04, right=0.99, bottom=0.08, top=0.9, wspace=0.3, hspace=0.1)
    draw.finish(fig, layout=False)
    return fig


def write_strip(path: Path, data: dict[str, Any], *, snapshots: int = 6, dpi: int = 120, title: str = "") -> Path:
    """A PNG strip of snapshots (``strip_figure``)."""
    fig = strip_figure(data, snapshots=snapshots, dpi=dpi, title=title)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def ffmpeg_path() -> str | None:
    """The ffmpeg executable: imageio-ffmpeg's bundled binary, else one on the PATH, else None."""
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return shutil.which("ffmpeg")


def ffmpeg_available() -> bool:
    exe = ffmpeg_path()
    if exe is not None:
        matplotlib.rcParams["animation.ffmpeg_path"] = exe
    return exe is not None


def write_movie(
    outdir: Path,
    panel_id: str,
    data: dict[str, Any],
    *,
    fps: int = 12,
    snapshots: int = 6,
    dpi: int = 120,
    title: str = "",
    mp4: bool | None = None,
) -> list[Path]:
    """All files of one movie panel into ``outdir``; returns their paths."""
    outdir = Path(outdir)
    if "states" not in data or len(data["states"]) == 0:
        return []
    paths = [
        write_npz(outdir / f"{panel_id}_trajectory.npz", data),
        write_strip(outdir / f"{panel_id}_strip.png", data, snapshots=snapshots, dpi=dpi, title=title),
        write_animation(outdir / f"{panel_id}.gif", data, fps=fps, dpi=min(dpi, 80), title=panel_id),
    ]
    if ffmpeg_available() if mp4 is None else mp4:
        paths.append(
            write_animation(
                outdir / f"{panel_id}.mp4", data, fps=fps, dpi=min(dpi, 100), title=panel_id, writer="ffmpeg"
            )
        )
    return paths


# ---------------------------------------------------------------------------------------------
# the movie panel in the config's figure


N_AXES = 3


def draw_panel(
    fig, specs: Sequence, panel, data: dict[str, Any], outdir: Path, *, dpi: int = 120, title: str = ""
) -> list[Path]:
    """The movie panel in the figure (X(t), snapshot profiles, final 3D view); writes the movie files."""
    a1, a2 = fig.add_subplot(specs[0]), fig.add_subplot(specs[1])
    a3 = fig.add_subplot(specs[2], projection="3d")
    if "states" not in data or len(data["states"]) == 0:
        for a in (a1, a2):
            a.set_title(f"{panel.id}: no data", fontsize=9)
        a3.set_axis_off()
        return []
    states, model = np.asarray(data["states"]), data["model"]
    tr = np.asarray(data["trace"], float)
    times = np.asarray(data["times"], float)
    held = np.asarray(data["held"], bool)
    fX = np.array([model.neck_radius(s) for s in states])  # the model's X (the bilayer's is its inner site)
    if held.any():
        a1.plot([times[held].min(), times[held].max()], [0.0, 0.0], **HELD, label="held (contact)", zorder=1)
    a1.plot(tr[:, 0], tr[:, 1], **TRACE, label="$X(t)$ (CVODE steps)", zorder=2)
    a1.plot(times, fX, **FRAME, label="frames", zorder=3)
    top = float(max(fX.max(), tr[:, 1].max() if tr.size else 0.0))
    for e in data.get("events", []):
        a1.axvline(e["t"], **EVENT)
        a1.annotate(
            e["kind"],
            (e["t"], 0.5 * top),
            fontsize=7,
            rotation=90,
            ha="right",
            va="center",
            xytext=(-2, 0),
            textcoords="offset points",
            color="0.35",
        )
    a1.set_xlabel("$t$")
    a1.set_ylabel("$X$")
    a1.set_title(f"{panel.id}: neck radius, {_what(data)}", fontsize=9)
    idx = snapshot_indices(states.shape[0], getattr(panel, "snapshots", 6))
    lim = extent(states)
    for j, k in enumerate(idx):
        col = sequence(j, len(idx))
        profile_2d(a2, states[k], model, limits=lim, color=col, lw=1.0, setup=j == 0)
        a1.plot([times[k]], [fX[k]], **SNAPSHOT, color=col, label="snapshots" if j == 0 else "_", zorder=4)
    draw.legend(a1)
    a2.set_title(f"{panel.id}: snapshots (circled in X(t))", fontsize=9)
    membrane_3d(a3, model.chains(states[-1])[0], limits=lim, color=sequence(len(idx) - 1, len(idx)))
    a3.set_title(f"{panel.id}: final state, 3D", fontsize=9)
    return write_movie(
        outdir,
        panel.id,
        data,
        fps=getattr(panel, "fps", 12),
        snapshots=getattr(panel, "snapshots", 6),
        dpi=dpi,
        title=title,
    )
