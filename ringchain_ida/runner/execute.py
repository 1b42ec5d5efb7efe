"""Run a validated ``Config``: each panel's study, merged into one ``ExperimentResult``."""

from __future__ import annotations

import time
from concurrent.futures import Executor

from ..experiments import dynamics, studies
from ..experiments.base import ExperimentAborted, ExperimentResult, no_progress
from ..experiments.sweep import LegAborted, leg_table
from ..model.params import RingChain
from ..solvers.errors import SolverError
from ..solvers.steady import SteadySolver
from .schema import (
    Config,
    ContinuationPanel,
    CriticalPanel,
    FixedXPanel,
    MoviePanel,
    ProfilesPanel,
    RadiusPanel,
    SweepPanel,
)


def panel_model(config: Config, panel) -> RingChain:
    """The panel's model: the config's ``model`` with the panel's overrides."""
    return RingChain(**{**config.model.model_dump(), **panel.model})


def run_panel(
    config: Config, panel, solver: SteadySolver, progress=no_progress, executor: Executor | None = None
) -> ExperimentResult:
    """One panel's study (dispatch on its kind)."""
    m = panel_model(config, panel)
    sym = config.solver.symmetry
    if isinstance(panel, RadiusPanel):
        return studies.radius_vs_P(m, panel.P, solver, sym)
    if isinstance(panel, ProfilesPanel):
        return studies.profiles(m, panel.parameter, panel.values, solver, sym)
    if isinstance(panel, SweepPanel):
        return studies.sweep_study(
            m,
            panel.parameter,
            panel.start,
            panel.stop,
            panel.step,
            panel.back_to,
            solver,
            sym,
            with_stability=panel.stability,
            progress=progress,
        )
    if isinstance(panel, FixedXPanel):
        return studies.fixed_x_study(
            m,
            panel.parameter,
            panel.curves,
            panel.X_min,
            panel.X_max,
            panel.X_points,
            solver,
            sym,
            fold=panel.fold,
            p_max=panel.p_max,
            release=panel.release,
            progress=progress,
        )
    if isinstance(panel, CriticalPanel):
        return studies.critical_study(
            m,
            panel.parameter,
            panel.values,
            panel.driven,
            solver,
            sym,
            progress=progress,
            X_points=panel.X_points,
            p_max=panel.p_max,
            refine_closing=panel.refine_closing,
            executor=executor,
        )
    if isinstance(panel, MoviePanel):
        return dynamics.movie_study(
            m,
            panel.parameter,
            panel.from_value,
            panel.to_value,
            solver,
            sym,
            frames=panel.frames,
            spacing=panel.spacing,
            t_max=panel.t_max,
            ramp_step=panel.ramp_step,
        )
    if isinstance(panel, ContinuationPanel):
        return studies.continuation_study(
            m,
            panel.parameter,
            solver,
            sym,
            p_max=panel.p_max,
            ds_max=panel.ds_max,
            full_space=panel.full_space,
            compare_at=panel.compare_at,
        )
    raise TypeError(f"unknown panel kind {panel!r}")  # pragma: no cover - the schema forbids it


def run_config(config: Config, progress=no_progress, executor: Executor | None = None) -> ExperimentResult:
    """All panels in order; a failure or Ctrl-C raises ``ExperimentAborted`` with what was done.

    ``executor`` (any ``concurrent.futures.Executor``) parallelises the independent runs of a
    parameter study (``critical_vs`` panels); results equal the serial run's.
    """
    s = config.solver
    solver = SteadySolver(relax_tol=s.relax_tol, tol=s.tol, rtol=s.rtol, linsolver=s.linsolver, verify=s.verify)
    total = ExperimentResult()
    for panel in config.panels:
        t0 = time.perf_counter()
        try:
            res = run_panel(config, panel, solver, progress, executor)
        except ExperimentAborted as exc:
            _tag(exc.result, panel.id)
            total.merge(exc.result, panel.key)
            raise ExperimentAborted(f"panel {panel.id}: {exc.reason}", total) from exc
        except LegAborted as exc:  # a leg inside a panel (profiles' and movies' ramps): keep its points
            pts = exc.leg.points
            direction = "down" if len(pts) > 1 and pts[-1].value < pts[0].value else "up"
            res = ExperimentResult(tables=[leg_table("aborted_leg", exc.leg, direction)])
            _tag(res, panel.id)
            total.merge(res, panel.key)
            raise ExperimentAborted(f"panel {panel.id}: {exc.reason}", total) from exc
        except (SolverError, KeyboardInterrupt) as exc:
            reason = "interrupted (Ctrl-C)" if isinstance(exc, KeyboardInterrupt) else str(exc)
            raise ExperimentAborted(f"panel {panel.id}: {reason}", total) from exc
        _tag(res, panel.id)
        res.stats[f"wall_{panel.id}"] = time.perf_counter() - t0
        total.merge(res, panel.key)
    return total


def _tag(res: ExperimentResult, panel_id: str) -> None:
    """Prefix table names and plot data with the panel id."""
    for t in res.tables:
        t.name = f"{panel_id}_{t.name}"
    res.plot_data = {panel_id: res.plot_data}
