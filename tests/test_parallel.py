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


def test_a_run_computes_each_critical_row_once(monkeypatch) -> None:
    """Panels of one run share a critical value (``experiments.base.memo``): the fold curve's check against the
    ``critical_vs`` grid reuses the grid's rows, also when an executor computed them; another solver recomputes."""
    from ringchain_ida.experiments import studies

    calls: list[float] = []
    inner = studies._critical_row

    def counted(m, parameter, v, *args):
        calls.append(float(v))
        return inner(m, parameter, v, *args)

    monkeypatch.setattr(studies, "_critical_row", counted)
    m = ring_chain(N=64, K=64, P=0.01)
    solver = SteadySolver()
    with ThreadPoolExecutor(max_workers=2) as ex:
        rows = critical_study(m, "P", [0.005, 0.01], "F", solver, "quarter", X_points=12, executor=ex)
    grid = rows.results["critical_vs_P"]
    assert sorted(calls) == [0.005, 0.01]
    again = studies.critical_point(m, "P", 0.01, "F", solver, "quarter", 12)
    assert sorted(calls) == [0.005, 0.01]  # remembered, not recomputed
    assert {k: v for k, v in again.items() if k != "nulls"} == grid[1]
    again["upper"] = -1.0  # a caller's edit does not reach the stored row
    assert studies.critical_point(m, "P", 0.01, "F", solver, "quarter", 12)["upper"] == grid[1]["upper"]
    studies.critical_point(m, "P", 0.01, "F", SteadySolver(), "quarter", 12)
    assert sorted(calls) == [0.005, 0.01, 0.01]  # a new run (solver) computes its own
