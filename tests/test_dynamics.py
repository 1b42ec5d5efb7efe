"""Dynamics (movie) panels: the recorded CVODE trajectory, its frames, the movie files (small N)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from ringchain_ida.experiments import dynamics
from ringchain_ida.experiments.dynamics import frame_times, movie_study, prepare, record
from ringchain_ida.model import geometry, ring_chain
from ringchain_ida.runner import movie, plots
from ringchain_ida.runner.config import ConfigError, load_config, validate
from ringchain_ida.runner.execute import run_config
from ringchain_ida.solvers.steady import SteadySolver

N = 64
SPLIT = ring_chain(N=N, K=64.0, P=0.01)  # exact fold at N = 64: F = 0.114459
NECK = ring_chain(N=128, K=64.0, P=0.01, K_prime=64.0, twist=True)


@pytest.fixture(scope="module")
def solver() -> SteadySolver:
    return SteadySolver()


@pytest.fixture(scope="module")
def split(solver):
    return movie_study(SPLIT, "F", 0.110, 0.118, solver, "quarter", frames=12, ramp_step=0.01)


def test_split_past_the_fold_ends_as_two_circles(split) -> None:
    r = split.results
    assert not r["held_start"] and r["X_start"] > 0.002
    assert r["held_end"] and r["X_end"] == 0.0 and r["status"] == "steady"
    assert [e["kind"] for e in r["events"]] == ["contact"]
    assert 0 < r["t_contact"] < r["t_end"]
    # the held two-cell state: two lattice circles of N/2 particles
    assert r["cell_radius"] == pytest.approx(r["cell_radius_theory"], rel=1e-4)
    assert r["residual_end"] <= 1e-7


def test_frames_are_the_trajectory_at_the_frame_times(split) -> None:
    d = split.plot_data
    t, states, trace = d["times"], d["states"], d["trace"]
    assert states.shape == (12, N, 3) and t[0] == 0.0 and t[-1] == pytest.approx(trace[-1, 0])
    assert np.all(np.diff(t) > 0)
    # X = x_1 is linear in the state: the second pass's interpolated frames match the first pass's trace
    X = np.array([geometry.neck_radius(s) for s in states])
    np.testing.assert_allclose(X, np.interp(t, trace[:, 0], trace[:, 1]), atol=1e-12)
    held = np.array([bool(h) for h in d["held"]])
    t_c = split.results["t_contact"]
    assert not held[t < t_c].any() and held[t > t_c].all()
    X_t = np.interp(t, trace[:, 0], trace[:, 1])
    assert np.all(np.diff(X_t) <= 1e-12), "the neck closes monotonically"
    names = {tb.name for tb in split.tables}
    assert names == {"frames", "trace"}


def test_below_the_fold_relaxes_to_the_steady_state(solver) -> None:
    res = movie_study(SPLIT, "F", 0.100, 0.105, solver, "quarter", frames=5, ramp_step=0.01)
    assert not res.results["held_end"] and res.results["events"] == []
    steady = solver.solve(
        SPLIT.with_(F=0.105),
        res.plot_data["states"][0],
        prepare(SPLIT, "F", 0.1, solver, "quarter", 0.01).problem.constraints,
    )
    assert res.results["X_end"] == pytest.approx(steady.X, rel=1e-5)
    assert res.results["X_end"] < res.results["X_start"]


def test_twisted_neck_closes(solver) -> None:
    res = movie_study(NECK, "phi0", 1.5, 2.5, solver, "quarter", frames=4, ramp_step=0.1)
    assert not res.results["held_start"] and res.results["held_end"]
    assert res.plot_data["model"].kind == "twist" and res.plot_data["states"].shape == (4, 128, 3)
    assert np.abs(res.plot_data["states"][-1][:, 2]).max() > 0.1 * NECK.circle_radius  # a twisted 3D state


def test_t_max_cuts_the_trajectory(solver) -> None:
    st = prepare(SPLIT, "F", 0.110, solver, "quarter", 0.01)
    tr = record(SPLIT.with_(F=0.118), st.r, st.problem.constraints, frames=5, t_max=2.0)
    assert tr.status == "t_max" and tr.times[-1] == pytest.approx(2.0)
    assert not tr.held.any()


def test_frame_spacings() -> None:
    t = np.array([0.0, 1e-3, 0.1, 1.0, 10.0, 100.0])
    s = np.array([0.0, 0.0, 1.0, 1.5, 3.0, 4.0])
    trace = np.column_stack([t, np.zeros_like(t), np.zeros_like(t), np.zeros_like(t), s])
    lin = frame_times(trace, 5, "linear")
    np.testing.assert_allclose(lin, [0, 25, 50, 75, 100])
    geo = frame_times(trace, 5, "geometric")
    assert geo[0] == 0 and geo[1] == pytest.approx(1e-3) and geo[-1] == pytest.approx(100)
    np.testing.assert_allclose(geo[2:] / geo[1:-1], geo[2] / geo[1])
    mot = frame_times(trace, 5, "motion")
    np.testing.assert_allclose(np.diff(np.interp(mot, t, s)), 1.0)
    assert frame_times(trace, 3, "linear", t_max=10.0)[-1] == 10.0
    with pytest.raises(ValueError):
        frame_times(trace, 3, "log")


MOVIE = {
    "name": "mv",
    "model": {"N": N},
    "panels": [
        {
            "id": "split",
            "kind": "movie",
            "parameter": "F",
            "from_value": 0.11,
            "to_value": 0.118,
            "frames": 6,
            "ramp_step": 0.01,
            "snapshots": 3,
        }
    ],
    "expect": [{"quantity": "held_end", "value": 1, "tol": 0, "source": "test"}],
}


def test_movie_panel_schema() -> None:
    c = validate(MOVIE)
    p = c.panels[0]
    assert (p.spacing, p.t_max, p.fps) == ("linear", None, 12)
    for bad, where in [
        ({"frames": 1}, "frames"),
        ({"spacing": "log"}, "spacing"),
        ({"to_value": -1.0}, "panels[0]"),
        ({"parameter": "P"}, "parameter"),
        ({"t_max": 0}, "t_max"),
    ]:
        data = yaml.safe_load(yaml.safe_dump(MOVIE))
        data["panels"][0].update(bad)
        with pytest.raises(ConfigError, match=where.replace("[", r"\[").replace("]", r"\]")):
            validate(data)


@pytest.mark.parametrize("name", ["movie_split", "movie_neck", "movie_escape"])
def test_movie_configs_are_valid(name: str) -> None:
    from pathlib import Path

    c = load_config(Path(__file__).resolve().parent.parent / "configs" / f"{name}.yaml")
    assert c.panels[0].kind == "movie" and c.expect


def test_render_writes_gif_strip_and_npz(tmp_path) -> None:
    c = validate(MOVIE)
    result = run_config(c)
    paths = plots.render(c, result, tmp_path)
    names = sorted(p.name for p in paths)
    expected = ["mv.png", "split.gif", "split.mp4", "split_strip.png", "split_trajectory.npz"]
    assert movie.ffmpeg_available()  # imageio-ffmpeg ships the encoder
    assert names == sorted(expected)
    assert all((tmp_path / n).stat().st_size > 0 for n in names)
    assert (tmp_path / "split.mp4").read_bytes()[4:8] == b"ftyp"  # an MP4 container
    z = np.load(tmp_path / "split_trajectory.npz")
    np.testing.assert_array_equal(z["r"], result.plot_data["split"]["states"])
    assert z["t"].shape == (6,) and str(z["parameter"]) == "F" and str(z["kind"]) == "planar"
    from PIL import Image

    with Image.open(tmp_path / "split.gif") as im:
        assert im.n_frames == 6


def test_membrane_3d_surface_of_revolution() -> None:
    r = geometry.circle(N, 2.0)
    rho, y = movie.meridian(r)
    np.testing.assert_allclose(rho, 2.0 * np.abs(np.cos(np.arctan2(y, rho))), atol=1e-12)
    assert y[0] == pytest.approx(-2.0) and y[-1] == pytest.approx(2.0) and np.all(np.diff(y) > 0)
    import matplotlib.pyplot as plt

    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    artists = movie.membrane_3d(ax, r, meridians=4)
    assert len(artists) == 1 + 3 + 2  # surface, 3 rotated chains, the chain, the forced pair
    xs, zs, ys = artists[-2].get_data_3d()
    np.testing.assert_allclose(np.hypot(xs, zs) ** 2 + ys**2, 4.0)  # the chain lies on the sphere
    plt.close(fig)
    assert dynamics.SPACINGS == ("linear", "geometric", "motion")
