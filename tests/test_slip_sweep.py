"""The slip sweep: end to end, physics trends, determinism, backends, resume, bad grids."""

import csv
import math

import pytest

from gimball_env import slip_sweep as sw


def _by(rows, **match):
    out = [r for r in rows if all(r[k] == v for k, v in match.items())]
    assert out, match
    return out


def _same(a, b):
    for k in sw.COLUMNS:
        x, y = a[k], b[k]
        if isinstance(x, float) and math.isnan(x):
            assert isinstance(y, float) and math.isnan(y), k
        else:
            assert x == y, k


@pytest.fixture(scope="module")
def small():
    cells = sw.make_grid([0.05, 0.5], ["point", "patch:2"], ["circle", "brake"], duration=3.0)
    return cells, sw.run_sweep(cells, progress=False)


def test_cli_end_to_end_writes_documented_columns_and_plots(tmp_path):
    rows = sw.main(["--mu", "0.1", "0.4", "--contact", "point", "patch:1", "--manoeuvre", "circle", "onset",
                    "--duration", "1.5", "--out", str(tmp_path), "--no-progress"])  # fmt: skip
    with open(tmp_path / "cells.csv") as f:
        reader = csv.DictReader(f)
        assert reader.fieldnames == sw.COLUMNS
        assert len(list(reader)) == len(rows) == 6  # 2 mu x 2 contacts circle + 2 onset scans
    assert (tmp_path / "settings.json").exists()
    for png in ("slip_vs_mu.png", "onset_map.png", "onset_speed.png"):
        assert (tmp_path / png).stat().st_size > 1000


def test_slip_rises_as_friction_falls(small):
    """Braking at 4 rad/s^2 needs 0.09 g of friction: mu = 0.05 slides, mu = 0.5 holds."""
    _, rows = small
    for contact in ("point", "patch"):
        lo = _by(rows, manoeuvre="brake", contact_model=contact, mu=0.05)[0]
        hi = _by(rows, manoeuvre="brake", contact_model=contact, mu=0.5)[0]
        assert lo["slip_fraction"] > 0.05 and hi["slip_fraction"] == 0.0
        assert lo["slip_max"] > 100 * hi["slip_max"]


def test_patch_suppresses_spin_slip(small):
    """Point contact precesses dynamically (spin ~ omega (sin - k)); a 2 mm patch at
    mu = 0.5 holds the kinematic path: its spin slip is >100x smaller."""
    _, rows = small
    point = _by(rows, manoeuvre="circle", contact_model="point", mu=0.5)[0]
    patch = _by(rows, manoeuvre="circle", contact_model="patch", mu=0.5)[0]
    assert patch["spin_slip_mean"] * 100 < point["spin_slip_mean"]
    assert abs(patch["radius_err_kinematic"]) < 1e-3 and abs(point["radius_err_dynamic"]) < 1e-3


def test_onset_diameter_and_speed_agree_with_predictions():
    """Onset scan within 2 % of the elliptic boundary (scan spacing ~1 %); speed ramp
    onset within 5 % of the speed at which (29-31) reaches mu (measured 0.1 %).
    mu = 0.07 guards the solver warm start across rollout chunks (a cold start
    moved its onset by 2.4 %)."""
    cells = sw.make_grid([0.07, 0.2, 0.8], ["patch:20"], ["onset", "ramp"], duration=8.0)
    rows = sw.run_sweep(cells, progress=False)
    for r in _by(rows, manoeuvre="onset"):
        assert r["onset_d_mm"] == pytest.approx(r["pred_d_elliptic_mm"], rel=0.02)
        assert r["pred_d_linear_mm"] > r["onset_d_mm"]
    ramp = _by(rows, manoeuvre="ramp", mu=0.2)[0]
    assert ramp["onset_speed"] == pytest.approx(ramp["pred_onset_speed"], rel=0.05)


def test_same_seed_identical_and_backends_agree(small):
    cells, rows = small
    again = sw.run_sweep(cells, progress=False)
    proc = sw.run_sweep(cells, backend="rollout", workers=2, progress=False)
    for a, b, c in zip(rows, again, proc):
        _same(a, b)
        _same(a, c)


def test_ray_backend_matches_local(small):
    ray = pytest.importorskip("ray")
    cells, rows = small
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, ignore_reinit_error=True)
    try:
        remote = sw.run_sweep(cells[:4], backend="ray", workers=2, progress=False)
    finally:
        ray.shutdown()
    for a, b in zip(rows[:4], remote):
        _same(a, b)


def test_resume_skips_finished_cells(tmp_path, monkeypatch):
    # in-process backend, so that the counting stand-in for run_cells is the one called
    args = ["--mu", "0.2", "--contact", "point", "--manoeuvre", "circle", "--duration", "1", "--out", str(tmp_path),
            "--no-progress", "--no-plots", "--backend", "rollout"]  # fmt: skip
    sw.main(args)
    calls = []
    real = sw.run_cells
    monkeypatch.setattr(sw, "run_cells", lambda cells, nthread=1: calls.append(len(cells)) or real(cells, nthread))
    rows = sw.main(args + ["--resume"])
    assert calls == [] and len(rows) == 1
    sw.main(["--mu", "0.2", "0.4"] + args[2:] + ["--resume"])  # one new cell
    assert calls == [1]
    assert len(sw.read_csv(tmp_path / "cells.csv")) == 2


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"mus": [0.0]}, "mu"),
        ({"mus": [-0.2]}, "mu"),
        ({"mus": [float("nan")]}, "mu"),
        ({"mus": []}, "mu"),
        ({"contacts": []}, "contact"),
        ({"manoeuvres": []}, "manoeuvre"),
        ({"manoeuvres": ["spiral"]}, "manoeuvre"),
        ({"contacts": ["patch:-1"]}, "contact"),
        ({"contacts": ["wheel"]}, "contact"),
        ({"manoeuvres": ["policy"]}, "policy"),
    ],
)
def test_invalid_grids_raise(kwargs, match):
    grid = {"mus": [0.2], "contacts": ["point"], "manoeuvres": ["circle"], **kwargs}
    with pytest.raises(ValueError, match=match):
        sw.make_grid(grid["mus"], grid["contacts"], grid["manoeuvres"])


def test_policy_manoeuvre_runs_the_env(tmp_path):
    """A policy cell runs GimBall-v0 episodes; the model-based controller does not
    slip at mu = 0.5 and stays on the path."""
    cells = sw.make_grid([0.5], ["point"], ["policy"], policy="model-based", duration=3.0)
    (row,) = sw.run_sweep(cells, progress=False)
    assert row["manoeuvre"] == "policy" and row["left_path"] is False
    assert row["slip_fraction"] == 0.0 and row["slip_max"] < 0.005
