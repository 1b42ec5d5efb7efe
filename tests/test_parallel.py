"""Parameter studies on an executor give the serial run's numbers exactly."""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

from ringchain_ida import SteadySolver, ring_chain
from ringchain_ida.experiments.studies import critical_study


def _rows(executor=None) -> list[dict]:
    m = ring_chain(N=64, K=64, P=0.01)
    res = critical_study(m, "P", [0.005, 0.01, 0.02], "F", SteadySolver(), "quarter", X_points=12, executor=executor)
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


def test_dask_local_cluster_equals_serial(tmp_path) -> None:
    """``--executor dask`` (a LocalCluster on the loopback, 2 workers) gives the serial summary's numbers."""
    import json

    from ringchain_ida.runner.cli import main

    cfg = tmp_path / "c.yaml"
    cfg.write_text(
        "name: dask_demo\nmodel: {N: 64, K: 64, P: 0.01}\n"
        "panels:\n  - {id: crit, kind: critical_vs, parameter: P, values: [0.005, 0.01, 0.02], driven: F,"
        " X_points: 12}\n"
    )
    assert main(["run", str(cfg), "--out", str(tmp_path / "serial"), "--quiet"]) == 0
    assert (
        main(["run", str(cfg), "--out", str(tmp_path / "dask"), "--quiet", "--executor", "dask", "--workers", "2"]) == 0
    )
    a = json.loads((tmp_path / "serial/dask_demo/summary.json").read_text())["results"]
    b = json.loads((tmp_path / "dask/dask_demo/summary.json").read_text())["results"]
    assert a == b and a["critical_vs_P"][0]["upper"] is not None


def test_scheduler_without_dask_is_a_usage_error(tmp_path, capsys) -> None:
    from ringchain_ida.runner.cli import main

    assert main(["run", "configs/fig1.yaml", "--scheduler", "tcp://127.0.0.1:1", "--out", str(tmp_path)]) == 2
    assert "--executor dask" in capsys.readouterr().err
