"""One call from a policy's name to a model acting in its own task.

    from agents import load_agent
    model, env = load_agent("ppo_point_mu0.2")       # a shipped agent, a run folder or a .zip
    obs = env.reset()
    action, _ = model.predict(obs, deterministic=True)

``env`` is an SB3 ``VecEnv`` of the agent's task (its run's ``config.yml`` env kwargs,
changed by ``env_kwargs=``), wrapped in the ``VecNormalize`` statistics saved with the
model, in evaluation mode (statistics frozen, rewards unnormalised). The plain SB3
way, which this does for you::

    env = DummyVecEnv([lambda: gym.make("GimBall-v0", **config["env_kwargs"])])
    env = VecNormalize.load("agents/ppo_point_mu0.2/ppo/GimBall-v0/vecnormalize.pkl", env)
    env.training, env.norm_reward = False, False
    model = PPO.load("agents/ppo_point_mu0.2/ppo/GimBall-v0.zip", env=env)

Loading unpickles code: load only files you trust.
"""

from __future__ import annotations

from pathlib import Path

from agents.runs import (
    frame_stack,
    load_model,
    load_stats,
    resolve_policy_files,
    run_config,
    trained_normalized,
    vec_env_wrapper,
)
from gimball_env.cli import UsageError, check_kwargs

AGENTS = Path(__file__).resolve().parent


def agent_path(name_or_path) -> Path:
    """A shipped agent's folder by name (``ppo_point_mu0.2``), else the path as given."""
    p = Path(name_or_path)
    if not p.exists() and (AGENTS / str(name_or_path)).is_dir():
        return AGENTS / str(name_or_path)
    return p


def load_agent(
    name_or_path,
    env_kwargs: dict | None = None,
    n_envs: int = 1,
    device: str = "cpu",
    render_mode: str | None = None,
    stats: Path | None = None,
    model: str = "best",
):
    """(model, env): the PPO (or RecurrentPPO) model and a VecEnv of its task with its VecNormalize
    statistics, and VecFrameStack when the run stacked observations. A recurrent model's
    ``predict`` takes and returns its LSTM state (``state=``, ``episode_start=``), as in SB3.
    ``model``: which of a run folder's models, ``"best"`` (its best evaluation's during training)
    or ``"final"`` (its last: what the baselines pipeline records); an agent folder holds one."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack, VecNormalize

    from agents.cli import make_env

    zip_path, found = resolve_policy_files(agent_path(name_or_path), model)
    stats = Path(stats) if stats is not None else found
    config, cfg_path = run_config(zip_path)
    task = dict((config or {}).get("env_kwargs") or {})
    task.update(env_kwargs or {})
    if render_mode is not None:
        task["render_mode"] = render_mode
    check_kwargs(task, "env_kwargs")
    env_id = (config or {}).get("env_id", "GimBall-v0")
    venv = DummyVecEnv([lambda: make_env(env_id, **task)] * n_envs)
    wrapper = vec_env_wrapper(config)
    if wrapper is not None:  # below VecNormalize, as train.py wrapped it (e.g. the residual controller)
        venv = wrapper(venv)
    if stats is not None:
        vn = load_stats(stats, "stats")
        if vn.obs_rms.mean.shape != venv.observation_space.shape:
            raise UsageError(
                f"{stats} holds statistics of observations of shape {vn.obs_rms.mean.shape}, the "
                f"task {task} gives {venv.observation_space.shape}"
            )
        venv = VecNormalize.load(str(stats), venv)
        venv.training, venv.norm_reward = False, False
    elif trained_normalized(config) is not False:
        raise UsageError(
            f"no VecNormalize statistics saved with {zip_path} ({cfg_path or 'no config.yml'}): pass stats=PATH"
        )
    n_stack = frame_stack(config)
    if n_stack > 1:  # the run stacked its normalised observations (the zoo's frame_stack)
        venv = VecFrameStack(venv, n_stack)
    model = load_model(zip_path, "agent", device=device, env=venv)
    return model, venv
