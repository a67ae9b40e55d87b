"""train.py: runs, resume, stops and saves; CI-sized (a few hundred PPO steps each)."""

import importlib.util
import math
import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

import train
from agents import evaluate as ev
from agents.cli import parse_kv

REPO = Path(train.__file__).resolve().parent
SMALL = {
    "GimBall-v0": {
        "n_envs": 2,
        "n_timesteps": 512,
        "policy": "MlpPolicy",
        "normalize": "dict(norm_obs=True, norm_reward=True)",
        "n_steps": 128,
        "batch_size": 64,
        "n_epochs": 1,
        "learning_rate": "lin_3e-4",
        "policy_kwargs": "dict(net_arch=[16, 16], activation_fn=nn.Tanh)",
    }
}
QUIET = ["--no-progress", "--eval-freq", "0"]


@pytest.fixture
def hp(tmp_path):
    p = tmp_path / "hp.yml"
    p.write_text(yaml.safe_dump(SMALL))
    return p


def _runs(log):
    base = log / "ppo"
    return sorted(p.name for p in base.iterdir()) if base.exists() else []


@pytest.fixture
def _usage_error(refused):
    """train.py refuses: exit status 2 and one line on stderr naming the problem."""
    return lambda argv: refused(train.main, argv, "train.py")


@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_train_save_reload_with_statistics_and_evaluate(tmp_path, hp):
    run = train.main(
        [
            "--hyperparams",
            str(hp),
            "--log-dir",
            str(tmp_path / "runs"),
            "--timesteps",
            "1024",
            "--eval-freq",
            "512",
            "--eval-episodes",
            "1",
            "--checkpoint-freq",
            "512",
            "--no-progress",
            "--env-kwargs",
            "path=circle",
            "friction=0.3",
        ]
    )
    assert run == tmp_path / "runs" / "ppo" / "GimBall-v0_1"
    for f in (
        "GimBall-v0.zip",
        "GimBall-v0/vecnormalize.pkl",
        "GimBall-v0/config.yml",
        "GimBall-v0/args.yml",
        "best_model.zip",
        "vecnormalize_best.pkl",
        "config.yml",
        "rl_model_512_steps.zip",
        "rl_model_vecnormalize_512_steps.pkl",
    ):  # the zoo's layout, and this project's config
        assert (run / f).exists(), f
    assert not list(run.rglob(".*.tmp"))  # every atomic write renamed into place
    config = yaml.safe_load((run / "config.yml").read_text())
    assert config["env_kwargs"] == {"path": "circle", "friction": 0.3}
    # the hyperparameters as used: --timesteps replaces the YAML's n_timesteps, schedules and
    # policy kwargs resolved (SB3's own defaults included)
    assert config["hyperparams"]["n_timesteps"] == 1024 == config["total_timesteps"]
    resolved = config["ppo_resolved"]
    assert resolved["learning_rate"].startswith("linear from 0.0003")
    assert resolved["policy_kwargs"] == {"net_arch": [16, 16], "activation_fn": "torch.nn.modules.activation.Tanh"}
    assert resolved["gae_lambda"] == 0.95 and resolved["normalize"]["norm_obs"] is True
    summary = yaml.safe_load((run / "train_summary.yml").read_text())
    assert summary["timesteps"] == 1024 and summary["interrupted"] is False
    with open(run / "GimBall-v0" / "vecnormalize.pkl", "rb") as f:
        vn = pickle.load(f)
    assert vn.obs_rms.count > 1000  # statistics were accumulated and saved
    policy = ev.SB3Policy(run)
    assert policy.obs_rms is not None and policy.stats == run / "vecnormalize_best.pkl"
    np.testing.assert_allclose(policy.obs_rms.mean, pickle.load(open(run / "vecnormalize_best.pkl", "rb")).obs_rms.mean)
    row, eps = ev.run_episodes(policy, {"path": "circle", "max_episode_steps": 50}, episodes=1)
    assert eps[0]["steps"] == 50 and np.isfinite(row.return_mean)
    # the policy's task is its run's env kwargs less the evaluation grid's (contact, friction, path)
    assert policy.task == {}
    with pytest.raises(ValueError, match="observe_friction"):
        ev.run_episodes(policy, {"path": "circle", "observe_friction": True, "max_episode_steps": 5}, episodes=1)


@pytest.fixture
def patch_run(tmp_path, hp):
    """A finished run on a non-default task: patch contact, mu = 0.1, 3 envs, 768 steps."""
    log = tmp_path / "runs"
    run = train.main(
        [
            "--hyperparams",
            str(hp),
            "--log-dir",
            str(log),
            "--timesteps",
            "768",
            "--n-envs",
            "3",
            "--checkpoint-freq",
            "384",
            "--seed",
            "5",
            *QUIET,
            "--env-kwargs",
            "contact_model=patch",
            "friction=0.1",
            "path=circle",
        ]
    )
    return log, run


def test_resume_continues_the_same_run(patch_run):
    """With no other flag, --resume RUN continues on the run's env kwargs, n_envs and
    hyperparameters (not the YAML's defaults) from its statistics, to a new total."""
    log, run = patch_run
    ckpt = run / "rl_model_384_steps.zip"
    run2 = train.main(["--log-dir", str(log), "--resume", str(ckpt), "--timesteps", "1536", *QUIET])
    cfg = yaml.safe_load((run2 / "config.yml").read_text())
    assert cfg["env_kwargs"] == {"contact_model": "patch", "friction": 0.1, "path": "circle"}
    assert cfg["n_envs"] == 3 and cfg["hyperparams"]["n_steps"] == 128 and cfg["hyperparams"]["n_envs"] == 3
    assert cfg["resumed_from"] == str(ckpt) and cfg["resumed_at_timesteps"] == 384
    assert cfg["seed"] == 5 + 384  # the envs continue instead of replaying the run's first episodes
    assert yaml.safe_load((run2 / "train_summary.yml").read_text())["timesteps"] == 1536
    with open(run / "rl_model_vecnormalize_384_steps.pkl", "rb") as f:
        count0 = pickle.load(f).obs_rms.count
    with open(run2 / "GimBall-v0" / "vecnormalize.pkl", "rb") as f:
        count1 = pickle.load(f).obs_rms.count
    # continued from the checkpoint's statistics (a restart would hold only the new
    # 1536 - 384 samples); VecNormalize also counts the 3 envs' reset observations
    assert count1 == pytest.approx(count0 + (1536 - 384), abs=3 + 0.5)
    # a run folder resumes from its final model
    run3 = train.main(["--log-dir", str(log), "--resume", str(run2), "--timesteps", "2048", *QUIET])
    assert yaml.safe_load((run3 / "config.yml").read_text())["resumed_at_timesteps"] == 1536


def test_resume_refuses_conflicts_and_no_ops_before_writing_anything(patch_run, _usage_error):
    log, run = patch_run
    before = _runs(log)
    err = _usage_error(["--log-dir", str(log), "--resume", str(run), *QUIET])
    assert "already has 768 steps" in err and "planned total is 768" in err
    err = _usage_error(["--log-dir", str(log), "--resume", str(run), "--timesteps", "500", *QUIET])
    assert "already has 768 steps" in err and "not steps to add" in err
    err = _usage_error(
        [
            "--log-dir",
            str(log),
            "--resume",
            str(run),
            "--timesteps",
            "2000",
            "--n-envs",
            "8",
            "--env-kwargs",
            "friction=0.2",
            *QUIET,
        ]
    )
    assert "friction: the run has 0.1, the command line 0.2" in err and "n_envs: the run has 3" in err
    assert "--override" in err
    err = _usage_error(
        ["--log-dir", str(log), "--resume", str(run), "--timesteps", "2000", "--env-kwargs", "frictoin=0.2", *QUIET]
    )
    assert "did you mean 'friction'" in err
    err = _usage_error(
        [
            "--log-dir",
            str(log),
            "--resume",
            str(run),
            "--timesteps",
            "2000",
            "--env-kwargs",
            "observe_friction=True",
            "--override",
            *QUIET,
        ]
    )
    assert "(26,)" in err and "(27,)" in err
    err = _usage_error(["--log-dir", str(log), "--resume", str(run), "--hyperparams", "x.yml", *QUIET])
    assert "--hyperparams" in err
    (run / "GimBall-v0" / "vecnormalize.pkl").write_bytes(b"\x80\x04not a pickle")
    err = _usage_error(["--log-dir", str(log), "--resume", str(run), "--timesteps", "2000", *QUIET])
    assert str(run / "GimBall-v0" / "vecnormalize.pkl") in err
    assert _runs(log) == before  # no folder for any refused resume


def test_a_run_records_its_package_versions_and_a_resume_with_other_versions_is_refused(
    patch_run, _usage_error, capsys
):
    """A run trained on two versions of mujoco (or torch...) is a record of neither: config.yml
    records the versions the run had, read here from the installed packages' metadata, and a
    resume with others is refused, naming them; a run from before the versions were recorded
    resumes with a warning, its versions unknown (None) in the resumed run's config."""
    from importlib.metadata import version

    log, run = patch_run
    cfg = yaml.safe_load((run / "config.yml").read_text())
    assert cfg["versions"]["mujoco"] == version("mujoco") and cfg["versions"]["torch"] == version("torch")
    assert cfg["versions"]["python"] == ".".join(map(str, sys.version_info[:3]))
    before = _runs(log)
    cfg["versions"]["mujoco"] = "4.1.0"
    (run / "config.yml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    err = _usage_error(["--log-dir", str(log), "--resume", str(run), "--timesteps", "1152", *QUIET])
    assert f"mujoco 4.1.0 (here {version('mujoco')})" in err and "--trained-agent" in err
    assert "torch" not in err  # (only what differs is named)
    assert _runs(log) == before
    del cfg["versions"]
    (run / "config.yml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    capsys.readouterr()
    run2 = train.main(["--log-dir", str(log), "--resume", str(run), "--timesteps", "1152", *QUIET])
    assert "records no package versions" in capsys.readouterr().err
    assert yaml.safe_load((run2 / "config.yml").read_text())["versions"] is None


def test_resume_override_applies_and_is_recorded(patch_run):
    log, run = patch_run
    run2 = train.main(
        [
            "--log-dir",
            str(log),
            "--resume",
            str(run),
            "--timesteps",
            "1152",
            "--override",
            "--env-kwargs",
            "friction=0.2",
            *QUIET,
        ]
    )
    cfg = yaml.safe_load((run2 / "config.yml").read_text())
    assert cfg["env_kwargs"] == {"contact_model": "patch", "friction": 0.2, "path": "circle"}
    assert cfg["overrides"] == {"env_kwargs.friction": {"run": 0.1, "now": 0.2}}


def test_bad_arguments_fail_clearly_and_write_nothing(tmp_path, hp, _usage_error):
    log = tmp_path / "runs"
    common = ["--hyperparams", str(hp), "--log-dir", str(log)]
    assert "friction must be in (0, 10]" in _usage_error([*common, "--env-kwargs", "friction=-1"])
    assert "unknown env kwarg 'frictoin'" in _usage_error([*common, "--env-kwargs", "frictoin=0.1"])
    assert "no entry for 'Hopper-v5'" in _usage_error([*common, "--env-id", "Hopper-v5"])
    assert "does not exist" in _usage_error([*common, "--resume", str(tmp_path / "nope.zip")])
    bad = tmp_path / "bad.yml"
    bad.write_text("GimBall-v0: [")
    assert f"{bad} is not valid YAML (line 1" in _usage_error(["--hyperparams", str(bad), "--log-dir", str(log)])
    assert "--timesteps must be a whole number" in _usage_error([*common, "--timesteps", "0"])
    assert not log.exists() or _runs(log) == []  # nothing half-written


@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_subproc_vec_env_trains(tmp_path, hp):
    """--vec-env subproc: forkserver workers import gimball_env themselves (agents.cli.make_env)."""
    run = train.main(
        [
            "--hyperparams",
            str(hp),
            "--log-dir",
            str(tmp_path),
            "--timesteps",
            "256",
            "--vec-env",
            "subproc",
            "--checkpoint-freq",
            "0",
            *QUIET,
        ]
    )
    assert yaml.safe_load((run / "train_summary.yml").read_text())["timesteps"] == 256
    assert yaml.safe_load((run / "config.yml").read_text())["vec_env"] == "subproc"


def test_batch_vec_env_trains_the_same_model_as_dummy_vec_env(tmp_path, hp):
    """--vec-env batch (the default) against DummyVecEnv of gym.make envs, same seed: the
    envs give the same bits (tests/test_vector.py), so PPO, sampling from the same seeded
    torch generator, learns the same weights and VecNormalize the same statistics. A seed
    order, reward dtype or terminal-observation slip in GimBallVecEnv would change them."""
    import torch
    from stable_baselines3 import PPO

    runs = {}
    for kind in ("batch", "dummy"):
        runs[kind] = train.main(
            [
                "--hyperparams",
                str(hp),
                "--log-dir",
                str(tmp_path / kind),
                "--timesteps",
                "512",
                "--checkpoint-freq",
                "0",
                "--vec-env",
                kind,
                "--seed",
                "3",
                *QUIET,
                "--env-kwargs",
                "contact_model=['point','patch']",
                "friction=[0.1,0.5]",
            ]
        )
    assert yaml.safe_load((runs["batch"] / "config.yml").read_text())["vec_env"] == "batch"
    a, b = (PPO.load(runs[k] / "GimBall-v0.zip").policy.state_dict() for k in ("batch", "dummy"))
    assert all(torch.equal(a[k], b[k]) for k in a)
    sa, sb = (pickle.load(open(runs[k] / "GimBall-v0" / "vecnormalize.pkl", "rb")) for k in ("batch", "dummy"))
    np.testing.assert_array_equal(sa.obs_rms.mean, sb.obs_rms.mean)
    np.testing.assert_array_equal(sa.ret_rms.var, sb.ret_rms.var)


def test_batch_vec_env_refusals(tmp_path, hp, _usage_error):
    _usage_error(["--hyperparams", str(hp), "--log-dir", str(tmp_path), "--nthread", "-1"])
    _usage_error(["--hyperparams", str(hp), "--log-dir", str(tmp_path), "--vec-env", "dummy", "--nthread", "2"])
    _usage_error(["--hyperparams", str(hp), "--log-dir", str(tmp_path), "--env-kwargs", "autoreset=True"])
    assert not (tmp_path / "ppo").exists()


def _start_long_run(tmp_path, hp, *extra):
    cmd = [
        sys.executable,
        str(REPO / "train.py"),
        "--hyperparams",
        str(hp),
        "--log-dir",
        str(tmp_path),
        "--timesteps",
        "10000000",
        "--checkpoint-freq",
        "0",
        *QUIET,
        *extra,
    ]
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path, env=env)
    for line in proc.stdout:  # training has started once it names its folder
        if line.startswith("Writing to"):
            return proc, Path(line.split("Writing to", 1)[1].strip())
    raise AssertionError(proc.stderr.read())


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_signal_saves_the_run_like_ctrl_c(tmp_path, hp, sig):
    """SIGTERM (a scheduler's stop) saves exactly as Ctrl-C does; more signals while it saves
    are ignored; the exit status is 0 and the saved model and statistics load."""
    proc, run = _start_long_run(tmp_path, hp, "--vec-env", "subproc", "--n-envs", "2")
    time.sleep(3.0)  # into learn()
    proc.send_signal(sig)
    time.sleep(0.2)  # (pending signals are handled in signal-number order: let this one act first)
    t0 = time.time()
    while proc.poll() is None and time.time() - t0 < 2.0:  # keep signalling while it saves and closes
        proc.send_signal(signal.SIGINT if sig == signal.SIGTERM else signal.SIGTERM)
        time.sleep(0.01)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    summary = yaml.safe_load((run / "train_summary.yml").read_text())
    assert summary["interrupted"] is True and summary["signal"] == sig.name
    policy = ev.SB3Policy(run)  # final model + statistics, both readable
    assert policy.model.num_timesteps == summary["timesteps"] > 0
    assert "Traceback" not in err


def test_a_signal_during_the_final_save_cannot_break_it(tmp_path, hp, monkeypatch):
    """A second Ctrl-C arriving while the model is written is ignored (the save completes)."""
    from agents import training

    original = training.save_model

    def save_with_interrupt(model, path):
        os.kill(os.getpid(), signal.SIGINT)  # delivered during the write below
        time.sleep(0.05)
        original(model, path)

    monkeypatch.setattr(training, "save_model", save_with_interrupt)
    run = train.main(
        ["--hyperparams", str(hp), "--log-dir", str(tmp_path), "--timesteps", "256", "--checkpoint-freq", "0", *QUIET]
    )
    from stable_baselines3 import PPO

    assert PPO.load(run / "GimBall-v0.zip").num_timesteps == 256


KILLED_WRITER = """
import sys, time
from gimball_env.files import atomic_write
def slow(f):
    for i in range(100):
        f.write(b"x" * 100_000)
        if i == 10:
            print("writing", flush=True)
            time.sleep(60)
atomic_write(sys.argv[1], slow)
"""


def test_a_killed_save_leaves_the_old_file(tmp_path):
    """SIGKILL in the middle of an atomic write: the target keeps its old content."""
    target = tmp_path / "GimBall-v0.zip"
    target.write_bytes(b"old model")
    proc = subprocess.Popen([sys.executable, "-c", KILLED_WRITER, str(target)], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "writing"
    proc.kill()
    proc.wait()
    assert target.read_bytes() == b"old model"
    # an exception (a full disk, a KeyboardInterrupt) removes the temporary file too
    from gimball_env.files import atomic_write

    def full_disk(f):
        f.write(b"partial")
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError):
        atomic_write(target, full_disk)
    assert target.read_bytes() == b"old model"
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp") and str(proc.pid) not in p.name] == []


def test_help_shows_defaults(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "250")  # one option a line
    with pytest.raises(SystemExit) as e:
        train.main(["--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert (
        "(default: 25000)" in out
        and "(default: runs)" in out
        and "the default for GimBall envs" in out
        and "--override" in out
    )


def test_shipped_hyperparameters_are_zoo_format():
    """rl-baselines3-zoo reads: env id -> n_envs, n_timesteps, policy, normalize,
    policy_kwargs (a Python expression string), and PPO constructor kwargs."""
    import inspect

    from stable_baselines3 import PPO

    import gymnasium as gym

    table = yaml.safe_load(open(train.DEFAULT_HYPERPARAMS))
    registered = {k for k, spec in gym.registry.items() if spec.entry_point == "gimball_env.env:GimBallEnv"}
    assert registered == {
        "GimBall-v0",
        "GimBallFast-v0",
        "GimBallIce-v0",
        "GimBallFast-v1",
        "GimBallIce-v1",
        "GimBallFast-v2",
        "GimBallIce-v2",
        "GimBallFast-v3",
        "GimBallIce-v3",
    }
    assert set(table) == registered  # every registered task has an entry
    for env_id in registered - {"GimBall-v0"}:  # (YAML merge keys: the GimBall-v0 entry, 1M steps)
        # v3 decays the learning rate linearly (the zoo's lin_ schedule: agents.training)
        lr = {"learning_rate": "lin_3e-4"} if env_id.endswith("-v3") else {}
        assert {k: v for k, v in table[env_id].items() if k != "n_timesteps"} == {
            **{k: v for k, v in table["GimBall-v0"].items() if k != "n_timesteps"},
            **lr,
        } and table[env_id]["n_timesteps"] == 1e6
    entry = table["GimBall-v0"]
    zoo_keys = {"n_envs", "n_timesteps", "policy", "normalize", "policy_kwargs", "env_wrapper", "frame_stack"}
    ppo_args = set(inspect.signature(PPO).parameters)
    assert set(entry) - zoo_keys <= ppo_args
    assert isinstance(entry["n_timesteps"], float) and entry["n_envs"] >= 1
    kwargs = train.eval_zoo_string(entry["policy_kwargs"])
    assert isinstance(kwargs, dict) and "net_arch" in kwargs
    assert isinstance(train.eval_zoo_string(entry["normalize"]), dict)


def test_parse_env_kwargs():
    from agents.cli import UsageError

    assert parse_kv(["contact_model=patch", "friction=(0.05, 1.0)", "path_radius=3"]) == {
        "contact_model": "patch",
        "friction": (0.05, 1.0),
        "path_radius": 3,
    }
    with pytest.raises(UsageError, match="key=value"):
        parse_kv(["friction"])


def test_an_error_closing_the_envs_after_the_save_does_not_fail_the_run(tmp_path, hp, monkeypatch, capsys):
    def broken_close(env, interrupted):
        raise EOFError("worker pipe closed")

    from agents import training

    monkeypatch.setattr(training, "close_vec_env", broken_close)
    run = train.main(
        ["--hyperparams", str(hp), "--log-dir", str(tmp_path), "--timesteps", "256", "--checkpoint-freq", "0", *QUIET]
    )
    assert (run / "GimBall-v0.zip").exists() and (run / "GimBall-v0" / "vecnormalize.pkl").exists()
    assert "closing the envs failed after the run was saved" in capsys.readouterr().err


def test_tensorboard_gets_the_task_metrics(tmp_path, hp):
    """gimball/rollout/* and gimball/eval/* in the event file, read with TensorBoard's reader:
    every finished episode counted (2 envs x 512 steps of 60-step episodes = 16: the limits are
    set where no state can cross them -- |lean| <= pi/2, |swing| <= pi -- so none ends early)."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from agents.callbacks import METRICS

    run = train.main(
        [
            "--hyperparams",
            str(hp),
            "--log-dir",
            str(tmp_path),
            "--timesteps",
            "1024",
            "--eval-freq",
            "512",
            "--eval-episodes",
            "2",
            "--checkpoint-freq",
            "0",
            "--no-progress",
            "--env-kwargs",
            "path=circle",
            "max_episode_steps=60",
            "max_path_error=1000",
            f"max_lean={math.pi / 2!r}",
            f"max_swing={math.pi!r}",
        ]
    )
    (events,) = list((run / "tb").rglob("events.out.tfevents.*"))
    ea = EventAccumulator(str(events))
    ea.Reload()
    tags = set(ea.Tags()["scalars"])
    for prefix in ("gimball/rollout", "gimball/eval"):
        assert {f"{prefix}/{k}" for k in METRICS} <= tags, tags
    assert sum(e.value for e in ea.Scalars("gimball/rollout/episodes")) == 2 * (512 // 60)
    assert [e.value for e in ea.Scalars("gimball/eval/episodes")] == [2, 2]
    assert [e.step for e in ea.Scalars("gimball/eval/cross_track_mean")] == [512, 1024]
    for e in ea.Scalars("gimball/eval/cross_track_mean") + ea.Scalars("gimball/rollout/cross_track_mean"):
        assert 0 < e.value < 1000  # m: a finite mean of |cross-track|
    assert all(e.value == 0 for e in ea.Scalars("gimball/rollout/terminated_early"))
    assert (run / "eval" / "evaluations.npz").exists() and not (run / "eval" / ".pending").exists()


@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_rl_zoo_enjoy_plays_a_run_with_its_statistics_and_env_kwargs(tmp_path, hp):
    """The run folder is the zoo's: its enjoy finds the model, says "Loading running average"
    and builds the env from args.yml's env kwargs (observe_friction adds an observation entry:
    without those kwargs the model's 27-entry space would not match, and the 30-step episode
    length comes from them too)."""
    pytest.importorskip("rl_zoo3")
    log = tmp_path / "logs"
    train.main(
        [
            "--hyperparams",
            str(hp),
            "--log-dir",
            str(log),
            "--timesteps",
            "256",
            "--checkpoint-freq",
            "0",
            *QUIET,
            "--env-kwargs",
            "observe_friction=True",
            "max_episode_steps=30",
            "path=circle",
        ]
    )
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "rl_zoo3.enjoy",
            "--algo",
            "ppo",
            "--env",
            "GimBall-v0",
            "--gym-packages",
            "gimball_env",
            "-f",
            str(log),
            "--exp-id",
            "1",
            "-n",
            "70",
            "--no-render",
            "--deterministic",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "MUJOCO_GL": "egl"},
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert "Loading running average" in out.stdout
    assert "Episode Length 30" in out.stdout


def test_ship_copies_the_best_model_in_the_zoo_layout(tmp_path, hp, refused, same_model):
    from agents import ship

    run = train.main(
        [
            "--hyperparams",
            str(hp),
            "--log-dir",
            str(tmp_path / "runs"),
            "--timesteps",
            "512",
            "--eval-freq",
            "256",
            "--eval-episodes",
            "1",
            "--checkpoint-freq",
            "0",
            "--no-progress",
            "--env-kwargs",
            "path=circle",
            "max_episode_steps=40",
        ]
    )
    dest = tmp_path / "agents" / "tiny"
    ship.main([str(run), str(dest)])
    for f in (
        "ppo/GimBall-v0.zip",
        "ppo/GimBall-v0/vecnormalize.pkl",
        "ppo/GimBall-v0/config.yml",
        "ppo/GimBall-v0/args.yml",
        "config.yml",
        "train_summary.yml",
        "evaluations.npz",
    ):
        assert (dest / f).exists(), f
    same_model(dest / "ppo/GimBall-v0.zip", run / "best_model.zip")
    assert (dest / "ppo/GimBall-v0/vecnormalize.pkl").read_bytes() == (run / "vecnormalize_best.pkl").read_bytes()
    zoo_args = yaml.safe_load((dest / "ppo/GimBall-v0/args.yml").read_text())
    assert zoo_args["env_kwargs"] == {"path": "circle", "max_episode_steps": 40}
    policy = ev.SB3Policy(dest)
    assert policy.stats == dest / "ppo/GimBall-v0/vecnormalize.pkl" and policy.task == {"max_episode_steps": 40}
    assert "already holds a shipped model" in refused(ship.main, [str(run), str(dest)], "python -m agents.ship")
    ship.main([str(run), str(dest), "--overwrite"])


def _validation_returns_by_hand(agent: Path, episodes: int) -> list[float]:
    """The returns on the validation set's cells (each curvature bucket's validation seeds at
    every protocol mu and contact) through SB3's own VecNormalize (load_agent), not the
    evaluator's hand normalisation that agents.ship uses."""
    from agents import load_agent
    from agents import protocol as pr

    seeds = pr.held_out_set("GimBall-v0", {"max_episode_steps": 40}, episodes, start=pr.VALIDATION_SEED)
    totals = []
    for bucket in seeds:
        for mu in pr.FRICTION_BUCKETS.values():
            for contact in pr.CONTACTS:
                model, env = load_agent(agent, env_kwargs={"friction": mu, "contact_model": contact})
                for seed in seeds[bucket]:
                    env.seed(seed)
                    obs, done, total = env.reset(), False, 0.0
                    while not done:
                        action, _ = model.predict(obs, deterministic=True)
                        obs, r, dones, _ = env.step(action)
                        total, done = total + float(r[0]), bool(dones[0])
                    totals.append(total)
                env.close()
    return totals


def test_ship_ranks_by_validation_success_then_return():
    from agents.ship import rank

    rows = [
        {"success": 0.5, "return_mean": 900.0},
        {"success": 0.6, "return_mean": 500.0},
        {"success": 0.6, "return_mean": 400.0},
    ]
    assert rank(rows) == 1  # success first: the return of a run that succeeds less does not count
    assert rank([{"success": 0.0, "return_mean": 1.0}, {"success": 0.0, "return_mean": 2.0}]) == 1


@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_ship_of_several_seeds_ships_the_best_on_the_validation_set(tmp_path, hp, refused, same_model):
    """Given runs of three training seeds, ship plays each on the validation set (the test
    protocol's cells on the validation seeds, neither training's nor the test set's) and ships
    the best. The returns it records match SB3's own VecNormalize path to 0.006: the record
    rounds to 0.01, and the two normalise in different float precisions; a policy fed a
    differently normalised observation, or other seeds, moves a return by far more. (These
    tiny policies succeed nowhere, so the mean return decides.)"""
    from agents import ship

    kw = ["--env-kwargs", "max_episode_steps=40"]
    runs = [
        train.main(
            [
                "--hyperparams",
                str(hp),
                "--log-dir",
                str(tmp_path / f"s{s}"),
                "--timesteps",
                "512",
                "--eval-freq",
                "256",
                "--eval-episodes",
                "1",
                "--checkpoint-freq",
                "0",
                "--no-progress",
                "--seed",
                str(s),
                *kw,
            ]
        )
        for s in (0, 1, 2)
    ]
    dest = tmp_path / "agents" / "tiny"
    ship.main([*map(str, runs), str(dest), "--validation-episodes", "1"])
    record = yaml.safe_load((dest / "selection.yml").read_text())
    by_hand = []
    for run, row in zip(runs, record["runs"]):
        single = tmp_path / "one" / run.parent.parent.name
        ship.main([str(run), str(single)])
        returns = _validation_returns_by_hand(single, 1)
        by_hand.append(float(np.mean(returns)))
        assert row["run"] == str(run) and row["episodes"] == len(returns) == 12  # 2 buckets x 3 mu x 2 contacts
        assert row["return_mean"] == pytest.approx(by_hand[-1], abs=0.006) and row["success"] == 0.0
    assert len(set(by_hand)) == 3, by_hand  # the seeds' policies differ: the choice is a real one
    best = runs[int(np.argmax(by_hand))]
    assert record["shipped"] == str(best)
    same_model(dest / "ppo/GimBall-v0.zip", best / "best_model.zip")
    # the shipped agent competes with the runs (its own run folder need not be kept): when it
    # is the best it stays, and only the record of the choice is written
    worst = runs[int(np.argmin(by_hand))]
    ship.main([str(dest), str(worst), str(dest), "--overwrite", "--validation-episodes", "1"])
    same_model(dest / "ppo/GimBall-v0.zip", best / "best_model.zip")
    record = yaml.safe_load((dest / "selection.yml").read_text())
    assert record["shipped"] == f"{dest} (as shipped before this choice)" == record["runs"][0]["run"]
    assert record["runs"][0]["return_mean"] == pytest.approx(max(by_hand), abs=0.006)
    # one run shipped over it: the choice among the others no longer describes the agent
    ship.main([str(runs[0]), str(dest), "--overwrite"])
    assert not (dest / "selection.yml").exists()
    other = train.main(
        [
            "--hyperparams",
            str(hp),
            "--log-dir",
            str(tmp_path / "other"),
            "--timesteps",
            "256",
            "--eval-freq",
            "256",
            "--eval-episodes",
            "1",
            "--checkpoint-freq",
            "0",
            "--no-progress",
            "--env-kwargs",
            "path=circle",
            "max_episode_steps=30",
        ]
    )
    err = refused(ship.main, [str(runs[0]), str(other), str(tmp_path / "mixed")], "python -m agents.ship")
    assert "different tasks" in err
    assert not (tmp_path / "mixed").exists()  # refused before anything is written


def _params(zip_path: Path) -> dict:
    from stable_baselines3 import PPO

    return {k: v.clone() for k, v in PPO.load(str(zip_path), device="cpu").policy.state_dict().items()}


def test_trained_agent_starts_a_new_run_from_the_models_weights_and_statistics(tmp_path):
    """--trained-agent (the zoo's warm start): the new run, on another task, starts from the
    parent's weights and VecNormalize statistics. With a learning rate of 0 its weights stay
    the parent's exactly (a fresh network would differ everywhere), its statistics go on
    counting from the parent's, and its step count starts at 0."""
    import hashlib
    import pickle

    hp0 = tmp_path / "hp0.yml"
    hp0.write_text(yaml.safe_dump({"GimBall-v0": {**SMALL["GimBall-v0"], "learning_rate": 0.0}}))
    kw = ["--env-kwargs", "path=circle", "max_episode_steps=40"]
    parent = train.main(
        [
            "--hyperparams",
            str(hp0),
            "--log-dir",
            str(tmp_path / "a"),
            "--timesteps",
            "256",
            *QUIET,
            "--checkpoint-freq",
            "0",
            *kw,
        ]
    )
    child = train.main(
        [
            "--hyperparams",
            str(hp0),
            "--log-dir",
            str(tmp_path / "b"),
            "--timesteps",
            "256",
            *QUIET,
            "--checkpoint-freq",
            "0",
            "--seed",
            "7",
            "--trained-agent",
            str(parent / "GimBall-v0.zip"),
            "--env-kwargs",
            "path=circle",
            "friction=0.05",
            "max_episode_steps=40",
        ]
    )
    a, b = _params(parent / "GimBall-v0.zip"), _params(child / "GimBall-v0.zip")
    assert a.keys() == b.keys() and all(torch_equal(a[k], b[k]) for k in a)
    fresh = train.main(
        [
            "--hyperparams",
            str(hp0),
            "--log-dir",
            str(tmp_path / "c"),
            "--timesteps",
            "256",
            *QUIET,
            "--checkpoint-freq",
            "0",
            "--seed",
            "7",
            *kw,
        ]
    )
    c = _params(fresh / "GimBall-v0.zip")
    assert not any(torch_equal(a[k], c[k]) for k in a if k.endswith("weight"))  # the check can fail
    stats = [pickle.loads((r / "GimBall-v0/vecnormalize.pkl").read_bytes()).obs_rms.count for r in (parent, child)]
    assert stats[1] == pytest.approx(stats[0] + 256 + 2, abs=0.5)  # 256 steps and the 2 envs' first observations
    from stable_baselines3 import PPO

    assert PPO.load(str(child / "GimBall-v0.zip")).num_timesteps == 256
    config = yaml.safe_load((child / "config.yml").read_text())
    digest = hashlib.sha256((parent / "GimBall-v0.zip").read_bytes()).hexdigest()
    assert config["trained_from"] == {
        "model": str(parent / "GimBall-v0.zip"),
        "sha256": digest,
        "timesteps": 256,
        "stats": str(parent / "GimBall-v0/vecnormalize.pkl"),
        "widened_to_frame_stack": None,
    }
    assert config["env_kwargs"]["friction"] == 0.05 and config["seed"] == 7


def test_a_one_observation_model_starts_a_frame_stacked_run_acting_exactly_as_itself(tmp_path):
    """Warm-starting a 4-stack run from a blind MLP widens its input layers with zeros on the
    older observations: with a learning rate of 0, the stacked policy's action and value on any
    stack are the parent's on the newest observation (to float32 rounding: the zero columns change
    the order of a sum, not its terms), and differ when the history is put in the newest slot."""
    import torch
    from stable_baselines3 import PPO

    hp0 = tmp_path / "hp0.yml"
    hp0.write_text(yaml.safe_dump({"GimBall-v0": {**SMALL["GimBall-v0"], "learning_rate": 0.0}}))
    hp4 = tmp_path / "hp4.yml"
    hp4.write_text(yaml.safe_dump({"GimBall-v0": {**SMALL["GimBall-v0"], "learning_rate": 0.0, "frame_stack": 4}}))
    kw = ["--env-kwargs", "path=circle", "max_episode_steps=40"]
    parent = train.main(
        [
            "--hyperparams",
            str(hp0),
            "--log-dir",
            str(tmp_path / "a"),
            "--timesteps",
            "256",
            *QUIET,
            "--checkpoint-freq",
            "0",
            *kw,
        ]
    )
    child = train.main(
        [
            "--hyperparams",
            str(hp4),
            "--log-dir",
            str(tmp_path / "b"),
            "--timesteps",
            "256",
            *QUIET,
            "--checkpoint-freq",
            "0",
            "--trained-agent",
            str(parent / "GimBall-v0.zip"),
            *kw,
        ]
    )
    a, b = PPO.load(str(parent / "GimBall-v0.zip")), PPO.load(str(child / "GimBall-v0.zip"))
    assert b.observation_space.shape == (4 * 26,)
    obs = np.random.default_rng(0).normal(size=(16, 4, 26)).astype(np.float32)
    with torch.no_grad():
        act_a, val_a = (
            a.policy.predict(obs[:, -1], deterministic=True)[0],
            a.policy.predict_values(torch.as_tensor(obs[:, -1])),
        )
        stacked = obs.reshape(16, -1)
        act_b, val_b = (
            b.policy.predict(stacked, deterministic=True)[0],
            b.policy.predict_values(torch.as_tensor(stacked)),
        )
        act_c = b.policy.predict(obs[:, [3, 2, 1, 0]].reshape(16, -1), deterministic=True)[0]
    np.testing.assert_allclose(act_b, act_a, atol=1e-6)
    np.testing.assert_allclose(val_b.numpy(), val_a.numpy(), atol=1e-5)
    assert np.abs(act_c - act_a).max() > 1e-3  # the newest observation is the last one, as VecFrameStack has it
    config = yaml.safe_load((child / "config.yml").read_text())
    assert config["trained_from"]["widened_to_frame_stack"] == 4


def torch_equal(x, y) -> bool:
    import torch

    return bool(torch.equal(x, y))


def test_trained_agent_refuses_a_model_that_does_not_fit_before_writing(tmp_path, hp, _usage_error):
    parent = train.main(
        [
            "--hyperparams",
            str(hp),
            "--log-dir",
            str(tmp_path / "a"),
            "--timesteps",
            "256",
            *QUIET,
            "--checkpoint-freq",
            "0",
            "--env-kwargs",
            "path=circle",
            "max_episode_steps=40",
        ]
    )
    log = tmp_path / "b"
    base = ["--hyperparams", str(hp), "--log-dir", str(log), "--timesteps", "256", *QUIET]
    err = _usage_error([*base, "--trained-agent", str(parent), "--env-kwargs", "observe_friction=True"])
    assert "takes observations of shape (26,), the env gives (27,)" in err
    bigger = tmp_path / "big.yml"
    bigger.write_text(
        yaml.safe_dump({"GimBall-v0": {**SMALL["GimBall-v0"], "policy_kwargs": "dict(net_arch=[32, 32])"}})
    )
    err = _usage_error(
        [
            "--hyperparams",
            str(bigger),
            "--log-dir",
            str(log),
            "--timesteps",
            "256",
            *QUIET,
            "--trained-agent",
            str(parent),
        ]
    )
    assert "policy_kwargs" in err and "a warm start keeps the network" in err
    assert "give one of them" in _usage_error([*base, "--trained-agent", str(parent), "--resume", str(parent)])
    assert "does not exist" in _usage_error([*base, "--trained-agent", str(tmp_path / "nowhere")])
    if importlib.util.find_spec("sb3_contrib") is not None:
        assert "pass --algo ppo" in _usage_error(
            ["--log-dir", str(log), "--timesteps", "256", *QUIET, "--algo", "ppo_lstm", "--trained-agent", str(parent)]
        )
    assert not log.exists() or not any(log.rglob("config.yml"))  # refused before a run folder was written


def test_an_interrupted_ship_leaves_a_folder_every_loader_refuses(tmp_path, hp, monkeypatch, refused):
    """A kill between two of ship's files would leave one run's model beside another's statistics:
    until a ship completes, loading the agent is refused with the reason, not run silently."""
    from agents import ship
    from agents.cli import UsageError

    run = train.main(
        [
            "--hyperparams",
            str(hp),
            "--log-dir",
            str(tmp_path / "runs"),
            "--timesteps",
            "256",
            "--eval-freq",
            "256",
            "--eval-episodes",
            "1",
            "--checkpoint-freq",
            "0",
            "--no-progress",
            "--env-kwargs",
            "path=circle",
            "max_episode_steps=40",
        ]
    )
    dest = tmp_path / "agents" / "tiny"
    real, calls = ship.atomic_write, []

    def dies_on_the_second(path, write):
        calls.append(path)
        if len(calls) == 2:
            raise KeyboardInterrupt  # the kill, after the model and before its statistics
        real(path, write)

    monkeypatch.setattr(ship, "atomic_write", dies_on_the_second)
    with pytest.raises(KeyboardInterrupt):
        ship.ship(run, dest)
    with pytest.raises(UsageError, match="interrupted"):
        ev.SB3Policy(dest)
    monkeypatch.setattr(ship, "atomic_write", real)
    ship.main([str(run), str(dest), "--overwrite"])
    assert ev.SB3Policy(dest).stats == dest / "ppo/GimBall-v0/vecnormalize.pkl"


def _returns_by_hand(model_zip: Path, seeds, env_kwargs: dict) -> list[float]:
    """Each seed's episode of a model without normalisation, played one env at a time through
    gym.make (not the batch the evaluation steps): its undiscounted return."""
    import gymnasium as gym
    from stable_baselines3 import PPO

    model = PPO.load(str(model_zip), device="cpu")
    out = []
    for seed in seeds:
        env = gym.make("GimBall-v0", **env_kwargs)
        obs, _ = env.reset(seed=int(seed))
        total, done = 0.0, False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, r, terminated, truncated, _ = env.step(action)
            total, done = total + float(r), terminated or truncated
        out.append(total)
        env.close()
    return out


@pytest.mark.parametrize("eval_set", ["fixed", "draw"])
def test_a_fixed_evaluation_set_plays_the_same_episodes_at_every_evaluation(tmp_path, eval_set):
    """--eval-set fixed: every evaluation plays seeds EVAL_SET_SEED + i. With a learning rate of
    0 and no normalisation the policy never changes, so its evaluations must agree to the bit,
    and each episode must be the one its seed gives played by hand (another code path: one
    gym.make env, float32 returns summed in float64 against VecMonitor's float32 sum, hence
    rtol 1e-5). "draw" (the zoo's behaviour) must not: its evaluations go on drawing paths."""
    from agents.seeds import EVAL_SET_SEED

    hp = tmp_path / "hp.yml"
    frozen = {**SMALL["GimBall-v0"], "normalize": False, "learning_rate": 0.0}
    hp.write_text(yaml.safe_dump({"GimBall-v0": frozen}))
    kwargs = {"max_episode_steps": 30, "max_path_error": 1000.0}
    run = train.main(
        ["--hyperparams", str(hp), "--log-dir", str(tmp_path), "--timesteps", "768", "--eval-freq", "256"]
        + ["--eval-episodes", "3", "--eval-set", eval_set, "--checkpoint-freq", "0", "--no-progress"]
        + ["--env-kwargs", *(f"{k}={v!r}" for k, v in kwargs.items())]
    )
    results = np.load(run / "eval" / "evaluations.npz")["results"]
    assert results.shape == (3, 3)
    by_hand = _returns_by_hand(run / "GimBall-v0.zip", range(EVAL_SET_SEED, EVAL_SET_SEED + 3), kwargs)
    if eval_set == "fixed":
        assert (results == results[0]).all(), results
        np.testing.assert_allclose(results[0], by_hand, rtol=1e-5)
        assert yaml.safe_load((run / "config.yml").read_text())["evaluation"]["set"] == "fixed"
        assert "--eval-set fixed" in yaml.safe_load((run / "config.yml").read_text())["command"]
    else:
        assert not (results == results[0]).all(), results
        assert not np.allclose(results[0], by_hand, rtol=1e-5)


def test_an_unknown_eval_set_is_refused(tmp_path, hp, _usage_error):
    _usage_error(["--hyperparams", str(hp), "--log-dir", str(tmp_path), "--eval-set", "random"])
    assert _runs(tmp_path) == []


def test_the_recorded_command_asks_for_the_same_run():
    """TrainRequest.as_command (the command a pipeline run's config.yml records): parsed back by
    train.py's own parser it gives the same request; no env kwargs give no bare --env-kwargs."""
    import shlex

    from agents.train_cli import build_parser, request_from_args
    from agents.training import TrainRequest

    for req in (
        TrainRequest(env_id="GimBallFast-v3", env_kwargs={}, timesteps=1000, seed=2, eval_set="fixed"),
        TrainRequest(env_id="GimBallIce-v3", env_kwargs={"observe_friction": True, "friction": 0.2}, nthread=1),
    ):
        line = req.as_command()
        argv = shlex.split(line)[2:]
        assert not line.split("--env-kwargs")[-1].startswith(" --"), line
        again = request_from_args(build_parser().parse_args(argv), argv)
        assert {k: v for k, v in vars(again).items() if k != "command"} == {
            k: v for k, v in vars(req).items() if k != "command"
        } | {"env_kwargs": req.env_kwargs or None}, line


def test_a_resumed_run_keeps_its_evaluation_set(tmp_path, hp, _usage_error):
    """--resume continues on the run's own --eval-set (its best model so far was picked on it),
    as it continues on its env kwargs: another set is refused, naming both, unless --override,
    which records it."""
    log = tmp_path / "runs"
    short = ["--checkpoint-freq", "0", "--no-progress", "--eval-freq", "0"]
    run = train.main(
        ["--hyperparams", str(hp), "--log-dir", str(log), "--timesteps", "256", "--eval-set", "fixed", *short]
    )
    evaluation = lambda r: yaml.safe_load((r / "config.yml").read_text())["evaluation"]  # noqa: E731
    assert evaluation(run)["set"] == "fixed"
    again = train.main(["--log-dir", str(log), "--resume", str(run), "--timesteps", "512", *short])
    assert evaluation(again)["set"] == "fixed"
    before = _runs(log)
    err = _usage_error(
        ["--log-dir", str(log), "--resume", str(again), "--timesteps", "768", "--eval-set", "draw", *short]
    )
    assert "--eval-set draw conflicts with the run's evaluation set 'fixed'" in err, err
    assert _runs(log) == before
    other = train.main(
        [
            "--log-dir",
            str(log),
            "--resume",
            str(again),
            "--timesteps",
            "768",
            "--eval-set",
            "draw",
            "--override",
            *short,
        ]
    )
    cfg = yaml.safe_load((other / "config.yml").read_text())
    assert cfg["evaluation"]["set"] == "draw" and cfg["overrides"]["eval_set"] == {"run": "fixed", "now": "draw"}
