"""train.py and the agents' evaluation, CI-sized."""

import pickle

import numpy as np
import pytest
import yaml

import train
from agents.cli import parse_kv
from agents import evaluate as ev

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


@pytest.fixture
def hp(tmp_path):
    p = tmp_path / "hp.yml"
    p.write_text(yaml.safe_dump(SMALL))
    return p


def test_train_save_reload_with_statistics_and_evaluate(tmp_path, hp):
    run = train.main(["--hyperparams", str(hp), "--log-dir", str(tmp_path / "runs"), "--timesteps", "1024",
                      "--eval-freq", "512", "--eval-episodes", "1", "--checkpoint-freq", "512", "--no-progress",
                      "--env-kwargs", "path=circle", "friction=0.3"])  # fmt: skip
    assert run == tmp_path / "runs" / "ppo" / "GimBall-v0_1"
    for f in ("GimBall-v0.zip", "vecnormalize.pkl", "best_model.zip", "vecnormalize_best.pkl", "config.yml"):
        assert (run / f).exists(), f
    config = yaml.safe_load((run / "config.yml").read_text())
    assert config["env_kwargs"] == {"path": "circle", "friction": 0.3}
    summary = yaml.safe_load((run / "train_summary.yml").read_text())
    assert summary["timesteps"] == 1024
    with open(run / "vecnormalize.pkl", "rb") as f:
        vn = pickle.load(f)
    assert vn.obs_rms.count > 1000  # statistics were accumulated and saved
    policy = ev.SB3Policy(run)
    assert policy.obs_rms is not None
    np.testing.assert_allclose(policy.obs_rms.mean, pickle.load(open(run / "vecnormalize_best.pkl", "rb")).obs_rms.mean)
    row, eps = ev.run_episodes(policy, {"path": "circle", "max_episode_steps": 50}, episodes=1)
    assert eps[0]["steps"] == 50 and np.isfinite(row.return_mean)
    # the policy knows its task from config.yml; on another observation layout it refuses clearly
    assert policy.task == {} and ev.task_kwargs(run / "best_model.zip") == {}
    with pytest.raises(ValueError, match="observe_friction"):
        ev.run_episodes(policy, {"path": "circle", "observe_friction": True, "max_episode_steps": 5}, episodes=1)

    # --resume continues from a checkpoint with its statistics and step count
    ckpts = sorted((run / "checkpoints").glob("rl_model_*_steps.zip"))
    assert ckpts
    run2 = train.main(["--hyperparams", str(hp), "--log-dir", str(tmp_path / "runs"), "--timesteps", "1536",
                       "--eval-freq", "0", "--no-progress", "--resume", str(ckpts[0]),
                       "--env-kwargs", "path=circle", "friction=0.3"])  # fmt: skip
    assert run2.name == "GimBall-v0_2"
    assert yaml.safe_load((run2 / "train_summary.yml").read_text())["timesteps"] == 1536
    steps0 = int(ckpts[0].name.split("_")[2])
    with open(ckpts[0].with_name(f"rl_model_vecnormalize_{steps0}_steps.pkl"), "rb") as f:
        count0 = pickle.load(f).obs_rms.count
    with open(run2 / "vecnormalize.pkl", "rb") as f:
        count1 = pickle.load(f).obs_rms.count
    # continued from the checkpoint's statistics (a restart would hold only the new
    # 1536 - steps0 samples); VecNormalize also counts the 2 envs' reset observations
    assert count1 == pytest.approx(count0 + (1536 - steps0), abs=2 + 0.5)


def test_bad_arguments_fail_clearly(tmp_path, hp):
    with pytest.raises(ValueError, match="friction"):
        train.main(["--hyperparams", str(hp), "--log-dir", str(tmp_path), "--env-kwargs", "friction=-1"])
    with pytest.raises(SystemExit, match="no entry"):
        train.main(["--hyperparams", str(hp), "--env-id", "Hopper-v5", "--log-dir", str(tmp_path)])
    with pytest.raises(SystemExit, match="does not exist"):
        train.main(["--hyperparams", str(hp), "--log-dir", str(tmp_path), "--resume", str(tmp_path / "nope.zip")])
    assert not (tmp_path / "ppo").exists() or not any((tmp_path / "ppo").iterdir())  # nothing half-written


def test_shipped_hyperparameters_are_zoo_format():
    """rl-baselines3-zoo reads: env id -> n_envs, n_timesteps, policy, normalize,
    policy_kwargs (a Python expression string), and PPO constructor kwargs."""
    import inspect

    from stable_baselines3 import PPO

    table = yaml.safe_load(open(train.DEFAULT_HYPERPARAMS))
    entry = table["GimBall-v0"]
    zoo_keys = {"n_envs", "n_timesteps", "policy", "normalize", "policy_kwargs", "env_wrapper", "frame_stack"}
    ppo_args = set(inspect.signature(PPO).parameters)
    assert set(entry) - zoo_keys <= ppo_args
    assert isinstance(entry["n_timesteps"], float) and entry["n_envs"] >= 1
    kwargs = train._eval_zoo_string(entry["policy_kwargs"])
    assert isinstance(kwargs, dict) and "net_arch" in kwargs
    assert isinstance(train._eval_zoo_string(entry["normalize"]), dict)


def test_parse_env_kwargs():
    assert parse_kv(["contact_model=patch", "friction=(0.05, 1.0)", "path_radius=3"]) == {
        "contact_model": "patch", "friction": (0.05, 1.0), "path_radius": 3}  # fmt: skip
    with pytest.raises(SystemExit, match="key=value"):
        parse_kv(["friction"])
