"""The slip sweep: end to end, physics trends, determinism, backends, resume, bad grids."""

import csv
import math

import numpy as np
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


@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_cli_end_to_end_writes_documented_columns_and_plots(tmp_path):
    rows = sw.main(
        [
            "--mu",
            "0.1",
            "0.4",
            "--contact",
            "point",
            "patch:1",
            "--manoeuvre",
            "circle",
            "onset",
            "--duration",
            "1.5",
            "--out",
            str(tmp_path),
            "--no-progress",
        ]
    )
    with open(tmp_path / "cells.csv") as f:
        reader = csv.DictReader(f)
        assert reader.fieldnames == sw.COLUMNS
        assert len(list(reader)) == len(rows) == 6  # 2 mu x 2 contacts circle + 2 onset scans
    assert (tmp_path / "settings.json").exists()
    for png in ("slip_vs_mu.png", "onset_map.png", "onset_speed.png"):
        assert (tmp_path / png).stat().st_size > 1000
    # the table holds what the sweep computed: the same cells run in-process, number by number
    cells = sw.make_grid([0.1, 0.4], ["point", "patch:1"], ["circle", "onset"], duration=1.5)
    direct = {r["cell"]: r for r in sw.run_sweep(cells, progress=False)}
    stored = sw.read_csv(tmp_path / "cells.csv")
    assert {r["cell"] for r in stored} == set(direct)
    for r in stored:
        for k in (
            "slip_mean",
            "slip_max",
            "spin_slip_mean",
            "friction_usage_max",
            "radius_measured",
            "onset_d_mm",
            "pred_d_elliptic_mm",
        ):
            want = direct[r["cell"]][k]
            got = float(r[k]) if r[k] not in ("", "nan") else math.nan
            assert (math.isnan(want) and math.isnan(got)) or got == pytest.approx(want, rel=1e-12), (r["cell"], k)
    report = (tmp_path / "report.md").read_text()
    for r in stored:
        if r["manoeuvre"] == "onset":  # the report's onset table quotes the measured diameter
            assert f"{float(r['onset_d_mm']):.3f}" in report, r["cell"]


def test_slip_rises_as_friction_falls(small):
    """Braking at 4 rad/s^2 needs 0.09 g of friction: mu = 0.05 slides, mu = 0.5 holds."""
    _, rows = small
    for contact in ("point", "patch"):
        lo = _by(rows, manoeuvre="brake", contact_model=contact, mu=0.05)[0]
        hi = _by(rows, manoeuvre="brake", contact_model=contact, mu=0.5)[0]
        # at mu = 0.05 the 0.09 g brake exceeds the cone, so the shell slides while it
        # brakes (a share of the 3 s run, > 5 %); at mu = 0.5 it never reaches the
        # 5 mm/s slip threshold, and its peak stays at the soft-contact creep floor
        # (measured 1-3e-5 m/s), over 100x below the slide at mu = 0.05 (0.1 m/s)
        assert lo["slip_fraction"] > 0.05 and hi["slip_fraction"] == 0.0
        assert lo["slip_max"] > 100 * hi["slip_max"]


def test_patch_suppresses_spin_slip(small):
    """Point contact precesses dynamically (spin ~ omega (sin - k)); a 2 mm patch at
    mu = 0.5 holds the kinematic path: its spin slip is >100x smaller."""
    _, rows = small
    point = _by(rows, manoeuvre="circle", contact_model="point", mu=0.5)[0]
    patch = _by(rows, manoeuvre="circle", contact_model="patch", mu=0.5)[0]
    # the point spins at omega (sin - k): 0.024 rad/s measured, the 2 mm patch at the
    # creep floor (8e-7 rad/s)
    assert patch["spin_slip_mean"] * 100 < point["spin_slip_mean"]
    # each on its model's radius within 0.1 % (measured 6e-7 relative), 100x below
    # the 17 % between the two models
    assert abs(patch["radius_err_kinematic"]) < 1e-3 and abs(point["radius_err_dynamic"]) < 1e-3


@pytest.mark.slow  # (see docs/testing.md: the tiers)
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
    # a 20 mm patch carries the torsion with room to spare: the far-from-critical
    # offset of every such cell, -0.05 % (below), within 0.5 %
    assert ramp["onset_speed"] == pytest.approx(ramp["pred_onset_speed"], rel=5e-3)


@pytest.fixture(scope="module")
def ramps():
    cells = sw.make_grid([0.07, 0.2], ["point", "patch:2"], ["ramp"], duration=12.0)
    return sw.run_sweep(cells, progress=False)


@pytest.mark.parametrize("mu", [0.07, 0.2])
def test_ramp_onset_speed_point_contact(ramps, mu):
    """Point contact: slip starts where the lateral share (29-31) on the dynamic path
    (k = I0 sin / J) reaches mu.  Measured -0.048 % and -0.046 % (the same offset
    in every far-from-critical cell of docs/slip_sweep/report.md: the slip threshold
    is crossed a step or two before the speed the force balance gives).  0.2 %:
    4x that, while the kinematic gain k = sin(theta) would move the prediction by
    -8 % (1.474 instead of 1.597 m/s at mu = 0.2)."""
    r = _by(ramps, manoeuvre="ramp", contact_model="point", mu=mu)[0]
    assert r["onset_speed"] == pytest.approx(r["pred_onset_speed"], rel=2e-3)
    # the prediction by hand at mu = 0.2: (R omega_dot c)^2 + (k omega^2 R c)^2 = (mu g)^2
    if mu == 0.2:
        R, I0, I, th = 0.226, 0.0633, 1.18 * 0.0633, 0.2
        c, k = math.cos(th), I0 * math.sin(th) / (I * math.cos(th) ** 2 + I0 * math.sin(th) ** 2)
        w = math.sqrt(math.sqrt((0.2 * 9.81) ** 2 - (R * c) ** 2) / (R * k * c))
        assert r["pred_onset_speed"] == pytest.approx(R * w * c, rel=1e-12)


def test_ramp_onset_speed_near_critical_patch(ramps):
    """A 2 mm patch at mu = 0.07 must carry a torsion (27) of 0.93 of its capacity,
    leaving mu sqrt(1 - 0.93^2) = 0.026 for the lateral share: near-critical, where the
    prediction amplifies any error in the torque 6.5-fold (d mu_eff / mu_eff =
    -x^2 / (1 - x^2) dx / x at x = 0.93).  Measured -1.77 % (0.3538 vs 0.3602 m/s,
    docs/slip_sweep/report.md); 2.5 % holds it, while dropping the torsion from the
    budget would predict 0.851 m/s (+136 %).  The same patch at mu = 0.2 (x = 0.33)
    is far from critical and held to the 0.2 % of the point contact (measured -0.051 %)."""
    near = _by(ramps, contact_model="patch", mu=0.07)[0]
    assert near["onset_speed"] == pytest.approx(near["pred_onset_speed"], rel=0.025)
    far = _by(ramps, contact_model="patch", mu=0.2)[0]
    assert far["onset_speed"] == pytest.approx(far["pred_onset_speed"], rel=2e-3)


def test_same_seed_identical_and_backends_agree(small):
    cells, rows = small
    again = sw.run_sweep(cells, progress=False)
    proc = sw.run_sweep(cells, backend="rollout", workers=2, progress=False)
    for a, b, c in zip(rows, again, proc):
        _same(a, b)
        _same(a, c)


@pytest.mark.slow  # (see docs/testing.md: the tiers)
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
    args = [
        "--mu",
        "0.2",
        "--contact",
        "point",
        "--manoeuvre",
        "circle",
        "--duration",
        "1",
        "--out",
        str(tmp_path),
        "--no-progress",
        "--no-plots",
        "--backend",
        "rollout",
    ]
    sw.main(args)
    from gimball_env.slip_sweep import simulate

    calls = []
    real = simulate.run_cells
    monkeypatch.setattr(
        simulate,
        "run_cells",
        lambda cells, nthread=1, policy_rows=None: calls.append(len(cells)) or real(cells, nthread),
    )
    rows = sw.main(args + ["--resume"])
    assert calls == [] and len(rows) == 1
    sw.main(["--mu", "0.2", "0.4"] + args[2:] + ["--resume"])  # one new cell
    assert calls == [1]
    assert len(sw.read_csv(tmp_path / "cells.csv")) == 2


def test_resuming_a_finished_sweep_on_the_process_pool_starts_no_pool(tmp_path, monkeypatch):
    """Every cell recorded: ``--resume --workers 2`` (the process pool) finishes without
    starting a pool. It used to start one and terminate it at once, which can hang for good
    while the workers are still starting (CPython issue 78178: seen as a resume of 75 recorded
    cells waiting 5 minutes on 0.8 s of CPU); here a pool would fail the test."""
    import multiprocessing

    args = [
        "--mu",
        "0.2",
        "--contact",
        "point",
        "--manoeuvre",
        "circle",
        "--duration",
        "1",
        "--out",
        str(tmp_path),
        "--no-progress",
        "--no-plots",
        "--backend",
        "rollout",
    ]
    sw.main(args)

    def no_pool(*a, **k):
        raise AssertionError("a process pool was started for a sweep with nothing left to run")

    monkeypatch.setattr(multiprocessing.context.BaseContext, "Pool", no_pool)
    rows = sw.main(args[:-2] + ["--backend", "process", "--workers", "2", "--resume"])
    assert len(rows) == 1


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


def test_policy_manoeuvre_runs_the_env():
    """A policy cell runs GimBall-v0 episodes and records what the policy did.  The
    model-based controller at mu = 0.5 follows the path: in 3 s from rest towards
    0.5 m/s it covers 0.77 m along it (measured) with 0.3 cm mean cross-track, and
    does not slip (its peak below the 5 mm/s threshold, SLIP_SPEED_THRESHOLD).
    The zero-action policy, which also neither slips nor leaves the path, is told
    apart by the progress: it stays at the start."""
    from agents.sweep import policy_rows

    cells = sw.make_grid([0.5], ["point"], ["policy"], policy="model-based", duration=3.0)
    (row,) = sw.run_sweep(cells, progress=False, policy_rows=policy_rows)
    assert row["manoeuvre"] == "policy" and row["left_path"] is False
    assert row["slip_fraction"] == 0.0 and row["slip_max"] < 0.005
    # > 0.5 m: two thirds of the measured distance, 10x what the zero policy's drift
    # could give; 3 cm mean cross-track is 10x the measured, a tracker's bound
    assert row["progress_m"] > 0.5 and row["cross_track_mean"] < 0.03
    (zero,) = sw.run_sweep(
        sw.make_grid([0.5], ["point"], ["policy"], policy="zero", duration=3.0), progress=False, policy_rows=policy_rows
    )
    assert zero["progress_m"] < 0.05 and zero["slip_max"] < 0.005 and zero["left_path"] is False


# -- the results store: crash-safe, resumable, refusing what it must -------------------------

import signal  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

GRID = [
    "--mu",
    "0.1",
    "0.4",
    "--contact",
    "point",
    "patch:1",
    "--manoeuvre",
    "circle",
    "brake",
    "ramp",
    "--duration",
    "6",
    "--batch",
    "2",
    "--workers",
    "2",
    "--no-progress",
    "--no-plots",
]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The table of an uninterrupted run of GRID."""
    out = tmp_path_factory.mktemp("reference")
    sw.main([*GRID, "--out", str(out)])
    return (out / "cells.csv").read_bytes()


def _sweep_process(out, *extra):
    cmd = [sys.executable, "-m", "gimball_env.slip_sweep", *GRID, "--out", str(out), *extra]
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _data_rows(path):
    return max(len(path.read_text().splitlines()) - 1, 0) if path.exists() else 0


def test_resume_after_sigkill_gives_the_uninterrupted_table(tmp_path, reference):
    csv_path = tmp_path / "cells.csv"
    proc = _sweep_process(tmp_path, "--batch", "1")
    t0 = time.time()
    while _data_rows(csv_path) < 2 and time.time() - t0 < 60:  # the first batch is recorded
        time.sleep(0.005)
    proc.kill()  # SIGKILL: no handler runs
    proc.wait()
    recorded = _data_rows(csv_path)
    assert 2 <= recorded < 12, recorded  # killed mid-run, with finished cells on disk
    sw.main([*GRID, "--out", str(tmp_path), "--resume"])
    assert csv_path.read_bytes() == reference


@pytest.mark.parametrize("cut", ["last characters", "half the last line", "a middle line"])
def test_resume_after_a_damaged_table_gives_the_uninterrupted_table(tmp_path, reference, cut, capsys):
    csv_path = tmp_path / "cells.csv"
    lines = reference.decode().splitlines(keepends=True)
    if cut == "last characters":  # e.g. a copy cut short: the row still parses, its value is wrong
        damaged = "".join(lines)[:-4]
    elif cut == "half the last line":
        damaged = "".join(lines[:-1]) + lines[-1][: len(lines[-1]) // 2]
    else:  # a hand edit of one value in the middle of the table
        fields = lines[4].split(",")
        fields[sw.COLUMNS.index("slip_max")] += "7"
        damaged = "".join(lines[:4]) + ",".join(fields) + "".join(lines[5:])
    csv_path.write_text(damaged)
    import json

    from gimball_env.slip_sweep import cli, store

    settings = store.result_settings(cli.build_parser().parse_args([*GRID, "--out", "x"]))
    (tmp_path / "settings.json").write_text(json.dumps({"results": settings}))
    sw.main([*GRID, "--out", str(tmp_path), "--resume"])
    assert "damaged rows" in capsys.readouterr().err
    assert csv_path.read_bytes() == reference


@pytest.fixture
def _refused(refused):
    return lambda argv: refused(sw.main, argv, "python -m gimball_env.slip_sweep")


def test_resume_with_other_settings_is_refused(tmp_path, _refused):
    args = [
        "--mu",
        "0.2",
        "--contact",
        "point",
        "--manoeuvre",
        "circle",
        "--duration",
        "1",
        "--out",
        str(tmp_path),
        "--no-progress",
        "--no-plots",
        "--backend",
        "rollout",
    ]
    sw.main(args)
    before = (tmp_path / "cells.csv").read_bytes()
    err = _refused([*args[:6], "--duration", "5", *args[8:], "--resume"])
    assert "duration: 1.0 in settings.json, 5.0 now" in err
    err = _refused([*args, "--theta", "0.3", "--resume"])
    assert "theta: 0.2" in err
    assert "exists: pass --resume" in _refused(args)  # a fresh run does not overwrite finished work
    assert (tmp_path / "cells.csv").read_bytes() == before


@pytest.mark.parametrize(
    "bad, name",
    [
        (["--duration", "0"], "duration"),
        (["--duration", "-1"], "duration"),
        (["--duration", "nan"], "duration"),
        (["--duration", "1e9"], "duration"),
        (["--omega-dot", "0"], "omega_dot"),
        (["--omega-end", "-1"], "omega_end"),
        (["--theta", "2"], "theta"),
        (["--brake-decel", "0"], "brake_decel"),
        (["--mu", "inf"], "mu"),
        (["--seeds", "-1"], "seed"),
        (["--contact", "patch:abc"], "contact"),
        (["--workers", "0"], "workers"),
        (["--manoeuvre", "brake", "--duration", "1.5"], "duration must cover the brake"),
        (["--manoeuvre", "policy"], "policy"),
        (["--manoeuvre", "policy", "--policy", "model-based"], "agents package"),
    ],
)
def test_every_setting_is_validated_before_anything_runs(tmp_path, _refused, bad, name):
    base = {"--mu": ["0.2"], "--contact": ["point"], "--manoeuvre": ["circle"]}
    for i in range(0, len(bad), 2):
        base[bad[i]] = [bad[i + 1]]
    argv = [x for k, v in base.items() for x in (k, *v)] + [
        a for a in bad if a not in base and a not in sum(base.values(), [])
    ]
    err = _refused([*argv, "--out", str(tmp_path / "o"), "--no-progress"])
    assert name in err
    assert not (tmp_path / "o").exists()  # nothing written


def _children(pid):
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def _alive(pid):
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc to find the workers")
def test_sigterm_stops_the_worker_pool(tmp_path):
    proc = _sweep_process(tmp_path, "--duration", "60")  # long enough to be stopped mid-run
    t0 = time.time()
    workers = []
    while len(workers) < 2 and time.time() - t0 < 60:
        time.sleep(0.02)
        workers = _children(proc.pid)
    assert len(workers) >= 2
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM
    assert "rerun with --resume" in err and "Traceback" not in err
    time.sleep(0.5)
    assert [p for p in workers if _alive(p)] == []


def test_policy_sweep_reports_and_plots_its_episodes(tmp_path, monkeypatch):
    from gimball_env.slip_sweep import reporting as rp

    empty = []
    real = rp._nothing
    monkeypatch.setattr(rp, "_nothing", lambda ax, what: empty.append(what) or real(ax, what))
    from agents import sweep

    sweep.main(
        [
            "--mu",
            "0.05",
            "0.5",
            "--contact",
            "point",
            "--manoeuvre",
            "policy",
            "--policy",
            "model-based",
            "--duration",
            "2",
            "--out",
            str(tmp_path),
            "--no-progress",
            "--backend",
            "rollout",
        ]
    )
    text = (tmp_path / "report.md").read_text()
    assert "## Policy episodes" in text
    assert "| point | 0.05 | 0 |" in text and "| point | 0.5 | 0 |" in text
    # the slip figure has its policy panel; the onset figures say there is nothing to show
    assert empty == ["patch circle or onset cells", "ramp cells"]


def test_report_says_where_slid_patch_circles_end():
    """A 1 mm patch at mu = 0.1 slides while accelerating (eq. 27 needs more torque than it
    carries) and then rolls on the kinematic radius: the report says so, from the rows."""
    rows = sw.run_sweep(sw.make_grid([0.1], ["patch:1"], ["circle"], duration=3.0), progress=False)
    assert rows[0]["friction_usage_max"] >= sw.USAGE_SLIP
    from gimball_env.slip_sweep import store

    text = sw.report([{k: store._text(v) for k, v in r.items()} for r in rows])
    assert "1 ends on the kinematic radius" in text and "between the two models" not in text


def test_a_full_disk_keeps_the_recorded_cells_and_resume_completes(tmp_path, reference, monkeypatch, capsys):
    """The third write of the table fails (ENOSPC): exit status 1, one line, the table on
    disk is the last complete one (two batches), and --resume finishes it."""
    from gimball_env.slip_sweep import store

    real, calls = store.write_table, []

    def failing(path, rows):
        calls.append(len(rows))
        if len(calls) == 3:
            raise OSError(28, "No space left on device")
        real(path, rows)

    monkeypatch.setattr(store, "write_table", failing)
    with pytest.raises(SystemExit) as e:
        sw.main([*GRID, "--out", str(tmp_path)])
    assert e.value.code == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "No space left on device" in err[0] and "kept" in err[0]
    assert _data_rows(tmp_path / "cells.csv") == 2  # the header write, then one batch of 2
    monkeypatch.setattr(store, "write_table", real)
    sw.main([*GRID, "--out", str(tmp_path), "--resume"])
    assert (tmp_path / "cells.csv").read_bytes() == reference


def test_the_sweeps_slip_speed_is_slipmeters_on_the_same_rig_states():
    """Step by step and absolute: the sweep's per-step slip (from the rig's joint velocities)
    equals SlipMeter's (MuJoCo's mj_objectVelocity of the shell) on the states of a braking
    rollout at mu = 0.05, which slides; and the cell's slip_mean / slip_max are their mean / max."""
    import mujoco

    from gimball_env.contact import SlipMeter
    from gimball_env.rig import RigConfig, drive_commands, settle
    from gimball_env.slip_sweep import simulate

    cell = sw.Cell(0.05, "point", "brake", duration=3.0)
    ((m, theta, omega_dot, contact),) = simulate._rig_models(cell)
    d = mujoco.MjData(m)
    q0 = settle(m, d)
    t, w, wd, angle = simulate._omega_profile(cell, theta, omega_dot)
    ctrl = drive_commands(m, theta, RigConfig().drive_kv, q0 + angle, w, wd)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    s0 = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, s0, spec)
    states, _ = mujoco.rollout.rollout(m, mujoco.MjData(m), s0, ctrl[None])
    states = states[0]
    nq, nv = m.nq, m.nv
    dofs = tuple(int(m.joint(n).dofadr[0]) for n in ("x", "y", "yaw", "spin"))
    qv = states[:, 1 + nq : 1 + nq + nv]
    yaw = states[:, 1 + int(m.joint("yaw").qposadr[0])]
    ours, _ = simulate.rig_shell_slip(qv, yaw, theta, dofs, m.geom_size[m.geom("shell").id, 0])
    meter = SlipMeter(m)
    theirs = []
    for s in states:
        mujoco.mj_setState(m, d, s, spec)
        mujoco.mj_forward(m, d)
        theirs.append(meter(d).slip_speed)
    theirs = np.array(theirs)
    assert theirs.max() > 0.05  # it slides (braking at 4 rad/s^2 needs 0.09 g > mu g)
    # 1e-12 m/s: the same slip formula on two computations of the shell's velocity (joint
    # velocities here, MuJoCo's body velocity there), which agree to rounding
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12)
    (row,) = sw.run_cells([cell])
    assert row["slip_mean"] == pytest.approx(theirs.mean(), rel=1e-9)
    assert row["slip_max"] == pytest.approx(theirs.max(), rel=1e-9)


def test_resume_refuses_a_policy_retrained_at_the_same_path(tmp_path, refused):
    """A policy sweep records a digest of the model it ran: the same path holding another
    model is refused on --resume instead of mixing the two models' rows."""
    import shutil

    from agents.load import agent_path

    agent = tmp_path / "agent"
    shutil.copytree(agent_path("ppo_point_mu0.2"), agent)
    args = [
        "--mu",
        "0.5",
        "--contact",
        "point",
        "--manoeuvre",
        "policy",
        "--policy",
        str(agent),
        "--duration",
        "0.5",
        "--out",
        str(tmp_path / "out"),
        "--no-progress",
        "--no-plots",
        "--backend",
        "rollout",
    ]
    from agents import sweep

    sweep.main(args)
    shutil.copy(agent_path("ppo_patch_mu0.2") / "ppo" / "GimBall-v0.zip", agent / "ppo" / "GimBall-v0.zip")
    err = refused(sweep.main, [*args, "--resume"], "python -m agents.sweep")
    assert "policy_sha256" in err


def test_length_groups_by_hand():
    """Runs within 20 % of a group's longest share it; the rest start new groups."""
    from gimball_env.slip_sweep.simulate import length_groups

    assert length_groups([100, 95, 50, 81, 79]) == [[0, 1, 3], [4], [2]]
    assert length_groups([100, 95, 50, 81, 79], waste=1.0) == [[0, 1, 2, 3, 4]]
    assert length_groups([7, 7, 7], waste=0.0) == [[0, 1, 2]]
    assert length_groups([]) == []


@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_a_mixed_batch_gives_the_rows_of_its_parts():
    """Onset scans (1.05 s runs) batched with 3 s circles: grouped by length, each row is
    what the manoeuvre gives alone, bit for bit, final speed and yaw rate included."""
    mixed = sw.run_sweep(
        sw.make_grid([0.2], ["patch:2", "point"], ["circle", "onset"], duration=3.0), backend="rollout", progress=False
    )
    alone = {
        r["cell"]: r
        for m in ("circle", "onset")
        for r in sw.run_sweep(
            sw.make_grid([0.2], ["patch:2", "point"], [m], duration=3.0), backend="rollout", progress=False
        )
    }
    assert len(mixed) == len(alone) == 3  # two circles, one onset scan (a point contact has none)
    for r in mixed:
        _same(r, alone[r["cell"]])


# -- onto ice: a floor whose friction changes under the rig ---------------------------------

ICE = {
    "duration": 6.0,
    "omega_end": 3.0,
    "omega_dot": 2.0,
}  # 0.6 m/s at lean 0.2: the ice turn needs a share of 0.034-0.040


def test_ice_stepping_is_rollouts_when_the_ice_is_the_floor():
    """The ice cells step in Python (rollout keeps a model's friction fixed). With ice as
    grippy as the floor, an ice_brake cell is the brake cell: every statistic equal to 1e-8
    relative (rollout re-estimates the warm start at its chunk boundaries from the last two
    velocities, exact under Euler up to rounding; the torsion solve of the patch amplifies
    that rounding most, to 1.2e-9 measured)."""
    for contact in ("point", "patch:2"):
        plain, ice = sw.run_cells(sw.make_grid([0.2], [contact], ["brake", "ice_brake"], ice_mu=0.2, duration=6.0))
        assert ice["ice_time"] > 3.0  # (it did run onto the ice)
        for k in ("slip_mean", "slip_max", "spin_slip_mean", "spin_slip_max", "friction_usage_max", "slip_fraction"):
            assert ice[k] == pytest.approx(plain[k], rel=1e-8, abs=1e-15), (contact, k)


@pytest.mark.parametrize("manoeuvre", ["ice_brake", "ice_turn"])
@pytest.mark.parametrize("contact", ["point", "patch:2"])
def test_onto_ice_slides_where_the_analytic_share_exceeds_the_ice_and_not_before(manoeuvre, contact):
    """Rolling from a mu = 0.3 floor onto ice with 0.9x, then 1.1x, the friction share the
    analytic path needs there (29-31): it slides on the first, not on the second (on the
    patch the ice must also carry the brake's torque (27): there 1.1x the lateral share still
    slides, as the elliptic cone predicts); it never slides on the floor before the ice;
    it reaches the ice where the closed-form path (22-25) puts its edge, within 2 rig steps
    (0.5 ms: the rig follows the closed form to 0.05 mm); and the first slip on the ice comes
    within 2 rig steps of the predicted time (the brake's start for ice_brake, the entry
    for ice_turn)."""
    need = sw.run_cells(sw.make_grid([0.3], [contact], [manoeuvre], ice_mu=0.05, **ICE))[0]["pred_ice_mu_a"]
    step = 2.5e-4
    for factor in (0.9, 1.1):
        (row,) = sw.run_cells(sw.make_grid([0.3], [contact], [manoeuvre], ice_mu=need * factor, **ICE))
        assert abs(row["ice_entry_time"] - row["pred_ice_entry_time"]) <= 2 * step
        slid = row["ice_slip_fraction"] > 0
        assert slid == row["pred_ice_slip"], (factor, row["pred_ice_slip"], row["ice_slip_fraction"])
        if factor == 0.9:
            assert slid  # below the share the path needs: it must slide
        if slid:
            assert abs(row["ice_first_slip_time"] - row["pred_ice_slip_time"]) <= 2 * step
            assert row["first_slip_time"] >= row["ice_entry_time"]  # not on the floor before it
        else:
            assert math.isnan(row["first_slip_time"])  # no slip anywhere
        # and the contact point really slides (its velocity, not the force on the cone): 3-67 mm/s
        # mean on the ice where it slides (measured), <= 0.1 mm/s (the soft contact's creep) where
        # it holds, laterally -- the patch's brake saturates its torsion, which does not show here
        if manoeuvre == "ice_turn" or contact == "point":
            assert (row["ice_slip_mean"] > 1e-3) == row["pred_ice_slip"], row["ice_slip_mean"]


def test_ice_manoeuvres_are_validated():
    with pytest.raises(ValueError, match="needs ice_mu"):
        sw.Cell(0.2, "point", "ice_brake")
    for bad in (0.0, -0.1, float("nan"), 20.0):
        with pytest.raises(ValueError, match="ice_mu"):
            sw.Cell(0.2, "point", "ice_turn", ice_mu=bad)
    with pytest.raises(ValueError, match="duration must cover the ice turn"):
        sw.Cell(0.2, "point", "ice_turn", ice_mu=0.02, duration=2.0)
    with pytest.raises(ValueError, match="duration must cover the brake"):
        sw.Cell(0.2, "point", "ice_brake", ice_mu=0.02, duration=2.0)
    # ice_mu does not change another manoeuvre's cell: its key is the same with or without it
    assert sw.Cell(0.2, "point", "circle", ice_mu=0.02).key == sw.Cell(0.2, "point", "circle").key
    with pytest.warns(UserWarning, match="torsion floor"):  # a patch whose ice torsion MuJoCo refuses is dropped
        cells = sw.make_grid([0.2], ["point", "patch:0.5"], ["ice_brake"], ice_mu=0.02)
    assert [c.contact for c in cells] == ["point"]


def test_ice_sweep_cli_reports_prediction_beside_measurement(tmp_path, refused):
    sw.main(
        [
            "--mu",
            "0.3",
            "--contact",
            "point",
            "--manoeuvre",
            "ice_brake",
            "ice_turn",
            "--ice-mu",
            "0.02",
            "--omega-end",
            "3",
            "--omega-dot",
            "2",
            "--duration",
            "6",
            "--out",
            str(tmp_path),
            "--no-progress",
            "--no-plots",
            "--backend",
            "rollout",
        ]
    )
    text = (tmp_path / "report.md").read_text()
    assert "## Onto ice" in text and "2 of 2 ice cells agree with the prediction" in text
    rows = {r["manoeuvre"]: r for r in csv.DictReader(open(tmp_path / "cells.csv"))}
    assert rows["ice_brake"]["pred_ice_slip"] == "True" and float(rows["ice_brake"]["ice_slip_fraction"]) > 0
    err = refused(
        sw.main,
        ["--manoeuvre", "ice_brake", "--ice-mu", "0", "--out", str(tmp_path / "o"), "--no-progress"],
        "python -m gimball_env.slip_sweep",
    )
    assert "ice_mu" in err and not (tmp_path / "o").exists()
    err = refused(
        sw.main,
        ["--manoeuvre", "circle", "--ice-mu", "-1", "--out", str(tmp_path / "o"), "--no-progress"],
        "python -m gimball_env.slip_sweep",
    )
    assert "ice_mu" in err and not (tmp_path / "o").exists()  # (refused though no ice manoeuvre runs)


def test_a_policy_episode_reports_its_slip_on_friction_zones(monkeypatch):
    """A policy whose task has friction zones gets the ice columns from the env's own
    info["friction_zone"], counted here independently over the same episode."""
    import gymnasium as gym

    from agents import evaluate as ev

    zones = [(0.0, 0.0, 0.6, 0.03), (3.0, 0.0, 0.4, 0.05)]
    policy = ev.ConstantPolicy("zero")
    policy.task, policy.env_id = {"friction_zones": zones}, "GimBall-v0"
    monkeypatch.setattr(ev, "make_policy", lambda spec, *a, **k: policy)
    from agents.sweep import policy_rows

    (row,) = sw.run_cells(
        sw.make_grid([0.5], ["point"], ["policy"], policy="zero", duration=2.0), policy_rows=policy_rows
    )
    env = gym.make("GimBall-v0", friction_zones=zones, friction=0.5, contact_model="point")
    env.reset(seed=0)
    on = [env.step([0.0, 0.0])[4]["friction_zone"] >= 0 for _ in range(40)]
    dt = env.unwrapped.dt
    assert row["ice_time"] == pytest.approx(sum(on) * dt) and row["ice_time"] > 0
    assert row["ice_entry_time"] == pytest.approx((on.index(True) + 1) * dt)
    assert row["ice_slip_fraction"] == 0.0  # the zero policy stands still on the ice


def test_policy_cells_played_side_by_side_equal_each_cell_alone():
    """A policy's cells on one floor play their seeds in one batch (agents.rollout.play): each
    row equals that cell run alone, to the bit (an episode filed under another seed, or a
    batch that leaks between its envs, would differ: the two seeds' rows differ), and it is
    the one-env loop's episode (n_envs=1, SB3's DummyVecEnv) scored by the same rule."""
    from agents.evaluate import make_policy, policy_env_id
    from agents.rollout import play
    from agents.sweep import policy_rows
    from gimball_env.slip_sweep.simulate import policy_row

    cells = sw.make_grid([0.2], ["patch:10"], ["policy"], seeds=(0, 3), policy="agents/ppo_robust", duration=2.0)
    together = sw.run_cells(cells, policy_rows=policy_rows)
    alone = [sw.run_cells([c], policy_rows=policy_rows)[0] for c in cells]
    assert together == alone
    assert together[0]["slip_mean"] != together[1]["slip_mean"]
    policy = make_policy("agents/ppo_robust")
    task = dict(policy.task, contact_model="patch", friction=0.2, patch_diameter=0.01, max_episode_seconds=2.0)
    (ep,) = play(policy, policy_env_id(policy), task, [3], n_envs=1)
    assert ep.steps == 40  # 2 s of 0.05 s steps: the cell's duration
    assert policy_row(cells[1], ep) == together[1]


def test_policy_cells_are_the_agents_packages_and_refused_without_it(tmp_path, refused):
    """gimball_env sits below the agents (the import-linter contracts): its sweep runs policy
    cells only when given the agents' runner. Without one they are refused before any worker
    starts or anything is written; python -m agents.sweep checks the policy itself first."""
    from agents import sweep

    cells = sw.make_grid([0.5], ["point"], ["policy"], policy="zero", duration=1.0)
    with pytest.raises(ValueError, match="policy runner"):
        sw.run_sweep(cells, progress=False)
    with pytest.raises(ValueError, match="policy runner"):
        sw.run_cells(cells)
    out = tmp_path / "o"
    args = ["--mu", "0.5", "--contact", "point", "--manoeuvre", "policy", "--out", str(out), "--no-progress"]
    assert "nope" in refused(sweep.main, [*args, "--policy", "nope/"], "python -m agents.sweep")
    assert "agents.sweep" in refused(sw.main, [*args, "--policy", "zero"], "python -m gimball_env.slip_sweep")
    assert not out.exists()
