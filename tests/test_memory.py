"""Policies with memory: frame stacking (the zoo's frame_stack) and recurrent PPO (--algo ppo_lstm).

Each is trained for a few hundred steps, then the evaluation's hand-rolled policy
(agents.evaluate.SB3Policy, which every evaluation tool uses) is compared action by
action with SB3's own way of running it: VecNormalize + VecFrameStack around the env,
or RecurrentPPO.predict with its LSTM state carried by the caller.
"""

import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

import train
from agents import evaluate as ev
from agents.load import load_agent
from tests.test_train import QUIET, SMALL

TASK = {"path": "circle", "max_episode_steps": 200, "friction": 0.2, "contact_model": "point"}


@pytest.fixture
def hp_files(tmp_path):
    stack = {"GimBall-v0": {**SMALL["GimBall-v0"], "frame_stack": 3}}
    lstm = {
        "GimBall-v0": {
            **SMALL["GimBall-v0"],
            "policy": "MlpLstmPolicy",
            "n_steps": 64,
            "policy_kwargs": "dict(net_arch=[16, 16], lstm_hidden_size=8, enable_critic_lstm=False)",
        }
    }
    paths = {}
    for name, table in (("stack", stack), ("lstm", lstm)):
        paths[name] = tmp_path / f"{name}.yml"
        paths[name].write_text(yaml.safe_dump(table))
    return paths


def _sb3_actions(run, steps, seed):
    """SB3's own rollout: load_agent's VecEnv (VecNormalize, then VecFrameStack when the run
    stacks) and predict with the recurrent state threaded through, as SB3's evaluate_policy does."""
    model, venv = load_agent(run, env_kwargs=TASK)
    venv.seed(seed)
    obs, state, start, out = venv.reset(), None, np.ones(1, bool), []
    for _ in range(steps):
        action, state = model.predict(obs, state=state, episode_start=start, deterministic=True)
        obs, _, start, _ = venv.step(action)
        out.append(action[0])
    venv.close()
    return np.array(out)


def _eval_actions(policy, steps, seed):
    import gymnasium as gym

    env = gym.make("GimBall-v0", **TASK)
    obs, _ = env.reset(seed=seed)
    policy.reset(env.unwrapped)
    out = []
    for _ in range(steps):
        action = policy(obs, env.unwrapped)
        obs, *_ = env.step(action)
        out.append(np.asarray(action).reshape(-1))
    env.close()
    return np.array(out)


def test_frame_stacked_policy_sees_what_vec_frame_stack_gave_it_in_training(tmp_path, hp_files):
    run = train.main(
        [
            "--hyperparams",
            str(hp_files["stack"]),
            "--log-dir",
            str(tmp_path / "runs"),
            "--timesteps",
            "512",
            "--checkpoint-freq",
            "0",
            *QUIET,
            "--env-kwargs",
            "path=circle",
        ]
    )
    config = yaml.safe_load((run / "config.yml").read_text())
    assert config["hyperparams"]["frame_stack"] == 3 and config["algo"] == "ppo"
    policy = ev.SB3Policy(run)
    assert policy.frame_stack == 3 and policy.model.observation_space.shape == (3 * 26,)
    assert policy.obs_rms.mean.shape == (26,)  # statistics of one observation: stacking comes after them
    ours, sb3 = _eval_actions(policy, 120, seed=7), _sb3_actions(run, 120, seed=7)
    # float32 observations on both sides; the normalisation is done in float64 by both, so
    # the actions (of order 1e-3 after so little training) agree to float32 rounding of the
    # network's output, far below the 1e-5 a wrong stack makes below
    np.testing.assert_allclose(ours, sb3, rtol=0, atol=1e-7)

    # the stack matters: the same model fed the newest observation three times acts otherwise
    class NewestOnly(ev.SB3Policy):
        def __call__(self, obs, env):
            o = self.normalizer.normalize_obs(obs)
            return self.model.predict(np.tile(o, 3), deterministic=True)[0]

    assert np.abs(_eval_actions(NewestOnly(run), 120, seed=7) - sb3).max() > 1e-5  # (so the comparison can fail)


def test_recurrent_policy_carries_its_lstm_state_like_sb3(tmp_path, hp_files):
    run = train.main(
        [
            "--algo",
            "ppo_lstm",
            "--hyperparams",
            str(hp_files["lstm"]),
            "--log-dir",
            str(tmp_path / "runs"),
            "--timesteps",
            "256",
            "--checkpoint-freq",
            "0",
            *QUIET,
            "--env-kwargs",
            "path=circle",
        ]
    )
    assert run == tmp_path / "runs" / "ppo_lstm" / "GimBall-v0_1"  # the zoo's folder for RecurrentPPO
    config = yaml.safe_load((run / "config.yml").read_text())
    assert config["algo"] == "ppo_lstm" and config["ppo_resolved"]["policy"] == "RecurrentActorCriticPolicy"
    assert yaml.safe_load((run / "GimBall-v0" / "args.yml").read_text())["algo"] == "ppo_lstm"
    policy = ev.SB3Policy(run)
    from sb3_contrib import RecurrentPPO

    assert policy.recurrent and isinstance(policy.model, RecurrentPPO)
    ours, sb3 = _eval_actions(policy, 120, seed=3), _sb3_actions(run, 120, seed=3)
    np.testing.assert_allclose(ours, sb3, rtol=0, atol=1e-7)  # (float32 rounding, as above)
    # the state matters: predicting from a fresh state every step gives other actions
    stateless = ev.SB3Policy(run)
    stateless.reset = lambda env: None
    stateless.recurrent = False  # (predict without a state: a zero LSTM state each step)
    assert np.abs(_eval_actions(stateless, 120, seed=3) - sb3).max() > 1e-5
    # and a second episode starts from a zero state again: the same seed gives the same actions
    np.testing.assert_array_equal(_eval_actions(policy, 40, seed=3), ours[:40])


def test_recurrent_run_resumes_with_its_own_algorithm(tmp_path, hp_files, refused):
    run = train.main(
        [
            "--algo",
            "ppo_lstm",
            "--hyperparams",
            str(hp_files["lstm"]),
            "--log-dir",
            str(tmp_path / "runs"),
            "--timesteps",
            "256",
            "--checkpoint-freq",
            "0",
            *QUIET,
            "--env-kwargs",
            "path=circle",
        ]
    )
    msg = refused(
        train.main, ["--resume", str(run), "--algo", "ppo", "--log-dir", str(tmp_path / "runs"), *QUIET], "train.py"
    )
    assert "--algo ppo conflicts with the run's algorithm ppo_lstm" in msg
    resumed = train.main(
        [
            "--resume",
            str(run),
            "--timesteps",
            "512",
            "--log-dir",
            str(tmp_path / "runs"),
            *QUIET,
            "--checkpoint-freq",
            "0",
        ]
    )
    assert resumed.parent.name == "ppo_lstm"
    from sb3_contrib import RecurrentPPO

    model = RecurrentPPO.load(resumed / "GimBall-v0.zip")
    assert model.num_timesteps == 512


@pytest.mark.parametrize("bad", [0, -1, 2.5, True, "4"])
def test_bad_frame_stack_is_refused_naming_it(tmp_path, bad, refused):
    p = tmp_path / "hp.yml"
    p.write_text(yaml.safe_dump({"GimBall-v0": {**SMALL["GimBall-v0"], "frame_stack": bad}}))
    msg = refused(train.main, ["--hyperparams", str(p), "--log-dir", str(tmp_path / "runs"), *QUIET], "train.py")
    assert "frame_stack must be a whole number >= 1" in msg
    assert not (tmp_path / "runs").exists()  # refused before anything was written


def test_an_lstm_entry_needs_the_recurrent_algorithm(tmp_path, hp_files, refused):
    """An LSTM entry given to PPO (or LSTM kwargs on an MLP policy) is refused before anything is
    written, naming the policy and the flag that fixes it."""
    log = tmp_path / "runs"
    msg = refused(train.main, ["--hyperparams", str(hp_files["lstm"]), "--log-dir", str(log), *QUIET], "train.py")
    assert "policy 'MlpLstmPolicy' is not a PPO policy" in msg and "--algo ppo_lstm" in msg
    p = tmp_path / "mixed.yml"
    p.write_text(yaml.safe_dump({"GimBall-v0": {**SMALL["GimBall-v0"], "policy_kwargs": "dict(lstm_hidden_size=8)"}}))
    msg = refused(train.main, ["--hyperparams", str(p), "--log-dir", str(log), *QUIET], "train.py")
    assert "policy_kwargs ['lstm_hidden_size'] are not arguments of PPO's MlpPolicy" in msg
    msg = refused(
        train.main,
        ["--algo", "ppo_lstm", "--hyperparams", str(hp_files["stack"]), "--log-dir", str(log), *QUIET],
        "train.py",
    )
    assert "policy 'MlpPolicy' is not a RecurrentPPO policy" in msg
    assert not log.exists()


def test_shipped_hyperparameters_of_the_memory_policies_are_the_ppo_entry_plus_memory():
    """ppo_stack4.yml and ppo_lstm.yml change only what gives the policy memory (so the
    comparison with the blind MLP is about memory, not tuning)."""
    base = yaml.safe_load(open(train.DEFAULT_HYPERPARAMS))["GimBallIce-v0"]
    stack = yaml.safe_load(open(train.HYPERPARAMS_DIR / "ppo_stack4.yml"))["GimBallIce-v0"]
    assert {k: v for k, v in stack.items() if k != "frame_stack"} == base and stack["frame_stack"] == 4
    lstm = yaml.safe_load(open(train.HYPERPARAMS_DIR / "ppo_lstm.yml"))["GimBallIce-v0"]
    other = ("policy", "policy_kwargs")
    assert {k: v for k, v in lstm.items() if k not in other} == {k: v for k, v in base.items() if k not in other}
    assert lstm["policy"] == "MlpLstmPolicy"
    kw = train.eval_zoo_string(lstm["policy_kwargs"])
    assert {k: v for k, v in kw.items() if "lstm" not in k} == train.eval_zoo_string(base["policy_kwargs"])


@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_ship_and_zoo_enjoy_play_a_recurrent_run(tmp_path, hp_files, same_model):
    pytest.importorskip("rl_zoo3")
    from agents import ship

    log = tmp_path / "logs"
    run = train.main(
        [
            "--algo",
            "ppo_lstm",
            "--hyperparams",
            str(hp_files["lstm"]),
            "--log-dir",
            str(log),
            "--timesteps",
            "256",
            "--eval-freq",
            "128",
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
    dest = tmp_path / "agents" / "tiny_lstm"
    ship.main([str(run), str(dest)])
    same_model(dest / "ppo_lstm/GimBall-v0.zip", run / "best_model.zip")
    assert ev.SB3Policy(dest).recurrent
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "rl_zoo3.enjoy",
            "--algo",
            "ppo_lstm",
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
    assert "Loading running average" in out.stdout and "Episode Length 30" in out.stdout
