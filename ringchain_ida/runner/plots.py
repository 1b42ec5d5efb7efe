"""Figures: all panels of a config in one figure, laid out and drawn through ``kinds.KINDS``."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ..experiments.base import ExperimentResult  # noqa: E402
from .draw import View  # noqa: E402
from .kinds import KINDS  # noqa: E402
from .schema import Config  # noqa: E402


def render(config: Config, result: ExperimentResult, outdir: Path) -> list[Path]:
    """Draw every panel of ``config`` into ``outdir/<name>.png`` (and .pdf if asked)."""
    outdir = Path(outdir)
    counts = [KINDS[p.kind].n_axes(p) for p in config.panels]
    n = sum(counts)
    ncols = min(3, n)
    nrows = math.ceil(n / ncols)
    fig = plt.figure(figsize=(4.2 * ncols, 3.6 * nrows))
    gs = fig.add_gridspec(nrows, ncols)
    slots = iter(range(n))
    extra: list[Path] = []
    for panel, k in zip(config.panels, counts, strict=True):
        data = dict(result.plot_data.get(panel.id, {}))
        tables = data.pop("tables", {})
        res = result.results.get(panel.key, {}) if panel.key else result.results
        view = View(panel, config.panel_model(panel), tables, data, res, f" [{panel.key}]" if panel.key else "")
        specs = [gs[j // ncols, j % ncols] for j in (next(slots) for _ in range(k))]
        extra += KINDS[panel.kind].draw(fig, specs, view, outdir, config)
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
    return paths + extra
