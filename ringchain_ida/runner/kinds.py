"""The one registry of panel kinds: schema class, study, number of axes, drawing.

``execute`` runs a panel with ``KINDS[panel.kind].run`` and ``plots`` lays out and draws
it with ``n_axes`` and ``draw``.  A new panel kind is a schema class (``schema``), a study
(``experiments``) and one ``PanelKind`` entry here.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..experiments import dynamics, spectra, studies
from ..experiments.base import ExperimentResult
from ..model.base import Model
from ..solvers.steady import SteadySolver
from . import draw, schema


@dataclass
class RunContext:
    """What a study gets: the panel's model, the solver, the unknowns, progress, an executor."""

    model: Model
    solver: SteadySolver
    symmetry: str
    progress: Any
    executor: Executor | None = None


@dataclass(frozen=True)
class PanelKind:
    """One panel kind: its ``schema`` class, ``run(panel, ctx)``, ``n_axes(panel)`` and ``draw``.

    ``draw(fig, specs, view, outdir, config)`` adds its axes to the figure at the grid slots
    ``specs`` and returns any extra files it wrote (movies).
    """

    schema: type
    run: Callable[[Any, RunContext], ExperimentResult]
    n_axes: Callable[[Any], int]
    draw: Callable[..., list[Path]]


def _axes(fig, specs, projections: tuple[str | None, ...] = ()) -> list:
    out = []
    for k, spec in enumerate(specs):
        proj = projections[k] if k < len(projections) else None
        out.append(fig.add_subplot(spec, projection=proj) if proj else fig.add_subplot(spec))
    return out


def _simple(fn: Callable, projections: tuple[str | None, ...] = ()) -> Callable[..., list[Path]]:
    def drawer(fig, specs, view: draw.View, outdir: Path, config) -> list[Path]:
        fn(_axes(fig, specs, projections), view)
        return []

    return drawer


def _draw_movie(fig, specs, view: draw.View, outdir: Path, config) -> list[Path]:
    from .movie import draw_panel

    return draw_panel(fig, list(specs), view.panel, view.data, outdir, dpi=config.output.dpi,
                      title=config.title or config.name)


def _movie_axes(panel) -> int:
    from .movie import N_AXES

    return N_AXES


KINDS: dict[str, PanelKind] = {
    "radius_vs_P": PanelKind(
        schema.RadiusPanel,
        lambda p, c: studies.radius_vs_P(c.model, p.P, c.solver, c.symmetry),
        lambda p: 2, _simple(draw.draw_radius)),
    "profiles": PanelKind(
        schema.ProfilesPanel,
        lambda p, c: studies.profiles(c.model, p.parameter, p.values, c.solver, c.symmetry),
        lambda p: 2, _simple(draw.draw_profiles, (None, "3d"))),
    "sweep": PanelKind(
        schema.SweepPanel,
        lambda p, c: studies.sweep_study(c.model, p.parameter, p.start, p.stop, p.step, p.back_to, c.solver,
                                         c.symmetry, with_stability=p.stability, progress=c.progress),
        lambda p: 1, _simple(draw.draw_sweep)),
    "fixed_x": PanelKind(
        schema.FixedXPanel,
        lambda p, c: studies.fixed_x_study(c.model, p.parameter, p.curves, p.X_min, p.X_max, p.X_points, c.solver,
                                           c.symmetry, fold=p.fold, p_max=p.p_max, release=p.release,
                                           progress=c.progress),
        lambda p: 2 if p.curves else 1, _simple(draw.draw_fixed_x)),
    "critical_vs": PanelKind(
        schema.CriticalPanel,
        lambda p, c: studies.critical_study(c.model, p.parameter, p.values, p.driven, c.solver, c.symmetry,
                                            progress=c.progress, X_points=p.X_points, p_max=p.p_max,
                                            refine_closing=p.refine_closing, executor=c.executor),
        lambda p: 1, _simple(draw.draw_critical)),
    "movie": PanelKind(
        schema.MoviePanel,
        lambda p, c: dynamics.movie_study(c.model, p.parameter, p.from_value, p.to_value, c.solver, c.symmetry,
                                          frames=p.frames, spacing=p.spacing, t_max=p.t_max,
                                          ramp_step=p.ramp_step),
        _movie_axes, _draw_movie),
    "continuation": PanelKind(
        schema.ContinuationPanel,
        lambda p, c: studies.continuation_study(c.model, p.parameter, c.solver, c.symmetry, p_max=p.p_max,
                                                ds_max=p.ds_max, full_space=p.full_space, compare_at=p.compare_at),
        lambda p: 1, _simple(draw.draw_continuation)),
    "mode_spectrum": PanelKind(
        schema.ModeSpectrumPanel,
        lambda p, c: spectra.mode_spectrum(c.model, p.q_min, p.q_max, p.fit_q_min, p.fit_q_max),
        lambda p: 2, _simple(draw.draw_mode_spectrum)),
}
