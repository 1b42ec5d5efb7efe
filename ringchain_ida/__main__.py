"""python -m ringchain_ida -> the command line (ringchain_ida.runner.cli).

BLAS runs single-threaded unless the caller says otherwise: the solvers' dense work is small (band
LUs, n x ~14 blocks), and a multi-threaded OpenBLAS on a busy machine made fig6 2x slower (measured:
10.2 s against 5.3 s with two other jobs on 2 cores).  Set before numpy loads; inherited by workers.

Once the command has returned (its files written and closed, its messages printed), the cyclic
garbage collector is switched off and every live object frozen (``gc.freeze``) before the
interpreter shuts down: tearing down the modules of a run (numba, scipy, matplotlib, ~200 000
objects) otherwise triggers full collections that cost ~0.25 s of the ~0.28 s exit of a fig6 run
(measured: 0.28 s -> 0.04 s; ``os._exit`` would give 0.015 s but skips atexit handlers and the
flushing of open files, so it is not used).  Exit code, atexit handlers and output are unchanged.
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from .runner.cli import main  # noqa: E402


def _exit(code: int) -> None:
    """Leave with ``code``: no cyclic garbage collection during the interpreter's teardown."""
    import gc

    gc.disable()
    gc.freeze()
    raise SystemExit(code)


_exit(main())
