"""Write a run's results folder atomically: ``summary.json``, one CSV per table, the figures.

Layout of ``results/<name>/``::

    summary.json    name, config (resolved), results, checks, partial, reason, stats,
                    provenance, files (the data and figure files written next to it)
    <table>.csv     one per Table of the result
    <figure>.png    the figures (and .pdf if config.output.pdf)
    partial/        the same files for a run cut short (Ctrl-C, solver failure)

CSV format: plain comma-separated values with ONE header row naming each column and its
unit in square brackets, ``F [force],X [length],stable`` (no brackets when a column has no
unit), then one row per point; numbers are written with full round-trip precision
(``repr``), non-finite values as ``nan``, ``inf``, ``-inf``.  Any CSV reader reads it, e.g.
``numpy.genfromtxt(path, delimiter=",", skip_header=1)`` or ``pandas.read_csv(path)``.

JSON: numpy scalars and arrays become numbers and lists; NaN becomes ``null`` and
+-infinity the strings ``"inf"`` / ``"-inf"`` (strict JSON has neither).

Atomicity: everything is written into a temporary sibling folder (``.<name>.<pid>.*.tmp``),
each file fsync'ed, and then swapped in for the old folder by two renames; an interrupted or
failed write leaves the earlier folder as it was and removes its temporary folder (in a
``finally``, with Ctrl-C and SIGTERM held back while it does).  A process killed outright
(SIGKILL, power loss) can still leave one behind: :func:`clean_stale` removes those of dead
processes when the next run starts.  A partial result never replaces a complete one: it goes
to ``<outdir>/partial/`` (swapped in the same way), and the complete result beside it is left
untouched.  A later complete result removes a stale ``partial/``.

Provenance: ``summary.json`` records the versions, the git commit and ``source_hash``, the
sha256 of the package's ``.py`` files and the config file (see :func:`source_hash`); the
gallery test (``tests/test_gallery.py``) compares it with the current code's.
"""

from __future__ import annotations

import csv
import datetime as _dt
import hashlib
import importlib
import io
import json
import math
import os
import platform
import re
import shutil
import signal
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from itertools import zip_longest
from pathlib import Path
from typing import Any

import numpy as np

from ..experiments.base import ExperimentResult, Table
from .config import resolved
from .schema import Config

SUMMARY = "summary.json"
PARTIAL = "partial"
FiguresFrom = Callable[[Path], Iterable[Path]]
"""Renders the figures into the given (temporary) folder and returns the files it wrote."""


# ---------------------------------------------------------------------------------------------
# atomic files

_DEFERRED = {getattr(signal, n) for n in ("SIGINT", "SIGTERM") if hasattr(signal, n)}


@contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold back SIGINT and SIGTERM for the block (delivered right after it): cleanups run to the end."""
    block = getattr(signal, "pthread_sigmask", None)
    if block is None:  # pragma: no cover - e.g. Windows
        yield
        return
    try:
        old = block(signal.SIG_BLOCK, _DEFERRED)
    except (OSError, ValueError):  # pragma: no cover
        yield
        return
    try:
        yield
    finally:
        block(signal.SIG_SETMASK, old)


def _remove(path: Path) -> None:
    """Remove a temporary file or folder, uninterrupted, ignoring errors."""
    with signals_deferred():
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
        else:
            try:
                path.unlink()
            except OSError:
                pass


def _tmp_prefix(name: str) -> str:
    """``.<name>.<pid>.``: the process id tells :func:`clean_stale` whether its writer still lives."""
    return f".{name}.{os.getpid()}."


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # e.g. EPERM: it exists
        return True
    return True


def clean_stale(outdir: str | Path) -> list[Path]:
    """Remove the temporary folders of earlier, killed runs for ``outdir`` (``<name>`` and its partial).

    These are ``.<name>.<pid>.*.tmp`` beside ``outdir`` and ``.partial.<pid>.*.tmp`` in it (also
    the ``.old.tmp`` of a swap, and the pid-less names of older versions); those whose process is
    still running are left alone.  Returns what was removed.
    """
    outdir = Path(outdir)
    removed: list[Path] = []
    for folder, name in ((outdir.parent, outdir.name), (outdir, PARTIAL)):
        if not folder.is_dir():
            continue
        pattern = re.compile(rf"\.{re.escape(name)}\.(?:(\d+)\.)?[A-Za-z0-9_]+(?:\.old)?\.tmp")
        for p in folder.iterdir():
            m = pattern.fullmatch(p.name)
            if m is None or (m.group(1) is not None and _alive(int(m.group(1)))):
                continue
            _remove(p)
            removed.append(p)
    return removed


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover - e.g. Windows
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temp file in the same folder, fsync, ``os.replace``."""
    path = Path(path)
    tmp: str | None = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=_tmp_prefix(path.name), suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; results are for reading (and committing)
        os.replace(tmp, path)
        tmp = None
    finally:
        if tmp is not None:
            _remove(Path(tmp))
    _fsync_dir(path.parent)


def atomic_write_text(path: str | Path, text: str) -> None:
    """:func:`atomic_write_bytes` for UTF-8 text."""
    atomic_write_bytes(path, text.encode("utf-8"))


# ---------------------------------------------------------------------------------------------
# provenance


def _run(cmd: list[str], cwd: Path) -> str | None:
    try:
        out = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout


def git_info(where: Path | None = None) -> dict[str, Any] | None:
    """``{commit, dirty}`` of the git repo holding the package (None without git or a repo)."""
    import ringchain_ida

    pkg = Path(ringchain_ida.__file__).resolve().parent
    where = pkg if where is None else where
    if _run(["git", "ls-files", "--error-unmatch", str(pkg / "__init__.py")], where) is None:
        return None  # no git, no repo, or the package is not tracked in it (e.g. site-packages)
    commit = _run(["git", "rev-parse", "HEAD"], where)
    if commit is None:
        return None  # e.g. a repo without commits
    status = _run(["git", "status", "--porcelain", "--untracked-files=no"], where)
    return {"commit": commit.strip(), "dirty": None if status is None else bool(status.strip())}


def _version(module: str) -> str | None:
    """The version of an imported dependency (its ``__version__``; the run imported them all), else None."""
    try:
        return str(importlib.import_module(module).__version__)
    except (ImportError, AttributeError):
        return None


def _iso_utc(t: float | _dt.datetime) -> str:
    if isinstance(t, _dt.datetime):
        t = t if t.tzinfo else t.replace(tzinfo=_dt.UTC)
        return t.astimezone(_dt.UTC).isoformat(timespec="seconds")
    return _dt.datetime.fromtimestamp(t, _dt.UTC).isoformat(timespec="seconds")


def package_files() -> list[Path]:
    """The package's ``.py`` files, sorted by their path inside the package."""
    import ringchain_ida

    pkg = Path(ringchain_ida.__file__).resolve().parent
    files = [p for p in pkg.rglob("*.py") if "__pycache__" not in p.parts]
    return sorted(files, key=lambda p: p.relative_to(pkg).as_posix())


def source_hash(config_file: str | Path | None = None, overrides: Sequence[str] = ()) -> str:
    """sha256 of what a result is computed from: the package's code, the config file, the ``--set``s.

    Contents only (no paths, times or permissions): the sha256 of each package ``.py`` file in
    path order, then of the config file's bytes, then of each override, hashed together.  Any
    change to the code or the config changes it; checking out the same tree elsewhere does not.
    """
    h = hashlib.sha256()
    for p in package_files():
        h.update(hashlib.sha256(p.read_bytes()).digest())
    h.update(b"\0config\0")
    if config_file is not None:
        h.update(hashlib.sha256(Path(config_file).read_bytes()).digest())
    for text in overrides:
        h.update(b"\0set\0" + str(text).encode("utf-8"))
    return h.hexdigest()


def provenance(
    start_time: float | _dt.datetime, wall: float, config_file: str | Path | None = None, overrides: Sequence[str] = ()
) -> dict[str, Any]:
    """Where a result came from: versions, git commit, source hash, machine, start (ISO 8601 UTC), wall [s]."""
    import ringchain_ida

    try:
        digest: str | None = source_hash(config_file, overrides)
    except OSError:  # the config file went away meanwhile
        digest = None
    return {
        "ringchain_ida": ringchain_ida.__version__,
        "git": git_info(),
        "source_hash": digest,
        "config_file": None if config_file is None else Path(config_file).name,
        "overrides": list(overrides),
        "python": platform.python_version(),
        "numpy": _version("numpy"),
        "scipy": _version("scipy"),
        "scikit-sundae": _version("sksundae"),
        "sundials4py": _version("sundials4py"),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "command": [Path(sys.argv[0]).name, *sys.argv[1:]] if sys.argv else [],
        "start_time": _iso_utc(start_time),
        "wall_time_s": round(float(wall), 3),
    }


# ---------------------------------------------------------------------------------------------
# serialisation


def jsonable(x: Any) -> Any:
    """``x`` as strict-JSON data (numpy -> Python, NaN -> None, +-inf -> "inf"/"-inf")."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, set, frozenset)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.generic):
        return jsonable(x.item())
    if isinstance(x, float):
        if math.isnan(x):
            return None
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return x
    if isinstance(x, (str, int, bool)) or x is None:
        return x
    if isinstance(x, Path):
        return str(x)
    return str(x)


def _cell(v: Any) -> str:
    if isinstance(v, (bool, np.bool_)):
        return str(int(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return "" if v is None else str(v)


def table_csv(table: Table) -> str:
    """The CSV text of ``table`` (header ``col [unit],...``, then the rows)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    pairs = zip_longest(table.columns, table.units, fillvalue="")
    w.writerow([f"{c} [{u}]" if u else str(c) for c, u in pairs])
    for row in table.rows:
        w.writerow([_cell(v) for v in row])
    return buf.getvalue()


def _file_stem(name: str, taken: set[str]) -> str:
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", str(name)).strip("._") or "table"
    out, i = stem, 2
    while out in taken:
        out, i = f"{stem}-{i}", i + 1
    taken.add(out)
    return out


# ---------------------------------------------------------------------------------------------
# the results folder


def _swap_in(staging: Path, target: Path) -> None:
    """Replace the folder ``target`` by ``staging`` (two renames; the old one is removed after)."""
    old = None
    try:
        if target.exists():
            old = Path(tempfile.mkdtemp(prefix=_tmp_prefix(target.name), suffix=".old.tmp", dir=target.parent))
            with signals_deferred():  # the two renames happen together or not at all
                os.replace(target, old / target.name)
                try:
                    os.replace(staging, target)
                except BaseException:
                    os.replace(old / target.name, target)  # put the earlier result back
                    raise
        else:
            os.replace(staging, target)
        _fsync_dir(target.parent)
    finally:
        if old is not None:
            _remove(old)


def _fill(
    folder: Path,
    config: Config,
    result: ExperimentResult,
    checks: list[dict[str, Any]],
    start_time: float | _dt.datetime,
    wall: float,
    figures_from: FiguresFrom | None,
    partial: bool,
    config_file: str | Path | None,
    overrides: Sequence[str],
) -> list[str]:
    files: list[str] = []
    taken = {Path(SUMMARY).stem, PARTIAL}
    for table in result.tables:
        fname = _file_stem(table.name, taken) + ".csv"
        atomic_write_text(folder / fname, table_csv(table))
        files.append(fname)
    if figures_from is not None:
        with tempfile.TemporaryDirectory(prefix=".figures.", suffix=".tmp", dir=folder) as tmp:
            for p in figures_from(Path(tmp)):
                p = Path(p)
                src = p if p.is_absolute() else Path(tmp) / p
                if src.name in files or src.name in (SUMMARY, PARTIAL):
                    raise ValueError(f"figure file name {src.name!r} clashes with a data file")
                os.replace(src, folder / src.name)
                files.append(src.name)
    summary = {
        "name": config.name,
        "config": resolved(config),
        "results": result.results,
        "checks": checks,
        "partial": partial,
        "reason": result.reason if partial else None,
        "stats": result.stats,
        "provenance": provenance(start_time, wall, config_file, overrides),
        "files": files,
    }
    atomic_write_text(folder / SUMMARY, json.dumps(jsonable(summary), indent=2, allow_nan=False) + "\n")
    return files


def default_outdir(config: Config, root: str | Path = "runs") -> Path:
    """``<root>/<name>/`` (``runs/<name>/`` by default; the committed gallery is ``results/``)."""
    return Path(root) / config.name


def write_results(
    outdir: str | Path | None,
    config: Config,
    result: ExperimentResult,
    checks: list[dict[str, Any]],
    start_time: float | _dt.datetime,
    wall: float,
    figures_from: FiguresFrom | None = None,
    *,
    config_file: str | Path | None = None,
    overrides: Sequence[str] = (),
) -> Path:
    """Write the results folder; returns the folder written (``outdir`` or ``outdir/partial``).

    ``outdir`` defaults to ``runs/<name>/``.  A result with ``partial`` set goes to
    ``outdir/partial/`` and leaves a complete result in ``outdir`` untouched.  ``figures_from``
    (e.g. ``lambda d: plots.render(config, result, d)``) is called with a temporary folder and
    returns the figure files it wrote there; they are moved in with the data.  On any error
    or interrupt (also in ``figures_from``) nothing is replaced, the temporary folder is
    removed and the error propagates.  ``config_file`` and ``overrides`` (the ``--set``s) go
    into the provenance and its ``source_hash``.
    """
    outdir = default_outdir(config) if outdir is None else Path(outdir)
    partial = bool(result.partial)
    target = outdir / PARTIAL if partial else outdir
    target.parent.mkdir(parents=True, exist_ok=True)
    staging: Path | None = None
    try:
        staging = Path(tempfile.mkdtemp(prefix=_tmp_prefix(target.name), suffix=".tmp", dir=target.parent))
        os.chmod(staging, 0o755)  # mkdtemp makes 0700; results are for reading
        _fill(staging, config, result, checks, start_time, wall, figures_from, partial, config_file, overrides)
        _fsync_dir(staging)
        _swap_in(staging, target)
    finally:
        if staging is not None and staging.exists():
            _remove(staging)
    return target
