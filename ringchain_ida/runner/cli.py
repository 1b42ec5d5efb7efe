"""The command line: ``ringchain-ida run|check|list|report|gallery`` (also ``python -m ringchain_ida``).

    ringchain-ida run configs/fig1.yaml --set model.N=64 --out /tmp/results
    ringchain-ida check configs/*.yaml
    ringchain-ida list
    ringchain-ida gallery                  # every config into results/, then results/README.md
    ringchain-ida report --results results --out results/README.md

Results go to ``<out>/<name>/`` (``--out`` defaults to ``runs``, git-ignored; the committed
gallery ``results/`` is written only by ``gallery`` or an explicit ``--out results``); see
:mod:`ringchain_ida.runner.results` for the folder's contents.

Before any computation: ``--out`` is checked (not empty, not a file, writable), the configs and
``--set``s are validated (a ``--set model.KEY`` that no panel would see is an error, one that
some panels override is a warning), and a large N states the expected time and memory of a
steady state (one line) or, beyond the machine's memory, is refused.

Exit codes
    0    success (``run``: also when checks fail; they are printed)
    1    ``run``/``check``: a solver failure, an aborted run or an internal error (the partial
         result is in ``<out>/<name>/partial/``); ``check``: any check ``fail`` or ``missing``
    2    an invalid config, ``--set`` or ``--out``, a too large N, or an impossible model
         parameter (``ParameterError``); nothing is computed
    130  interrupted by Ctrl-C (SIGINT); the points computed so far are written as for 1
    143  terminated by SIGTERM (129: SIGHUP), likewise

Errors are one line ``error: ...`` on stderr; ``--debug`` adds the traceback.  ``--quiet``
prints no progress at all (errors and warnings still go to stderr); otherwise a terminal gets
progress bars and a log or pipe a few plain lines per loop.
A result that could not be computed (null) is one line ``null: <path>: <reason>`` on stderr each.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import tempfile
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..experiments.base import ExperimentAborted, ExperimentResult
from . import signals
from .checks import evaluate, failed, format_table, nulls
from .config import ConfigError, load_config, override_warnings
from .cost import preflight
from .progress import make_progress
from .results import clean_stale, write_results
from .schema import Config

EXIT_OK, EXIT_FAIL, EXIT_CONFIG, EXIT_INTERRUPT, EXIT_TERMINATED = 0, 1, 2, 130, 143
DEFAULT_OUT = "runs"
"""Where ``run`` and ``check`` write by default (git-ignored)."""
GALLERY = "results"
"""The committed gallery, written by ``gallery`` (or ``run --out results``)."""


class _Debug:
    on = False


def _err(msg: str) -> None:
    print(f"error: {' '.join(str(msg).split())}", file=sys.stderr)
    if _Debug.on and sys.exc_info()[0] is not None:
        traceback.print_exc()


def _warn(msg: str, kind: str = "warning") -> None:
    print(f"{kind}: {' '.join(str(msg).split())}", file=sys.stderr)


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


@dataclass
class Source:
    """Where a config came from: its file and the ``--set`` overrides (for the provenance)."""

    path: Path | None = None
    overrides: tuple[str, ...] = ()


def _save_partial(
    outdir: Path, config: Config, result: ExperimentResult, reason: str, start: float, source: Source
) -> Path | None:
    """Write a partial result; None (and a message) if even that fails."""
    result.partial, result.reason = True, reason
    try:
        checks = evaluate(config, result.results)
        return write_results(
            outdir,
            config,
            result,
            checks,
            start,
            time.time() - start,
            config_file=source.path,
            overrides=source.overrides,
        )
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


def _stopped_by(exc: BaseException | None) -> int | None:
    """The signal that stopped the run: from the exception's chain, or the one recorded; else None."""
    chain = _causes(exc) if exc is not None else []
    for c in chain:
        if isinstance(c, signals.Terminated):
            return c.signum
    if signals.received() is not None:  # also when a library turned the exception into a failure flag
        return signals.received()
    if any(isinstance(c, KeyboardInterrupt) for c in chain):
        return int(signal.SIGINT)
    return None


def _signal_text(message: str, signum: int | None) -> str:
    """The message with 'interrupted (Ctrl-C)' replaced by what really stopped the run."""
    if signum is None or signum == signal.SIGINT:
        return message
    what, ctrl_c = signals.describe(signum), signals.describe(None)
    if ctrl_c in message:
        return message.replace(ctrl_c, what)
    if message.startswith("interrupted"):
        return what + message[len("interrupted") :]
    return message


def run_one(
    config: Config,
    out_root: Path,
    quiet: bool = False,
    workers: int = 1,
    source: Source | None = None,
    executor: str = "process",
    scheduler: str | None = None,
) -> Outcome:
    """Run, check, render and write one (validated) config; errors reported on stderr.

    The independent solves of parameter studies run on ``executor`` (``runner.executors``): a process
    pool of ``workers`` (serial for 1), or dask (``scheduler`` address, or a LocalCluster of ``workers``).
    ``quiet``: no progress output.  ``source``: the config file and ``--set``s, for the provenance.
    """
    from .executors import open_executor

    source = source or Source()
    with open_executor(executor, workers, scheduler) as pool:
        return _run_one(config, out_root, quiet, pool, source)


def _run_one(config: Config, out_root: Path, quiet: bool, executor, source: Source) -> Outcome:
    start = time.time()
    outdir = out_root / config.name
    clean_stale(outdir)  # the temporary folders of an earlier run that was killed
    progress = make_progress(quiet)
    ParameterError, SolverError = _parameter_error(), _solver_error()
    run_config, render = _run_config(), _render()

    def stopped(
        result: ExperimentResult,
        message: str,
        exc: BaseException | None,
        code: int,
        checks: list[dict[str, Any]] | None = None,
    ) -> Outcome:
        """Save what was computed as the partial result; the exit code (128 + signal if one stopped it)."""
        signum = _stopped_by(exc)
        message = _signal_text(message, signum)
        folder = _save_partial(outdir, config, result, message, start, source)
        _failure(message, folder)
        return Outcome(signals.exit_code(signum) if signum is not None else code, folder, checks)

    try:
        result = run_config(config, progress, executor) if executor is not None else run_config(config, progress)
    except ParameterError as e:
        if _stopped_by(e) is not None:
            return stopped(ExperimentResult(), str(e), e, EXIT_FAIL)
        _err(f"{config.name}: {e}")
        return Outcome(EXIT_CONFIG)
    except ExperimentAborted as e:
        chain = _causes(e)
        solver_err = next((c for c in chain if isinstance(c, SolverError)), None)
        message = e.reason
        if solver_err is not None and str(solver_err) not in message:
            message = f"{message}: {solver_err}"
        bad_parameter = any(isinstance(c, ParameterError) for c in chain) and _stopped_by(e) is None
        if e.reason == "interrupted" and _stopped_by(e) is None:
            return stopped(e.result, message, KeyboardInterrupt(), EXIT_INTERRUPT)
        return stopped(e.result, message, e, EXIT_CONFIG if bad_parameter else EXIT_FAIL)
    except SolverError as e:
        return stopped(ExperimentResult(), str(e), e, EXIT_FAIL)
    except KeyboardInterrupt as e:  # also signals.Terminated (SIGTERM, SIGHUP)
        return stopped(ExperimentResult(), "interrupted", e, EXIT_INTERRUPT)
    except Exception as e:  # noqa: BLE001 - a bug: one line (traceback with --debug), keep going
        message = f"internal error: {type(e).__name__}: {e}" + ("" if _Debug.on else " (--debug for details)")
        return stopped(ExperimentResult(), message, e, EXIT_FAIL)

    if result.partial:
        return stopped(result, result.reason or "the run stopped early", None, EXIT_FAIL)

    checks = evaluate(config, result.results)
    for path, why in nulls(result.results):  # every quantity that could not be computed, with its reason
        print(f"null: {path}: {' '.join(why.split())}", file=sys.stderr)
    wall = time.time() - start
    try:
        folder = write_results(
            outdir,
            config,
            result,
            checks,
            start,
            wall,
            figures_from=lambda d: render(config, result, d),
            config_file=source.path,
            overrides=source.overrides,
        )
    except KeyboardInterrupt as e:
        return stopped(result, "interrupted while writing the results", e, EXIT_INTERRUPT, checks)
    except Exception as e:  # noqa: BLE001 - figures or disk: keep the data as a partial result
        return stopped(result, f"writing the results failed: {type(e).__name__}: {e}", e, EXIT_FAIL, checks)
    return Outcome(EXIT_OK, folder, checks, wall)


def _report(config: Config, outcome: Outcome) -> None:
    assert outcome.folder is not None
    files = sorted(p.name for p in outcome.folder.iterdir() if p.is_file())
    print(f"{config.name}: results in {outcome.folder}/ ({', '.join(files)})")
    print(format_table(outcome.checks or []))
    print(f"wall time {outcome.wall:.1f} s")


def out_problem(text: str) -> str | None:
    """Why ``--out text`` cannot take results (empty, a file, not writable), or None."""
    if not text.strip():
        return "--out is empty: give a folder, e.g. --out runs"
    path = Path(text)
    if path.exists() and not path.is_dir():
        return f"--out {text}: is a file, not a folder"
    here = path.absolute()
    while not here.exists() and here != here.parent:
        here = here.parent  # the nearest existing folder: it will hold the new ones
    if not here.is_dir():
        return f"--out {text}: {here} is a file, not a folder"
    if not _writable(here):
        return f"--out {text}: {here} is not writable"
    return None


def _writable(folder: Path) -> bool:
    """Can a file be created in ``folder``?  (Tried, and removed again: permissions alone lie for root.)"""
    try:
        fd, probe = tempfile.mkstemp(prefix=".ringchain-ida-write-test.", dir=folder)
    except OSError:
        return False
    os.close(fd)
    try:
        os.unlink(probe)
    except OSError:
        pass
    return True


def _load_all(
    paths: Sequence[str], overrides: Sequence[str], out: str, quiet: bool
) -> list[tuple[Config, Source]] | None:
    """Check ``--out``, load and validate every config, check each one's N and folder: all before any run.

    None (after one error line) if anything is wrong; warnings and notes go to stderr.
    """
    problem = out_problem(out)
    if problem is not None:
        _err(problem)
        return None
    configs = []
    for p in paths:
        try:
            config = load_config(p, overrides)
        except ConfigError as e:
            _err(e)
            return None
        target = Path(out) / config.name
        if target.exists() and not target.is_dir():
            _err(f"--out {out}: {target} is a file, not a results folder")
            return None
        if target.is_dir() and not _writable(target):
            _err(f"--out {out}: {target} is not writable")
            return None
        field, problem, note = preflight(config)
        if problem is not None:
            _err(ConfigError(problem, field=field, path=p))
            return None
        for w in override_warnings(config, overrides):
            _warn(f"{p}: {w}")
        if note is not None and not quiet:
            _warn(f"{p}: {note}", "note")
        configs.append((config, Source(Path(p), tuple(overrides))))
    return configs


def _interrupted(code: int) -> bool:
    return code > 128


def cmd_run(args: argparse.Namespace) -> int:
    configs = _load_all([args.config], args.set, args.out, args.quiet)
    if configs is None:
        return EXIT_CONFIG
    config, source = configs[0]
    outcome = run_one(config, Path(args.out), args.quiet, args.workers, source, args.executor, args.scheduler)
    if outcome.code == EXIT_OK:
        _report(config, outcome)
    return outcome.code


def _check_all(configs: list[tuple[Config, Source]], args: argparse.Namespace) -> int:
    code = EXIT_OK
    bad: list[str] = []
    for config, source in configs:
        outcome = run_one(config, Path(args.out), args.quiet, args.workers, source, args.executor, args.scheduler)
        if _interrupted(outcome.code):
            return outcome.code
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


def cmd_check(args: argparse.Namespace) -> int:
    configs = _load_all(args.configs, args.set, args.out, args.quiet)
    if configs is None:
        return EXIT_CONFIG
    return _check_all(configs, args)


def cmd_gallery(args: argparse.Namespace) -> int:
    from .report import write_report

    paths = args.configs or sorted(str(p) for p in Path(args.configs_dir).glob("*.yaml"))
    if not paths:
        _err(f"no configs in {args.configs_dir}/")
        return EXIT_CONFIG
    configs = _load_all(paths, [], args.out, args.quiet)
    if configs is None:
        return EXIT_CONFIG
    code = _check_all(configs, args)
    if _interrupted(code):
        return code
    page, n, warnings = write_report(Path(args.out))
    for w in warnings:
        _warn(w)
    print(f"wrote {page} ({n} config{'s' if n != 1 else ''})")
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


def _running_options(out: str, with_set: bool) -> argparse.ArgumentParser:
    """The options of the commands that run configs (a parent parser; one per ``--out`` default)."""
    running = argparse.ArgumentParser(add_help=False)
    if with_set:
        running.add_argument(
            "--set",
            action="append",
            default=[],
            metavar="KEY=VALUE",
            help="override a config key, e.g. model.P=0.006, panels[0].step=0.01 or "
            "panels.b_sweep.model.P=0.006 (a panel by its id; repeatable). model.KEY changes "
            "the config's model: a panel that sets or varies KEY itself keeps its value "
            "(a warning names it), and if no panel would see it, it is an error (exit 2)",
        )
    running.add_argument(
        "--out",
        default=out,
        metavar="DIR",
        help=f"results root; files go to DIR/<name>/ (default: {out}"
        + (f", git-ignored; the committed gallery is {GALLERY}/, see 'gallery')" if out != GALLERY else ")"),
    )
    running.add_argument(
        "--quiet",
        action="store_true",
        help="no progress output (errors and warnings still go to stderr); by default a "
        "terminal gets progress bars, a log or pipe a few plain lines per loop",
    )
    running.add_argument(
        "--workers",
        type=_positive_int,
        default=1,
        metavar="N",
        help="processes for the independent runs of parameter studies (default: 1; with --executor dask "
        "and no --scheduler: the LocalCluster's workers)",
    )
    running.add_argument(
        "--executor",
        choices=("process", "dask"),
        default="process",
        help="where parameter studies' independent solves run: a local process pool (default) or dask.distributed",
    )
    running.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="a dask scheduler's address (e.g. tcp://10.0.0.1:8786) for --executor dask; "
        "without it a LocalCluster on this machine",
    )

    return running


def build_parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="print the traceback of errors")
    running, gallery = _running_options(DEFAULT_OUT, with_set=True), _running_options(GALLERY, with_set=False)

    parser = argparse.ArgumentParser(
        prog="ringchain-ida",
        parents=[common],
        description="Ring-chain membrane model (Sakaguchi & Maeyama): run configs, check reproductions.",
        epilog="exit codes: 0 ok, 1 solver failure/failed checks, 2 bad input (nothing computed), "
        "130 Ctrl-C, 143 SIGTERM (the points computed so far are kept in <out>/<name>/partial/)",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser(
        "run",
        parents=[common, running],
        help="run one config and write its results",
        description="Run one config: validate, compute, check, plot, write <out>/<name>/.",
    )
    p.add_argument("config", metavar="CONFIG", help="config file (YAML)")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser(
        "check",
        parents=[common, running],
        help="run configs, fail if any check fails",
        description="Run each config as 'run' does; exit 1 if any check is fail or missing "
        "(known deviations do not fail).",
    )
    p.add_argument("configs", nargs="+", metavar="CONFIG", help="config files (YAML)")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser(
        "list",
        parents=[common],
        help="list the config files with name and title",
        description="List each config file with its name and title (or its error).",
    )
    p.add_argument("--configs-dir", default="configs", metavar="DIR", help="folder of configs (default: configs)")
    p.set_defaults(func=cmd_list)

    p = sub.add_parser(
        "gallery",
        parents=[common, gallery],
        help=f"run configs into the committed gallery {GALLERY}/ and write its README.md",
        description=f"Regenerate the gallery: run each config (default: every configs/*.yaml) "
        f"as 'check' does, into --out (default: {GALLERY}), then write "
        f"<out>/README.md as 'report' does.",
    )
    p.add_argument("configs", nargs="*", metavar="CONFIG", help="config files (default: configs/*.yaml)")
    p.add_argument("--configs-dir", default="configs", metavar="DIR", help="folder of configs (default: configs)")
    p.set_defaults(func=cmd_gallery, set=[])

    p = sub.add_parser(
        "report",
        parents=[common],
        help="write the gallery page from the results' summaries",
        description="Write a markdown page with every figure, the checks against the paper, "
        "the known deviations and links to the data, from <results>/*/summary.json.",
    )
    p.add_argument("--results", default="results", metavar="DIR", help="results root (default: results)")
    p.add_argument("--out", default=None, metavar="FILE", help="the page (default: <results>/README.md)")
    p.set_defaults(func=cmd_report)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    _Debug.on = bool(getattr(args, "debug", False))
    if getattr(args, "scheduler", None) and getattr(args, "executor", "process") != "dask":
        _err(f"--scheduler {args.scheduler}: a scheduler address needs --executor dask")
        return EXIT_CONFIG
    with signals.handled():  # SIGTERM and SIGHUP stop a run like Ctrl-C does
        try:
            return int(args.func(args))
        except KeyboardInterrupt as e:
            signum = _stopped_by(e)
            _err(signals.describe(signum))
            return signals.exit_code(signum)
        except Exception as e:  # noqa: BLE001 - never a traceback unless --debug
            _err(f"internal error: {type(e).__name__}: {e}")
            return EXIT_FAIL
