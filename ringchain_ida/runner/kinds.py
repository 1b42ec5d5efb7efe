"""The one registry of panel kinds: schema class, study, number of axes, drawing.

``execute`` runs a panel with ``KINDS[panel.kind].run`` and ``plots`` lays out and draws
it with ``n_axes`` and ``draw``.  A new panel kind is a schema class (``schema``), a study
(``experiments``) and one ``PanelKind`` entry here.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..experiments import studies
from ..experiments.base import ExperimentResult
from ..experiments.sweep import Perturbation
from ..model.base import Model
from ..solvers.steady import SteadySolver
from . import schema

if TYPE_CHECKING:
    from .draw import View


def _study(name: str):
    """``experiments.<name>``, imported when a panel of its kind runs (a fig6 run never loads the
    bifurcation, dynamics, full-space and spectrum studies: ~50 ms of imports)."""
    return importlib.import_module(f"..experiments.{name}", __package__)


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


def _simple(name: str, projections: tuple[str | None, ...] = ()) -> Callable[..., list[Path]]:
    """The drawing of a one-function kind: ``draw.<name>(axes, view)`` (``draw``, and so matplotlib, is
    imported when a figure is drawn, not when a panel is run: computing panels never loads it)."""

    def drawer(fig, specs, view: View, outdir: Path, config) -> list[Path]:
        from . import draw

        getattr(draw, name)(_axes(fig, specs, projections), view)
        return []

    return drawer


def _draw_movie(fig, specs, view: View, outdir: Path, config) -> list[Path]:
    from .movie import draw_panel

    return draw_panel(
        fig, list(specs), view.panel, view.data, outdir, dpi=config.output.dpi, title=config.title or config.name
    )


def _movie_axes(panel) -> int:
    from .movie import N_AXES

    return N_AXES


def _unit(panel, ctx: RunContext, parameter: str) -> float:
    """The absolute value of one unit of ``parameter`` in the panel's ``units`` (``schema.UNITS_DOC``)."""
    if panel.units == "absolute" or parameter == "N":
        return 1.0
    if panel.units == "fold":
        return studies.fold_unit(ctx.model, parameter, ctx.solver, ctx.symmetry)
    return ctx.model.parameter_scale(parameter)


def absolute(panel, ctx: RunContext) -> dict[str, Any]:
    """The panel's parameter-valued fields (``SCALED``) in the model's units, and ``scale`` (the key unit).

    ``scale`` is the unit of the panel's first such field: results keyed by a value use value / scale.
    """
    units: dict[str, float] = {}
    out: dict[str, Any] = {}
    for field in panel.SCALED:
        parameter = panel.scaled_parameter(field)
        if parameter not in units:
            units[parameter] = _unit(panel, ctx, parameter)
        u, v = units[parameter], getattr(panel, field)
        out[field] = None if v is None else [x * u for x in v] if isinstance(v, list) else v * u
    out["scale"] = units[panel.scaled_parameter(next(iter(panel.SCALED)))]
    return out


def _radius(p, c: RunContext) -> ExperimentResult:
    a = absolute(p, c)
    return studies.radius_vs_P(c.model, a["P"], c.solver, c.symmetry, scale=a["scale"])


def _profiles(p, c: RunContext) -> ExperimentResult:
    a = absolute(p, c)
    return studies.profiles(c.model, p.parameter, a["values"], c.solver, c.symmetry, step=a["step"], scale=a["scale"])


def _sweep(p, c: RunContext) -> ExperimentResult:
    a = absolute(p, c)
    return studies.sweep_study(
        c.model,
        p.parameter,
        a["start"],
        a["stop"],
        a["step"],
        a["back_to"],
        *_sweep_unknowns(p, c),
        with_stability=p.stability,
        progress=c.progress,
        scale=a["scale"],
        perturb=None if p.seed is None else Perturbation(p.seed, p.amplitude),
    )


def _fixed_x(p, c: RunContext) -> ExperimentResult:
    a = absolute(p, c)
    return studies.fixed_x_study(
        c.model,
        p.parameter,
        a["curves"],
        p.X_min,
        p.X_max,
        p.X_points,
        c.solver,
        c.symmetry,
        fold=p.fold,
        p_max=a["p_max"],
        release=p.release,
        progress=c.progress,
        X_unit="absolute" if p.units == "absolute" else "X0",
        scale=a["scale"],
    )


def _critical(p, c: RunContext) -> ExperimentResult:
    a = absolute(p, c)
    # p_max in the unit of each row's own model (its force scale for F): the rows differ in P, K' or N
    return studies.critical_study(
        c.model,
        p.parameter,
        a["values"],
        p.driven,
        c.solver,
        c.symmetry,
        progress=c.progress,
        X_points=p.X_points,
        p_max=p.p_max,
        p_max_natural=p.units != "absolute",
        refine_closing=p.refine_closing,
        executor=c.executor,
    )


def _movie(p, c: RunContext) -> ExperimentResult:
    a = absolute(p, c)
    return _study("dynamics").movie_study(
        c.model,
        p.parameter,
        a["from_value"],
        a["to_value"],
        c.solver,
        c.symmetry,
        frames=p.frames,
        spacing=p.spacing,
        t_max=p.t_max,
        ramp_step=a["ramp_step"],
        trajectory_symmetry=p.symmetry,
        perturbation=p.perturbation,
        amplitude=p.amplitude,
        seed=p.seed,
        mode_sector=p.mode_sector,
    )


def _continuation(p, c: RunContext) -> ExperimentResult:
    a = absolute(p, c)
    return studies.continuation_study(
        c.model,
        p.parameter,
        c.solver,
        c.symmetry,
        p_max=a["p_max"],
        ds_max=p.ds_max,
        full_space=p.full_space,
        compare_at=a["compare_at"],
        scale=a["scale"],
    )


def _sweep_unknowns(panel, ctx: RunContext) -> tuple[SteadySolver, str]:
    """The solver and unknowns of a sweep panel (its own ``symmetry`` if set)."""
    if panel.symmetry is None or panel.symmetry == ctx.symmetry:
        return ctx.solver, ctx.symmetry
    return SteadySolver(ctx.solver.options.with_(symmetry=panel.symmetry)), panel.symmetry


def _draw_full_space(fig, specs, view: View, outdir: Path, config) -> list[Path]:
    from .draw_full import draw_full_space

    draw_full_space(_axes(fig, specs, (None, None, None, "3d")), view)
    return []


KINDS: dict[str, PanelKind] = {
    "radius_vs_P": PanelKind(schema.RadiusPanel, _radius, lambda p: 2, _simple("draw_radius")),
    "profiles": PanelKind(schema.ProfilesPanel, _profiles, lambda p: 2, _simple("draw_profiles", (None, "3d"))),
    "sweep": PanelKind(schema.SweepPanel, _sweep, lambda p: 1, _simple("draw_sweep")),
    "fixed_x": PanelKind(schema.FixedXPanel, _fixed_x, lambda p: 2 if p.curves else 1, _simple("draw_fixed_x")),
    "critical_vs": PanelKind(schema.CriticalPanel, _critical, lambda p: 1, _simple("draw_critical")),
    "movie": PanelKind(schema.MoviePanel, _movie, _movie_axes, _draw_movie),
    "continuation": PanelKind(schema.ContinuationPanel, _continuation, lambda p: 1, _simple("draw_continuation")),
    "full_space": PanelKind(
        schema.FullSpacePanel,
        lambda p, c: _study("full_space").full_space_study(
            c.model,
            p.parameter,
            p.start,
            p.stop,
            p.step,
            p.back_to,
            c.solver,
            c.symmetry,
            seed=p.seed,
            amplitude=p.amplitude,
            rates_at=p.rates_at,
            with_stability=p.stability,
            progress=c.progress,
        ),
        lambda p: 4,
        _draw_full_space,
    ),
    "branch_point": PanelKind(
        schema.BranchPointPanel,
        lambda p, c: _study("bifurcations").branch_point_study(
            c.model,
            p.parameter,
            c.solver,
            c.symmetry,
            p_max=p.p_max,
            ds_max=p.ds_max,
            full_space=p.full_space,
            sectors=p.sectors,
            switch_branches=p.switch,
            switch_sectors=p.switch_sectors,
            switch_steps=p.switch_steps,
            switch_ds_max=p.switch_ds_max,
            stop_at_return=p.stop_at_return,
            confirm_tol=p.confirm_tol,
        ),
        lambda p: 2,
        _simple("draw_branch_point"),
    ),
    "fold_curve": PanelKind(
        schema.FoldCurvePanel,
        lambda p, c: _study("bifurcations").fold_curve_study(
            c.model,
            p.parameter,
            p.second,
            p.range,
            c.solver,
            c.symmetry,
            p_max=p.p_max,
            grid=p.grid,
            ds=p.ds,
            ds_max=p.ds_max,
            max_steps=p.max_steps,
            X_points=p.X_points,
            branch_point=p.branch_point,
            branch_point_check=p.branch_point_check,
            progress=c.progress,
        ),
        lambda p: 1,
        _simple("draw_fold_curve"),
    ),
    "mode_spectrum": PanelKind(
        schema.ModeSpectrumPanel,
        lambda p, c: _study("spectra").mode_spectrum(c.model, p.q_min, p.q_max, p.fit_q_min, p.fit_q_max),
        lambda p: 2,
        _simple("draw_mode_spectrum"),
    ),
}
