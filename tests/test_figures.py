"""Figures as a reader sees them: every panel kind rendered from tiny real runs (N = 64, 128), checked for
overlapping tick labels (2D and 3D axes), legends over plotted points, empty grid slots and one marker
language.  The detectors are checked first on figures made to fail them.
"""

from __future__ import annotations

import re
from itertools import combinations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402

from ringchain_ida.runner import draw, movie, plots  # noqa: E402
from ringchain_ida.runner.config import validate  # noqa: E402
from ringchain_ida.runner.execute import run_config  # noqa: E402

PLANAR = {
    "name": "tiny_planar",
    "model": {"N": 64, "K": 64, "P": 0.01},
    "panels": [
        {"id": "radius", "kind": "radius_vs_P", "P": [0.005, 0.01, 0.02]},
        {"id": "profiles", "kind": "profiles", "parameter": "F", "values": [0.0, 0.06, 0.11]},
        {
            "id": "sweep",
            "kind": "sweep",
            "parameter": "F",
            "start": 0.08,
            "stop": 0.13,
            "step": 0.005,
            "back_to": 0.09,
            "stability": True,
        },
        {"id": "vx", "kind": "fixed_x", "parameter": "F", "curves": [0.1, 0.112], "X_points": 12},
        {"id": "branch", "kind": "fixed_x", "key": "branch", "parameter": "F", "X_points": 12},
        {
            "id": "critical",
            "kind": "critical_vs",
            "parameter": "P",
            "driven": "F",
            "values": [0.008, 0.01, 0.012],
            "X_points": 8,
        },
        {
            "id": "crit_N",
            "kind": "critical_vs",
            "key": "crit_N",
            "parameter": "N",
            "driven": "F",
            "values": [40, 72, 136, 264],
            "X_points": 8,
        },
        {
            "id": "cusp",
            "kind": "critical_vs",
            "key": "cusp",
            "parameter": "K_prime",
            "driven": "F",
            "values": [0, 64, 128, 256],
            "X_points": 8,
        },
        {"id": "cont", "kind": "continuation", "key": "cont", "parameter": "F"},
        {
            "id": "split",
            "kind": "movie",
            "parameter": "F",
            "from_value": 0.11,
            "to_value": 0.118,
            "frames": 6,
            "ramp_step": 0.01,
            "snapshots": 3,
        },
    ],
}
TWIST = {
    "name": "tiny_twist",
    "model": {"N": 128, "K": 64, "P": 0.01, "K_prime": 64, "twist": True},
    "panels": [
        {"id": "profiles", "kind": "profiles", "parameter": "phi0", "values": [0.0, 1.0, 1.8]},
        {"id": "sweep", "kind": "sweep", "parameter": "phi0", "start": 1.0, "stop": 2.4, "step": 0.05, "back_to": 1.2},
        {"id": "branch", "kind": "fixed_x", "parameter": "phi0", "X_points": 10},
    ],
}
SLENDER = {
    "name": "tiny_cylinder",
    "model": {"N": 128, "K": 64, "P": 0.01, "K_prime": 1280, "twist": True},
    "panels": [{"id": "profiles", "kind": "profiles", "parameter": "phi0", "values": [0.0, 2.0]}],
}


# ---------------------------------------------------------------------------------------------
# the detectors (independent of draw.py's own checks)


def _axis_on(ax) -> bool:
    return getattr(ax, "_axis3don", ax.axison)


def _axes_axes(ax) -> list:
    return [ax.xaxis, ax.yaxis] + ([ax.zaxis] if hasattr(ax, "zaxis") else [])


def _visible_tick_labels(axis) -> list:
    lo, hi = sorted(axis.get_view_interval())
    eps = 1e-9 * (hi - lo)
    out = []
    for tick in axis.get_major_ticks() + axis.get_minor_ticks():
        if lo - eps <= tick.get_loc() <= hi + eps:
            out += [t for t in (tick.label1, tick.label2) if t.get_visible() and t.get_text().strip()]
    return out


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def tick_label_overlaps(fig) -> list[str]:
    """Pairs of visible tick labels of one axes (same axis or two of its axes, 2D and 3D) that overlap,
    and axis labels on top of tick labels."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    bad = []
    for ax in fig.axes:
        if not _axis_on(ax):
            continue
        labels = [(axis.axis_name, t) for axis in _axes_axes(ax) for t in _visible_tick_labels(axis)]
        boxes = [t.get_window_extent(r) for _, t in labels]
        for (i, (na, ta)), (j, (nb, tb)) in combinations(enumerate(labels), 2):
            if _overlap(boxes[i], boxes[j]):
                bad.append(f"{ax.get_title()!r}: {na} {ta.get_text()!r} overlaps {nb} {tb.get_text()!r}")
        for axis in _axes_axes(ax):  # the axis labels ("X", "y") must not sit on tick labels either
            lab = axis.label
            if lab.get_visible() and lab.get_text():
                lb = lab.get_window_extent(r)
                bad += [
                    f"{ax.get_title()!r}: label {lab.get_text()!r} overlaps {n} {t.get_text()!r}"
                    for (n, t), b in zip(labels, boxes, strict=True)
                    if _overlap(lb, b)
                ]
    return bad


def _line_points(ax) -> np.ndarray:
    """Display coordinates of the plotted Line2D points (data coordinates) that lie inside their axes."""
    pts = [np.empty((0, 2))]
    for line in ax.get_lines():
        if line.get_visible() and line.get_transform() is ax.transData:
            xy = ax.transData.transform(np.asarray(line.get_xydata(), float))
            pts.append(xy[np.isfinite(xy).all(axis=1)])
    p = np.vstack(pts)
    b = ax.bbox
    return p[(p[:, 0] >= b.x0) & (p[:, 0] <= b.x1) & (p[:, 1] >= b.y0) & (p[:, 1] <= b.y1)]


def legends_over_data(fig) -> list[str]:
    """Legends whose box contains plotted points of any axes of the figure."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    points = {ax: _line_points(ax) for ax in fig.axes}
    bad = []
    for ax in fig.axes:
        leg = ax.get_legend()
        if leg is None:
            continue
        b = leg.get_window_extent(r)
        for other, p in points.items():
            n = int(np.count_nonzero((p[:, 0] > b.x0) & (p[:, 0] < b.x1) & (p[:, 1] > b.y0) & (p[:, 1] < b.y1)))
            if n:
                bad.append(f"the legend of {ax.get_title()!r} covers {n} points of {other.get_title()!r}")
    return bad


def empty_slots(fig) -> list[str]:
    """Grid cells of the figure's gridspec that no axes occupies."""
    specs = [ax.get_subplotspec() for ax in fig.axes if ax.get_subplotspec() is not None]
    if not specs:
        return []
    gs = specs[0].get_gridspec()
    taken = np.zeros((gs.nrows, gs.ncols), bool)
    for s in specs:
        taken[s.rowspan, s.colspan] = True
    return [f"row {i}, column {j}" for i, j in zip(*np.nonzero(~taken), strict=True)]


def legend_entries(fig) -> dict[tuple, set[str]]:
    """(marker, colour, line style) of every legend handle -> the labels (numbers stripped) it carries."""
    out: dict[tuple, set[str]] = {}
    for ax in fig.axes:
        leg = ax.get_legend()
        if leg is None:
            continue
        for h, t in zip(leg.legend_handles, leg.texts, strict=True):
            if not hasattr(h, "get_marker"):
                continue
            text = t.get_text()
            if "=" in text and not text.startswith("held"):
                continue  # a curve at a parameter value (coloured by draw.sequence)
            key = (str(h.get_marker()), to_rgba(h.get_color()), h.get_linestyle())
            if key == THEORY:
                continue  # dashed black: a closed form, whichever
            text = re.sub(r"\s*\(.*?\)", "", text)  # "held (contact)" -> "held"
            out.setdefault(key, set()).add(re.sub(r"[-+]?\d[\d.e+-]*", "#", text).split(",")[0].strip())
    return out


THEORY = ("none", to_rgba(draw.THEORY["color"]), draw.THEORY["ls"])


def assert_readable(fig) -> None:
    problems = tick_label_overlaps(fig) + legends_over_data(fig) + empty_slots(fig)
    assert not problems, "\n".join(problems)


# ---------------------------------------------------------------------------------------------
# the detectors can fail


def test_detectors_flag_overlapping_tick_labels_2d_and_3d() -> None:
    fig = plt.figure(figsize=(3, 3), dpi=100)
    ax = fig.add_subplot(1, 2, 1)
    ax.plot([0.0, 1.0], [0.0, 1.0])
    ax.set_xticks(np.linspace(0.0, 1.0, 21))
    a3 = fig.add_subplot(1, 2, 2, projection="3d")
    a3.plot([0, 1], [0, 1], [0, 1])
    for axis in (a3.xaxis, a3.yaxis, a3.zaxis):
        axis.set_ticks(np.linspace(0.0, 1.0, 41))
    found = tick_label_overlaps(fig)
    assert any(s.startswith("''") and " x " in s for s in found)
    assert sum(1 for s in found if "z '" in s) > 0  # the 3D axes are checked too
    draw.finish(fig)  # and draw.finish repairs both
    assert tick_label_overlaps(fig) == []
    plt.close(fig)


def test_detectors_flag_a_legend_over_data_and_empty_slots() -> None:
    fig = plt.figure(figsize=(4, 3), dpi=100)
    gs = fig.add_gridspec(1, 2)
    ax = fig.add_subplot(gs[0, 0])
    X, Y = np.meshgrid(np.linspace(0, 1, 15), np.linspace(0, 1, 15))
    ax.plot(X.ravel(), Y.ravel(), "o", ms=2, label="points everywhere")
    ax.legend(loc="center")
    assert legends_over_data(fig) and empty_slots(fig) == ["row 0, column 1"]
    draw.finish(fig)  # no free corner: headroom above the data, or under the axes
    assert legends_over_data(fig) == []
    plt.close(fig)


def test_marker_language_check_can_fail() -> None:
    fig, ax = plt.subplots()
    ax.plot([0], [0], **draw.STABLE, label="stable")
    ax.plot([1], [1], **draw.STABLE, label="sweep up")
    ax.legend()
    assert any(len(v) > 1 for v in legend_entries(fig).values())
    plt.close(fig)


# ---------------------------------------------------------------------------------------------
# the layout rule


@pytest.mark.parametrize("n", range(1, 14))
def test_rows_are_full_and_even(n: int) -> None:
    rows = plots.row_counts(n)
    assert sum(rows) == n and max(rows) <= plots.MAX_COLUMNS and max(rows) - min(rows) <= 1
    assert rows == sorted(rows, reverse=True)
    fig = plt.figure()
    for spec in plots.grid_slots(fig, n):
        fig.add_subplot(spec)
    assert len(fig.axes) == n and empty_slots(fig) == []
    plt.close(fig)


# ---------------------------------------------------------------------------------------------
# every panel kind, from tiny real runs


@pytest.fixture(scope="module")
def runs():
    out = {}
    for data in (PLANAR, TWIST, SLENDER):
        c = validate(data)
        out[c.name] = (data, run_config(c))
    return out


def _figure(runs, name: str, panels: list[str] | None, tmp_path):
    data, result = runs[name]
    sub = dict(data, panels=[p for p in data["panels"] if panels is None or p["id"] in panels])
    return plots.figure(validate(sub), result, tmp_path)[0]


ALONE = [("tiny_planar", [p["id"]]) for p in PLANAR["panels"]] + [("tiny_twist", [p["id"]]) for p in TWIST["panels"]]


@pytest.mark.parametrize(("name", "panels"), ALONE + [("tiny_cylinder", None)], ids=lambda x: str(x))
def test_each_panel_kind_is_readable(runs, name, panels, tmp_path) -> None:
    fig = _figure(runs, name, panels, tmp_path)
    assert_readable(fig)
    plt.close(fig)


@pytest.fixture(scope="module")
def whole(runs, tmp_path_factory):
    """The full figures: all panels of each tiny config together (15 and 4 axes)."""
    figs = {name: _figure(runs, name, None, tmp_path_factory.mktemp(name)) for name in ("tiny_planar", "tiny_twist")}
    yield figs
    for f in figs.values():
        plt.close(f)


def test_whole_figures_are_readable(whole) -> None:
    for fig in whole.values():
        assert_readable(fig)
    assert len(whole["tiny_planar"].axes) == 15


def test_one_marker_language(whole) -> None:
    """One style means one thing across all panels, and the sweep legs share no style with stability."""
    entries: dict[tuple, set[str]] = {}
    for fig in whole.values():
        for k, v in legend_entries(fig).items():
            entries.setdefault(k, set()).update(v)
    clashes = {k: v for k, v in entries.items() if len(v) > 1}
    assert not clashes, clashes
    labels = {next(iter(v)): k for k, v in entries.items()}
    assert {"stable", "unstable", "sweep up", "sweep down", "held", "fold #", "release #"} <= set(labels)
    legs = {labels["sweep up"][:2], labels["sweep down"][:2]}
    assert not legs & {labels["stable"][:2], labels["unstable"][:2]}


def test_movie_strip_and_animation_are_readable(runs) -> None:
    data = runs["tiny_planar"][1].plot_data["split"]
    fig = movie.strip_figure(data, snapshots=3)
    assert tick_label_overlaps(fig) == []
    plt.close(fig)
    fig, show = movie.animation_figure(data)
    for k in (0, len(data["states"]) - 1):
        show(k)
        assert tick_label_overlaps(fig) == []
    plt.close(fig)


def test_3d_views_have_equal_aspect(runs, tmp_path) -> None:
    """The slender cylinder's 3D view keeps the data's proportions (set_box_aspect from the extents)."""
    fig = _figure(runs, "tiny_cylinder", None, tmp_path)
    a3 = next(ax for ax in fig.axes if hasattr(ax, "zaxis"))
    box = np.asarray(a3.get_box_aspect())
    spans = np.array([np.ptp(a3.get_xlim()), np.ptp(a3.get_ylim()), np.ptp(a3.get_zlim())])
    np.testing.assert_allclose(box / box[2], spans / spans[2], rtol=1e-6)
    assert spans[2] > 2 * spans[0]  # it is slender
    plt.close(fig)


@pytest.mark.parametrize("name", ["tiny_planar", "tiny_twist"])
def test_render_writes_what_savefig_writes(runs, name, tmp_path, monkeypatch) -> None:
    """``plots.render`` writes the canvas of ``draw.finish``'s last (real) draw instead of drawing the figure
    again in ``savefig``: byte for byte the PNG ``savefig`` writes; with savefig rc settings it uses savefig."""
    data, result = runs[name]
    config = validate(data)
    saves: list[str] = []
    real_savefig = matplotlib.figure.Figure.savefig

    def savefig(self, fname, *a, **k):
        if str(fname).endswith(f"{config.name}.png") or str(fname).endswith("reference.png"):
            saves.append(str(fname))  # (panels' own extra files are saved by savefig, as before)
        return real_savefig(self, fname, *a, **k)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", savefig)
    fig, _ = plots.figure(config, result, tmp_path)  # finish without raster, then savefig: the reference
    fig.savefig(tmp_path / "reference.png", dpi=config.output.dpi)
    plt.close(fig)
    (tmp_path / "fast").mkdir()
    png = plots.render(config, result, tmp_path / "fast")[0]
    assert saves == [str(tmp_path / "reference.png")]  # render wrote its PNG without savefig
    assert png.read_bytes() == (tmp_path / "reference.png").read_bytes()
    monkeypatch.setitem(matplotlib.rcParams, "savefig.facecolor", "yellow")
    (tmp_path / "rc").mkdir()
    plots.render(config, result, tmp_path / "rc")
    assert saves[-1] == str(tmp_path / "rc" / f"{config.name}.png")  # savefig, which honours the rc setting
