"""Run a validated ``Config``: each panel's study (``kinds.KINDS``), merged into one ``ExperimentResult``."""

from __future__ import annotations

import time
from concurrent.futures import Executor

from ..experiments.base import ExperimentAborted, ExperimentResult, no_progress
from ..experiments.sweep import LegAborted, leg_table
from ..model.base import Model
from ..solvers.errors import SolverError
from ..solvers.options import SolverOptions
from ..solvers.steady import SteadySolver
from .kinds import KINDS, RunContext
from .schema import Config


def panel_model(config: Config, panel) -> Model:
    """The panel's model: the config's ``model`` with the panel's overrides."""
    return config.panel_model(panel)


def solver_options(config: Config) -> SolverOptions:
    """The one ``SolverOptions`` of a config (its ``solver`` section), passed whole to every stage."""
    return SolverOptions(**config.solver.model_dump())


def run_panel(
    config: Config, panel, solver: SteadySolver, progress=no_progress, executor: Executor | None = None
) -> ExperimentResult:
    """One panel's study (``KINDS[panel.kind].run``)."""
    ctx = RunContext(panel_model(config, panel), solver, solver.options.symmetry, progress, executor)
    return KINDS[panel.kind].run(panel, ctx)


def run_config(config: Config, progress=no_progress, executor: Executor | None = None) -> ExperimentResult:
    """All panels in order; a failure or Ctrl-C raises ``ExperimentAborted`` with what was done.

    ``executor`` (any ``concurrent.futures.Executor``) parallelises the independent runs of a
    parameter study (``critical_vs`` panels); results equal the serial run's.
    """
    solver = SteadySolver(solver_options(config))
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
    """Keep the panel's tables by name in its plot data, then prefix table names with the panel id."""
    res.plot_data = {panel_id: {**res.plot_data, "tables": {t.name: t for t in res.tables}}}
    for t in res.tables:
        t.name = f"{panel_id}_{t.name}"
