"""The command line: ``ringchain-ida run|check|list|report`` (also ``python -m ringchain_ida``).

    ringchain-ida run configs/fig1.yaml --set model.N=64 --out /tmp/results
    ringchain-ida check configs/*.yaml
    ringchain-ida list
    ringchain-ida report --results results --out results/README.md

Results go to ``<out>/<name>/`` (``--out`` defaults to ``results``); see
:mod:`ringchain_ida.runner.results` for the folder's contents.

Exit codes
    0    success (``run``: also when checks fail; they are printed)
    1    ``run``/``check``: a solver failure, an aborted run or an internal error (the partial
         result is in ``<out>/<name>/partial/``); ``check``: any check ``fail`` or ``missing``
    2    an invalid config or ``--set``, or an impossible model parameter (``ParameterError``)
    130  interrupted by Ctrl-C (the partial result is written as for 1)

Errors are one line ``error: ...`` on stderr; ``--debug`` adds the traceback.  A result that
could not be computed (null) is one line ``null: <path>: <reason>`` on stderr each.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..experiments.base import ExperimentAborted, ExperimentResult
from .checks import evaluate, failed, format_table, nulls
from .config import ConfigError, load_config
from .progress import make_progress
from .results import write_results
from .schema import Config

EXIT_OK, EXIT_FAIL, EXIT_CONFIG, EXIT_INTERRUPT = 0, 1, 2, 130


class _Debug:
    on = False


def _err(msg: str) -> None:
    print(f"error: {' '.join(str(msg).split())}", file=sys.stderr)
    if _Debug.on and sys.exc_info()[0] is not None:
        traceback.print_exc()


def _run_config() -> Callable[..., ExperimentResult]:
    return importlib.import_module("ringchain_ida.runner.execute").run_config


def _render() -> Callable[..., list[Path]]:
    return importlib.import_module("ringchain_ida.runner.plots").render


def _parameter_error() -> type[Exception]:
    from ringchain_ida import ParameterError

    return ParameterError


def _solver_error() -> type[Exception]:
    from ringchain_ida import SolverError

    return SolverError


@dataclass
class Outcome:
    """What one run produced: the exit code, the folder written, the check rows."""

    code: int
    folder: Path | None = None
    checks: list[dict[str, Any]] | None = None
    wall: float = 0.0


def _save_partial(outdir: Path, config: Config, result: ExperimentResult, reason: str,
                  start: float) -> Path | None:
    """Write a partial result; None (and a message) if even that fails."""
    result.partial, result.reason = True, reason
    try:
        checks = evaluate(config, result.results)
        return write_results(outdir, config, result, checks, start, time.time() - start)
    except Exception as e:  # noqa: BLE001 - report, never mask the original failure
        _err(f"could not write the partial result: {type(e).__name__}: {e}")
        return None


def _causes(exc: BaseException) -> list[BaseException]:
    """``exc`` and its chain of causes (``raise ... from``) and contexts."""
    out: list[BaseException] = []
    e: BaseException | None = exc
    while e is not None and e not in out:
        out.append(e)
        e = e.__cause__ or e.__context__
    return out


def _failure(message: str, folder: Path | None) -> None:
    where = f"; partial result in {folder}" if folder is not None else ""
    _err(f"{message}{where}")


def run_one(config: Config, out_root: Path, quiet: bool | None, workers: int = 1) -> Outcome:
    """Run, check, render and write one (validated) config; errors reported on stderr.

    ``workers`` > 1 runs the independent solves of parameter studies in a process pool.
    """
    if workers > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        # 'spawn': a forked child of a process whose OpenMP (SuperLU_MT) runtime is up can deadlock.
        # One thread per worker: the workers are the parallelism (children read this at start).
        os.environ.setdefault("OMP_NUM_THREADS", "1")
        with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            return _run_one(config, out_root, quiet, pool)
    return _run_one(config, out_root, quiet, None)


def _run_one(config: Config, out_root: Path, quiet: bool | None, executor) -> Outcome:
    start = time.time()
    outdir = out_root / config.name
    progress = make_progress(quiet)
    ParameterError, SolverError = _parameter_error(), _solver_error()
    run_config, render = _run_config(), _render()
    try:
        result = run_config(config, progress, executor) if executor is not None else run_config(config, progress)
    except ParameterError as e:
        _err(f"{config.name}: {e}")
        return Outcome(EXIT_CONFIG)
    except ExperimentAborted as e:
        chain = _causes(e)
        solver_err = next((c for c in chain if isinstance(c, SolverError)), None)
        message = e.reason
        if solver_err is not None and str(solver_err) not in message:
            message = f"{message}: {solver_err}"
        folder = _save_partial(outdir, config, e.result, message, start)
        _failure(message, folder)
        if any(isinstance(c, ParameterError) for c in chain):
            return Outcome(EXIT_CONFIG, folder)
        interrupted = e.reason == "interrupted" or any(isinstance(c, KeyboardInterrupt) for c in chain)
        return Outcome(EXIT_INTERRUPT if interrupted else EXIT_FAIL, folder)
    except SolverError as e:
        folder = _save_partial(outdir, config, ExperimentResult(), str(e), start)
        _failure(str(e), folder)
        return Outcome(EXIT_FAIL, folder)
    except KeyboardInterrupt:
        folder = _save_partial(outdir, config, ExperimentResult(), "interrupted", start)
        _failure("interrupted", folder)
        return Outcome(EXIT_INTERRUPT, folder)
    except Exception as e:  # noqa: BLE001 - a bug: one line (traceback with --debug), keep going
        message = f"internal error: {type(e).__name__}: {e}" + ("" if _Debug.on else " (--debug for details)")
        folder = _save_partial(outdir, config, ExperimentResult(), message, start)
        _failure(message, folder)
        return Outcome(EXIT_FAIL, folder)

    if result.partial:
        message = result.reason or "the run stopped early"
        folder = _save_partial(outdir, config, result, message, start)
        _failure(message, folder)
        return Outcome(EXIT_FAIL, folder)

    checks = evaluate(config, result.results)
    for path, why in nulls(result.results):  # every quantity that could not be computed, with its reason
        print(f"null: {path}: {' '.join(why.split())}", file=sys.stderr)
    wall = time.time() - start
    try:
        folder = write_results(outdir, config, result, checks, start, wall,
                               figures_from=lambda d: render(config, result, d))
    except KeyboardInterrupt:
        folder = _save_partial(outdir, config, result, "interrupted while writing", start)
        _failure("interrupted while writing the results", folder)
        return Outcome(EXIT_INTERRUPT, folder, checks)
    except Exception as e:  # noqa: BLE001 - figures or disk: keep the data as a partial result
        message = f"writing the results failed: {type(e).__name__}: {e}"
        folder = _save_partial(outdir, config, result, message, start)
        _failure(message, folder)
        return Outcome(EXIT_FAIL, folder, checks)
    return Outcome(EXIT_OK, folder, checks, wall)


def _report(config: Config, outcome: Outcome) -> None:
    assert outcome.folder is not None
    files = sorted(p.name for p in outcome.folder.iterdir() if p.is_file())
    print(f"{config.name}: results in {outcome.folder}/ ({', '.join(files)})")
    print(format_table(outcome.checks or []))
    print(f"wall time {outcome.wall:.1f} s")


def _load_all(paths: Sequence[str], overrides: Sequence[str]) -> list[Config] | None:
    configs = []
    for p in paths:
        try:
            configs.append(load_config(p, overrides))
        except ConfigError as e:
            _err(e)
            return None
    return configs


def cmd_run(args: argparse.Namespace) -> int:
    configs = _load_all([args.config], args.set)
    if configs is None:
        return EXIT_CONFIG
    outcome = run_one(configs[0], Path(args.out), True if args.quiet else None, args.workers)
    if outcome.code == EXIT_OK:
        _report(configs[0], outcome)
    return outcome.code


def cmd_check(args: argparse.Namespace) -> int:
    configs = _load_all(args.configs, args.set)
    if configs is None:
        return EXIT_CONFIG
    code = EXIT_OK
    bad: list[str] = []
    for config in configs:
        outcome = run_one(config, Path(args.out), True if args.quiet else None, args.workers)
        if outcome.code == EXIT_INTERRUPT:
            return EXIT_INTERRUPT
        if outcome.code != EXIT_OK:
            code = max(code, outcome.code if outcome.code == EXIT_CONFIG else EXIT_FAIL)
            bad.append(f"{config.name} (run failed)")
            continue
        _report(config, outcome)
        n = len(failed(outcome.checks or []))
        if n:
            code = max(code, EXIT_FAIL)
            bad.append(f"{config.name} ({n} failed)")
        print()
    if bad:
        print(f"FAILED: {', '.join(bad)}")
    else:
        print(f"all checks passed ({len(configs)} config{'s' if len(configs) != 1 else ''})")
    return code


def _is_folder(path: Path) -> bool:
    """True if ``path`` is a folder; else the one-line error."""
    if path.is_dir():
        return True
    _err(f"{path}: no such folder")
    return False


def cmd_list(args: argparse.Namespace) -> int:
    folder = Path(args.configs_dir)
    if not _is_folder(folder):
        return EXIT_CONFIG
    files = sorted([*folder.glob("*.yaml"), *folder.glob("*.yml")])
    rows = []
    for f in files:
        try:
            c = load_config(f)
            rows.append((f.name, c.name, c.title))
        except ConfigError as e:
            what = e.problem if e.field is None else f"{e.field}: {e.problem}"
            rows.append((f.name, "(invalid)", f"error: {what}"))
    if not rows:
        print(f"no configs in {folder}/")
        return EXIT_OK
    w0, w1 = (max(len(r[i]) for r in rows) for i in (0, 1))
    for f, name, title in rows:
        print(f"{f:<{w0}}  {name:<{w1}}  {title}".rstrip())
    return EXIT_OK


def cmd_report(args: argparse.Namespace) -> int:
    from .report import write_report

    root = Path(args.results)
    if not _is_folder(root):
        return EXIT_CONFIG
    page, n, warnings = write_report(root, args.out)
    for w in warnings:
        print(f"warning: {w}", file=sys.stderr)
    if n == 0:
        _err(f"no {root}/<name>/summary.json found (run a config first); wrote an empty {page}")
        return EXIT_FAIL
    print(f"wrote {page} ({n} config{'s' if n != 1 else ''})")
    return EXIT_OK


def _positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {n}")
    return n


def build_parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="print the traceback of errors")
    running = argparse.ArgumentParser(add_help=False)
    running.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                         help="override a config key, e.g. model.P=0.006 or panels[0].step=0.01 (repeatable)")
    running.add_argument("--out", default="results", metavar="DIR",
                         help="results root; files go to DIR/<name>/ (default: results)")
    running.add_argument("--quiet", action="store_true",
                         help="plain progress lines instead of progress bars")
    running.add_argument("--workers", type=_positive_int, default=1, metavar="N",
                         help="processes for the independent runs of parameter studies (default: 1)")

    parser = argparse.ArgumentParser(
        prog="ringchain-ida", parents=[common],
        description="Ring-chain membrane model (Sakaguchi & Maeyama): run configs, check reproductions.",
        epilog="exit codes: 0 ok, 1 solver failure/failed checks, 2 config error, 130 interrupted")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("run", parents=[common, running], help="run one config and write its results",
                       description="Run one config: validate, compute, check, plot, write <out>/<name>/.")
    p.add_argument("config", metavar="CONFIG", help="config file (YAML)")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("check", parents=[common, running], help="run configs, fail if any check fails",
                       description="Run each config as 'run' does; exit 1 if any check is fail or missing "
                                   "(known deviations do not fail).")
    p.add_argument("configs", nargs="+", metavar="CONFIG", help="config files (YAML)")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("list", parents=[common], help="list the config files with name and title",
                       description="List each config file with its name and title (or its error).")
    p.add_argument("--configs-dir", default="configs", metavar="DIR",
                   help="folder of configs (default: configs)")
    p.set_defaults(func=cmd_list)

    p = sub.add_parser("report", parents=[common], help="write the gallery page from the results' summaries",
                       description="Write a markdown page with every figure, the checks against the paper, "
                                   "the known deviations and links to the data, from <results>/*/summary.json.")
    p.add_argument("--results", default="results", metavar="DIR", help="results root (default: results)")
    p.add_argument("--out", default=None, metavar="FILE", help="the page (default: <results>/README.md)")
    p.set_defaults(func=cmd_report)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    _Debug.on = bool(getattr(args, "debug", False))
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return EXIT_INTERRUPT
    except Exception as e:  # noqa: BLE001 - never a traceback unless --debug
        _err(f"internal error: {type(e).__name__}: {e}")
        return EXIT_FAIL
