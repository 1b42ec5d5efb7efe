"""The one exception every solver stage raises on failure."""

from __future__ import annotations


class SolverError(RuntimeError):
    """A SUNDIALS stage failed: ``stage`` (relax/polish), the ``flag`` and its meaning."""

    def __init__(self, stage: str, flag: int | None, meaning: str) -> None:
        self.stage, self.flag, self.meaning = stage, flag, meaning
        code = "" if flag is None else f" (flag {flag})"
        super().__init__(f"{stage} failed{code}: {meaning}")
