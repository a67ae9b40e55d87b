"""Acting like hardware: action latency (issue: toward the real robot).

``action_latency=k`` makes each action reach the motors k env steps late, the motors idle
before the first one arrives. The reference is a second env without latency fed the same
actions shifted by hand: both must step the same physics, to the bit. A drawn latency
``(lo, hi)`` comes from the env's seeded RNG, after every other draw of the reset (so the
episode's path and floor are those of the same seed without latency), and the batch draws and
applies it as single envs do.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import gimball_env  # noqa: F401
from gimball_env.sb3 import GimBallVecEnv

ACTIONS = (np.random.default_rng(0).uniform(-1, 1, (60, 2)) * 0.6).astype(np.float32)


@pytest.mark.parametrize("k", [1, 3])
def test_latency_k_delays_each_action_by_exactly_k_steps(k):
    late, now = gym.make("GimBall-v0", action_latency=k), gym.make("GimBall-v0")
    obs_late, _ = late.reset(seed=5)
    obs_now, _ = now.reset(seed=5)
    assert np.array_equal(obs_late, obs_now)
    for t, a in enumerate(ACTIONS):
        _, _, _, _, i_late = late.step(a)
        _, _, _, _, i_now = now.step(ACTIONS[t - k] if t >= k else np.zeros(2, np.float32))
        assert (i_late["x_position"], i_late["lean"], i_late["speed"]) == (i_now["x_position"], i_now["lean"], i_now["speed"])
    # the commanded action is what the observation and the control cost see
    obs, *_ , info = late.step(np.array([0.5, -0.25], np.float32))
    assert obs[list(late.unwrapped.obs_names).index("previous_drive")] == 0.5
    assert info["reward_ctrl"] == pytest.approx(-0.02 * (0.25 + 0.0625))


def test_a_drawn_latency_is_the_seeds_and_the_batch_applies_it_as_single_envs_do():
    kw = {"action_latency": (0, 4)}
    seeds = [1, 2, 3, 4]
    venv = GimBallVecEnv.make("GimBall-v0", len(seeds), **kw)
    for i, s in enumerate(seeds):
        venv.seed_next(i, s)
    venv.reset()
    singles = [gym.make("GimBall-v0", **kw) for _ in seeds]
    for e, s in zip(singles, seeds):
        e.reset(seed=s)
    drawn = venv.engine.tasks.latency.tolist()
    assert drawn == [int(e.unwrapped._tasks.latency[0]) for e in singles] and len(set(drawn)) > 1
    plain = gym.make("GimBall-v0")  # the same seed's path without latency: the latency is drawn last
    plain.reset(seed=seeds[0])
    assert np.array_equal(plain.unwrapped.path.points, singles[0].unwrapped.path.points)
    rng = np.random.default_rng(1)
    for _ in range(40):
        a = (rng.uniform(-1, 1, (len(seeds), 2)) * 0.5).astype(np.float32)
        obs, _, _, _ = venv.step(a)
        for i, e in enumerate(singles):
            assert np.array_equal(e.step(a[i])[0], obs[i])


@pytest.mark.parametrize("bad, words", [(-1, "action_latency"), (21, "action_latency"), ((3, 1), "lo <= hi"),
                                        ((0, 1, 2), "pair"), (1.5, "action_latency")])  # fmt: skip
def test_a_bad_latency_is_refused_naming_it(bad, words):
    with pytest.raises((TypeError, ValueError), match=words):
        gym.make("GimBall-v0", action_latency=bad)
