"""agents.rollout.play: the episodes of a batch are the one-env loop's, to the bit.

The reference is the plain loop SB3 documents: ``DummyVecEnv`` of one ``gym.make`` env in the
run's ``VecNormalize`` and ``VecFrameStack``, ``model.predict`` with ``episode_start``, one
episode after another, each seeded (``play(..., n_envs=1)``; it reproduces byte for byte what
the protocol's and agents.evaluate's own loops measured before they ran on a batch, checked at
the change).  The batch (``GimBallVecEnv``, several episodes side
by side, each env taking the next seed as its episode ends) must give the same episodes: the
same seeds, the same LSTM state or frame stack per env, the same task code (``tests/
test_vector.py``).  No tolerance: a wrong seed order, a state carried across an episode's end
or a stack not cleared shows as a different number.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import gimball_env  # noqa: F401
from agents import protocol as pr
from agents.evaluate import SB3Policy, make_policy
from agents.load import AGENTS
from agents.rollout import play
from tests.test_train import QUIET, SMALL


def _metrics(eps):
    return [json.dumps(pr.episode_metrics(ep), sort_keys=True) for ep in eps]


def _columns(eps):
    return [{k: v.tolist() for k, v in ep.columns.items()} for ep in eps]


@pytest.mark.parametrize(
    ("agent", "env_id", "contact"),
    [
        ("ppo_robust", "GimBallFast-v0", "patch"),
        pytest.param("ppo_lstm_ice", "GimBallIce-v0", "point", marks=pytest.mark.slow),
    ],
)  # (the LSTM's: 3 s)
def test_a_batch_of_episodes_is_the_one_env_loop_to_the_bit(agent, env_id, contact):
    """A shipped MLP and the shipped LSTM (its state per env) on a low-mu cell: 5 seeds in a
    batch of 3 (so that two envs take a second seed mid-run) against one env at a time:
    every step's columns, returns and protocol metrics equal."""
    policy = SB3Policy(AGENTS / agent)
    kw = {**policy.task, "friction": 0.05, "contact_model": contact, "max_episode_seconds": 8.0}
    seeds = [5003, 5000, 5004, 5001, 5002]
    one = play(policy, env_id, kw, seeds, n_envs=1)
    batch = play(policy, env_id, kw, seeds, n_envs=3)
    assert [ep.seed for ep in batch] == seeds
    assert _columns(batch) == _columns(one)
    assert [ep.return_ for ep in batch] == [ep.return_ for ep in one]
    assert _metrics(batch) == _metrics(one)
    # the episodes differ from one another (so equal lists are not one episode repeated)
    assert len({ep.return_ for ep in one}) == len(seeds)


@pytest.mark.slow  # (trains a tiny run)
def test_a_frame_stacked_policy_clears_each_envs_stack_at_its_episodes_start(tmp_path):
    """A tiny frame-stacked run (3 observations): the batch's VecFrameStack clears env i's
    stack when its episode ends, as the one-env loop's reset does; 4 seeds in a batch of 2."""
    import yaml

    import train

    hp = tmp_path / "stack.yml"
    hp.write_text(yaml.safe_dump({"GimBall-v0": {**SMALL["GimBall-v0"], "frame_stack": 3}}))
    run = train.main(
        [
            "--hyperparams",
            str(hp),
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
    policy = SB3Policy(run)
    assert policy.frame_stack == 3
    kw = {"path": "circle", "max_episode_seconds": 3.0, "max_path_error": 0.3}
    seeds = [11, 12, 13, 14]
    assert _columns(play(policy, "GimBall-v0", kw, seeds, n_envs=2)) == _columns(
        play(policy, "GimBall-v0", kw, seeds, n_envs=1)
    )


def test_rows_together_differ_only_in_the_networks_rounding():
    """rowwise=False puts a batch's rows through the network at once: MKL rounds some actions
    differently in their last bits, so the episodes are the loop's only within closed-loop
    spread; on the default task's easy cell (mu = 1, point) that spread is tiny (the cross-
    track means agree to 1e-5 relative: measured 1e-8 here; a wrong env-to-seed mapping is off
    by order 1)."""
    policy = make_policy(str(AGENTS / "ppo_point_mu0.2"))
    kw = {**policy.task, "friction": 1.0, "contact_model": "point", "max_episode_seconds": 6.0}
    seeds = [1000, 1001, 1002, 1003]
    exact = play(policy, "GimBall-v0", kw, seeds, n_envs=4)
    fast = play(policy, "GimBall-v0", kw, seeds, n_envs=4, rowwise=False)
    a = [pr.episode_metrics(ep)["cross_track"] for ep in exact]
    b = [pr.episode_metrics(ep)["cross_track"] for ep in fast]
    np.testing.assert_allclose(b, a, rtol=1e-5)
    assert len(set(a)) == len(a)


def test_a_controller_plays_one_env_per_episode_with_the_same_recorder():
    """The model-based controller (which reads the env) through play: the recorder's episode
    equals a hand-written gym loop's cross-track and return on the same seed."""
    import gymnasium as gym

    policy = make_policy("model-based")
    kw = {"friction": 0.2, "max_episode_seconds": 3.0}
    (ep,) = play(policy, "GimBallFast-v0", kw, [7])
    env = gym.make("GimBallFast-v0", **kw)
    obs, _ = env.reset(seed=7)
    u = env.unwrapped
    policy.reset(u)
    xte, total, done = [], 0.0, False
    while not done:
        obs, r, term, trunc, info = env.step(policy(obs, u))
        xte.append(info["cross_track_error"])
        total += r
        done = term or trunc
    assert ep.columns["cross_track_error"].tolist() == xte and ep.return_ == total and ep.steps == len(xte)


@pytest.mark.parametrize("agent", ["ppo_robust", "ppo_lstm_ice"])
def test_a_policy_called_as_the_viewer_calls_it_plays_the_one_env_loops_episode(agent):
    """agents.enjoy drives a gym env with ``policy(obs, env)`` (normalised and, for the LSTM,
    its state carried by the same SB3 code, one env at a time): the episode it watches is
    play's one-env loop's, to the bit, so the viewer shows what the evaluators scored."""
    import gymnasium as gym

    policy = SB3Policy(AGENTS / agent)
    env_id = policy.env_id or "GimBall-v0"
    kw = {**policy.task, "friction": 0.1, "max_episode_seconds": 6.0}
    (ep,) = play(policy, env_id, kw, [4242], n_envs=1)
    env = gym.make(env_id, **kw)
    obs, _ = env.reset(seed=4242)
    u = env.unwrapped
    policy.reset(u)
    xte, slip, done = [], [], False
    while not done:
        obs, r, term, trunc, info = env.step(policy(obs, u))
        xte.append(info["cross_track_error"])
        slip.append(info["slip_speed"])
        done = term or trunc
    assert ep.columns["cross_track_error"].tolist() == xte and ep.columns["slip_speed"].tolist() == slip


@pytest.mark.slow  # (12 cells, each played two ways: see docs/testing.md's tiers)
def test_the_protocols_records_from_the_batch_equal_the_one_env_loops_to_the_byte():
    """run_protocol on a batch (the default) against n_envs=1, a shipped agent over every
    friction and contact cell of two curvature buckets (2 seeds each, 4 s episodes): the
    cells' arrays, rendered as the record's JSON, are the same bytes."""
    policy = SB3Policy(AGENTS / "ppo_robust")
    task = {k: v for k, v in policy.task.items() if k not in ("friction", "contact_model")}
    task["max_episode_seconds"] = 4.0
    seeds = {"gentle": [10**9, 10**9 + 1], "tight": [10**9 + 2, 10**9 + 3]}
    batch = pr.run_protocol([policy], "GimBallFast-v0", task, 2, seeds=seeds)
    one = pr.run_protocol([policy], "GimBallFast-v0", task, 2, seeds=seeds, n_envs=1)

    def record(cells):
        return json.dumps(
            [(c.curvature, c.friction, c.contact_model, {k: v.tolist() for k, v in c.per_run.items()}) for c in cells],
            sort_keys=True,
        )

    assert len(batch) == 12 and record(batch) == record(one)


def test_a_seed_given_twice_is_played_twice_and_the_batch_ends():
    """Seeds are episodes, not keys: [5, 6, 5] gives three episodes, the first and last the same,
    in a batch of 2 (a seed list with repeats once left the batch waiting for an episode that
    had already been filed under its seed)."""
    policy = SB3Policy(AGENTS / "ppo_point_mu0.2")
    kw = {**policy.task, "max_episode_seconds": 2.0}
    eps = play(policy, "GimBall-v0", kw, [5, 6, 5], n_envs=2)
    assert [ep.seed for ep in eps] == [5, 6, 5]
    assert _columns(eps[:1]) == _columns(eps[2:]) != _columns(eps[1:2])
