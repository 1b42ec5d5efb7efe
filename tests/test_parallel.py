"""Parameter studies on an executor give the serial run's numbers exactly."""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

from ringchain_ida import SteadySolver, ring_chain
from ringchain_ida.experiments.studies import critical_study


def _rows(executor=None) -> list[dict]:
    m = ring_chain(N=64, K=64, P=0.01)
    res = critical_study(m, "P", [0.005, 0.01, 0.02], "F", SteadySolver(), "quarter", X_points=12,
                         executor=executor)
    return res.results["critical_vs_P"]


def test_process_pool_equals_serial() -> None:
    serial = _rows()
    with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn")) as ex:
        parallel = _rows(ex)
    assert parallel == serial
    assert all(r["upper"] is not None and r["upper"] > r["lower"] for r in serial)


def test_any_executor_interface_works() -> None:
    with ThreadPoolExecutor(max_workers=2) as ex:
        assert _rows(ex) == _rows()
