"""python -m ringchain_ida -> the command line (ringchain_ida.runner.cli).

BLAS runs single-threaded unless the caller says otherwise: the solvers' dense work is small (band
LUs, n x ~14 blocks), and a multi-threaded OpenBLAS on a busy machine made fig6 2x slower (measured:
10.2 s against 5.3 s with two other jobs on 2 cores).  Set before numpy loads; inherited by workers.
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from .runner.cli import main  # noqa: E402

raise SystemExit(main())
