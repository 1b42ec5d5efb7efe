"""Figures: all panels of a config in one figure, laid out and drawn through ``kinds.KINDS``.

The layout rule: the panels' axes fill rows of at most three, ``ceil(n / 3)`` rows for ``n``
axes, the rows as even as possible (the fuller rows first) and each row's axes sharing
the figure's full width, so no grid slot is ever left empty.  ``draw.finish`` then fits
titles, thins out overlapping tick labels and moves legends off the data.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.image  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

from ..experiments.base import ExperimentResult  # noqa: E402
from .draw import View, finish  # noqa: E402
from .kinds import KINDS  # noqa: E402
from .schema import Config  # noqa: E402

MAX_COLUMNS = 3


def row_counts(n: int, max_columns: int = MAX_COLUMNS) -> list[int]:
    """How many axes each row holds: ``ceil(n / max_columns)`` rows, as even as possible, fuller first."""
    if n <= 0:
        return []
    rows = math.ceil(n / max_columns)
    base, extra = divmod(n, rows)
    return [base + 1] * extra + [base] * (rows - extra)


def grid_slots(fig, n: int, max_columns: int = MAX_COLUMNS) -> list:
    """``n`` grid slots filling the figure row by row (``row_counts``), each row's slots of equal width."""
    counts = row_counts(n, max_columns)
    if not counts:
        return []
    width = math.lcm(*counts)
    gs = fig.add_gridspec(len(counts), width)
    return [gs[row, j * width // c : (j + 1) * width // c] for row, c in enumerate(counts) for j in range(c)]


def figure(config: Config, result: ExperimentResult, outdir: Path):
    """The config's figure, drawn and finished (``draw.finish``), and the extra files its panels wrote."""
    fig, extra, _ = _figure(config, result, outdir)
    return fig, extra


def _figure(config: Config, result: ExperimentResult, outdir: Path, raster: bool = False):
    """``figure``, and whether the Agg canvas holds the finished image (``raster``: see ``draw.finish``)."""
    outdir = Path(outdir)
    counts = [KINDS[p.kind].n_axes(p) for p in config.panels]
    n = sum(counts)
    rows = row_counts(n)
    fig = plt.figure(figsize=(4.2 * max(rows, default=1), 3.6 * max(len(rows), 1)), dpi=config.output.dpi)
    slots = iter(grid_slots(fig, n))
    extra: list[Path] = []
    for panel, k in zip(config.panels, counts, strict=True):
        data = dict(result.plot_data.get(panel.id, {}))
        tables = data.pop("tables", {})
        res = result.results.get(panel.key, {}) if panel.key else result.results
        view = View(panel, config.panel_model(panel), tables, data, res, f" [{panel.key}]" if panel.key else "")
        specs = [next(slots) for _ in range(k)]
        extra += KINDS[panel.kind].draw(fig, specs, view, outdir, config)
    title = config.title or config.name
    if result.partial:
        title += f"  (PARTIAL: {result.reason})"
    fig.suptitle(title, fontsize=10)
    finished = finish(fig, raster=raster)
    return fig, extra, finished


def _plain_savefig() -> bool:
    """Whether ``savefig`` writes the canvas as drawn (no rc setting of savefig's changes colours or box)."""
    rc = matplotlib.rcParams
    return (
        rc["savefig.bbox"] is None
        and not rc["savefig.transparent"]
        and all(str(rc[f"savefig.{k}"]) == "auto" for k in ("facecolor", "edgecolor"))
    )


def render(config: Config, result: ExperimentResult, outdir: Path) -> list[Path]:
    """Draw every panel of ``config`` into ``outdir/<name>.png`` (and .pdf if asked).

    When ``draw.finish``'s last round was a real Agg draw that changed nothing, that canvas is
    written as it is (what ``savefig`` does after drawing the figure twice more: the same bytes;
    fig6 0.76 -> 0.59 s CPU for figure and PNG); else ``savefig``.
    """
    outdir = Path(outdir)
    fig, extra, finished = _figure(config, result, outdir, raster=True)
    paths = [outdir / f"{config.name}.png"]
    if finished and fig.dpi == config.output.dpi and _plain_savefig():
        matplotlib.image.imsave(paths[0], fig.canvas.buffer_rgba(), format="png", origin="upper", dpi=fig.dpi)
    else:
        fig.savefig(paths[0], dpi=config.output.dpi)
    if config.output.pdf:
        paths.append(outdir / f"{config.name}.pdf")
        fig.savefig(paths[-1])
    plt.close(fig)
    return paths + extra
