"""Sensing and acting like hardware: action latency, actuator lag, observation noise and pushes.

``action_latency=k`` makes each action reach the motors k env steps late, the motors idle
before the first one arrives. The reference is a second env without latency fed the same
actions shifted by hand: both must step the same physics, to the bit. A drawn latency
``(lo, hi)`` comes from the env's seeded RNG, after every other draw of the reset (so the
episode's path and floor are those of the same seed without latency), and the batch draws and
applies it as single envs do. ``observation_noise`` adds a per-episode bias and white noise to
the sensor entries only: the reference is a noiseless twin on the same seed and actions (the
noise is drawn after the physics and leaves it untouched), and the difference must have the
model's statistics.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import gimball_env  # noqa: F401
from gimball_env.sb3 import GimBallVecEnv

ACTIONS = (np.random.default_rng(0).uniform(-1, 1, (60, 2)) * 0.6).astype(np.float32)


def _batch_and_singles(kw: dict, seeds: list):
    """A GimBallVecEnv of ``seeds`` and one gym.make env per seed, all reset: their first
    observations are compared, and the pair is returned for stepping side by side."""
    venv = GimBallVecEnv.make("GimBall-v0", len(seeds), **kw)
    for i, s in enumerate(seeds):
        venv.seed_next(i, s)
    obs = venv.reset()
    singles = [gym.make("GimBall-v0", **kw) for _ in seeds]
    for i, (e, s) in enumerate(zip(singles, seeds)):
        assert np.array_equal(e.reset(seed=s)[0], obs[i])
    return venv, singles


def _step_side_by_side(venv, singles, seed: int, steps: int = 40):
    """The batch and the single envs under the same random commands: equal observations."""
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        act = (rng.uniform(-1, 1, (len(singles), 2)) * 0.5).astype(np.float32)
        obs, _, _, _ = venv.step(act)
        for i, e in enumerate(singles):
            assert np.array_equal(e.step(act[i])[0], obs[i])


@pytest.mark.parametrize("k", [1, 3])
def test_latency_k_delays_each_action_by_exactly_k_steps(k):
    late, now = gym.make("GimBall-v0", action_latency=k), gym.make("GimBall-v0")
    obs_late, _ = late.reset(seed=5)
    obs_now, _ = now.reset(seed=5)
    assert np.array_equal(obs_late, obs_now)
    for t, a in enumerate(ACTIONS):
        _, _, _, _, i_late = late.step(a)
        _, _, _, _, i_now = now.step(ACTIONS[t - k] if t >= k else np.zeros(2, np.float32))
        assert (i_late["x_position"], i_late["lean"], i_late["speed"]) == (
            i_now["x_position"],
            i_now["lean"],
            i_now["speed"],
        )
    # the commanded action is what the observation and the control cost see
    obs, *_, info = late.step(np.array([0.5, -0.25], np.float32))
    assert obs[list(late.unwrapped.obs_names).index("previous_drive")] == 0.5
    assert info["reward_ctrl"] == pytest.approx(-0.02 * (0.25 + 0.0625))


def test_a_drawn_latency_is_the_seeds_and_the_batch_applies_it_as_single_envs_do():
    kw = {"action_latency": (0, 4)}
    seeds = [1, 2, 3, 4]
    venv, singles = _batch_and_singles(kw, seeds)
    drawn = venv.engine.tasks.actuation.latency.tolist()
    assert drawn == [int(e.unwrapped._tasks.actuation.latency[0]) for e in singles] and len(set(drawn)) > 1
    plain = gym.make("GimBall-v0")  # the same seed's path without latency: the latency is drawn last
    plain.reset(seed=seeds[0])
    assert np.array_equal(plain.unwrapped.path.points, singles[0].unwrapped.path.points)
    _step_side_by_side(venv, singles, seed=1)


@pytest.mark.parametrize(
    "bad, words",
    [
        (-1, "action_latency"),
        (21, "action_latency"),
        ((3, 1), "lo <= hi"),
        ((0, 1, 2), "pair"),
        (1.5, "action_latency"),
    ],
)
def test_a_bad_latency_is_refused_naming_it(bad, words):
    with pytest.raises((TypeError, ValueError), match=words):
        gym.make("GimBall-v0", action_latency=bad)


def _noise(seed: int, steps: int = 2000, scale: float = 1.0):
    """(noisy - true observations) over ``steps`` steps of the robot standing (so that no episode
    ends early; the noise does not depend on the state), the true ones
    from a noiseless twin of the same seed fed the same actions; and the model's stds."""
    from gimball_env.observables import noise_scales

    noisy, true = (
        gym.make("GimBall-v0", observation_noise=scale, max_episode_steps=steps),
        gym.make("GimBall-v0", max_episode_steps=steps),
    )
    o1, _ = noisy.reset(seed=seed)
    o0, _ = true.reset(seed=seed)
    diff, a = [o1 - o0], np.zeros(2, np.float32)
    for _ in range(steps - 1):
        o1, _, t1, _, i1 = noisy.step(a)
        o0, _, t0, _, i0 = true.step(a)
        assert i1["x_position"] == i0["x_position"] and t1 == t0  # the physics, reward and info are the true ones
        if t1:
            break
        diff.append(o1 - o0)
    return np.array(diff), scale * noise_scales(noisy.unwrapped.obs_names)


# -- actuator lag ---------------------------------------------------------------------------------


def test_an_actuator_lag_is_the_first_order_step_response():
    """actuator_lag=tau: from rest, a held action a reaches the motors as a (1 - exp(-k dt / tau))
    after k env steps (the closed form of a first-order lag sampled each step; the recursion's
    rounding is ~1e-16 per step, 1e-12 leaves room for 40 of them and fails a wrong alpha, e.g.
    dt / tau, by 5 %); the physics is the no-lag twin's driven by those commands by hand, to the
    bit; the observation and the control cost see the commanded action."""
    import math

    tau, a = 0.12, np.array([0.8, -0.4], np.float32)
    lag, plain = gym.make("GimBall-v0", actuator_lag=tau), gym.make("GimBall-v0")
    assert np.array_equal(lag.reset(seed=3)[0], plain.reset(seed=3)[0])
    dt = lag.unwrapped.task.dt
    for k in range(1, 41):
        obs, _, _, _, info = lag.step(a)
        want = a.astype(float) * (1.0 - math.exp(-k * dt / tau))
        assert np.allclose(lag.unwrapped.data.ctrl, want, rtol=1e-12, atol=0.0), k
        _, _, _, _, ref = plain.step(lag.unwrapped.data.ctrl.copy())  # (float64: the command itself)
        assert (info["x_position"], info["lean"], info["speed"]) == (ref["x_position"], ref["lean"], ref["speed"])
    assert obs[list(lag.unwrapped.obs_names).index("previous_drive")] == pytest.approx(0.8)
    assert info["reward_ctrl"] == pytest.approx(-0.02 * (0.64 + 0.16))


def test_latency_then_lag_delays_the_step_response_by_k_steps():
    """action_latency=k with actuator_lag: the lagged response starts k steps late (motors idle
    before the first action arrives), the same numbers shifted."""
    a = np.array([1.0, 0.5], np.float32)
    both, lag = gym.make("GimBall-v0", actuator_lag=0.1, action_latency=2), gym.make("GimBall-v0", actuator_lag=0.1)
    both.reset(seed=1)
    lag.reset(seed=1)
    seen_both, seen_lag = [], []
    for _ in range(12):
        both.step(a)
        lag.step(a)
        seen_both.append(both.unwrapped.data.ctrl.copy())
        seen_lag.append(lag.unwrapped.data.ctrl.copy())
    assert np.array_equal(seen_both[:2], np.zeros((2, 2))) and np.array_equal(seen_both[2:], seen_lag[:-2])


def test_a_drawn_lag_is_the_seeds_and_the_batch_applies_it_as_single_envs_do():
    kw = {"actuator_lag": (0.02, 0.3), "action_latency": (0, 2)}
    seeds = [1, 2, 3, 4]
    venv, singles = _batch_and_singles(kw, seeds)
    drawn = venv.engine.tasks.actuation.lag_alpha.tolist()
    assert drawn == [float(e.unwrapped._tasks.actuation.lag_alpha[0]) for e in singles] and len(set(drawn)) == len(
        seeds
    )
    dt = singles[0].unwrapped.task.dt
    assert all(-np.expm1(-dt / 0.02) >= x >= -np.expm1(-dt / 0.3) for x in drawn)  # tau within (0.02, 0.3)
    plain = gym.make("GimBall-v0", action_latency=(0, 2))  # the lag is drawn after everything else
    plain.reset(seed=seeds[0])
    assert np.array_equal(plain.unwrapped.path.points, singles[0].unwrapped.path.points)
    assert plain.unwrapped._tasks.actuation.latency[0] == singles[0].unwrapped._tasks.actuation.latency[0]
    _step_side_by_side(venv, singles, seed=2)


@pytest.mark.parametrize(
    "bad, words",
    [
        (-0.1, "actuator_lag"),
        (1.5, "actuator_lag"),
        ((0.3, 0.1), "lo <= hi"),
        ((0.1, 0.2, 0.3), "pair"),
        ("fast", "actuator_lag"),
    ],
)
def test_a_bad_lag_is_refused_naming_it(bad, words):
    with pytest.raises((TypeError, ValueError), match=words):
        gym.make("GimBall-v0", actuator_lag=bad)


@pytest.mark.slow  # (2000 steps: 2 s; docs/testing.md)
def test_the_noise_has_the_models_statistics():
    """Over 2000 steps of one episode: each noised entry's difference from the truth has the
    model's std (a sample std of 2000 normals is within 5 % of the true one: 3 standard errors,
    1/sqrt(2N) = 1.6 % each) and a constant bias within +-std/2 (the episode's draw), its mean
    within 0.1 std of that bias (4.5 standard errors of a mean, std/sqrt(N)); the entries the
    model leaves alone are exact."""
    diff, sigma = _noise(seed=7)
    assert len(diff) == 2000
    noised = sigma > 0
    assert noised.sum() == 22 and (diff[:, ~noised] == 0).all()  # 6 rates, 5 angles, 2 speeds, 9 path entries
    std = diff[:, noised].std(axis=0)
    assert np.all(np.abs(std / sigma[noised] - 1) < 0.05), std / sigma[noised]
    bias = diff[:, noised].mean(axis=0)
    assert np.all(np.abs(bias) <= 0.5 * sigma[noised] + 0.1 * sigma[noised])
    other, _ = _noise(seed=8, steps=200)  # another episode: another bias
    assert not np.allclose(other[:, noised].mean(axis=0), bias, atol=0.05 * sigma[noised].min())


def test_the_same_seed_gives_the_same_noise_and_the_batch_draws_it_as_single_envs():
    kw = {"observation_noise": 2.0, "friction": (0.05, 1.0)}
    a, b = gym.make("GimBall-v0", **kw), gym.make("GimBall-v0", **kw)
    assert np.array_equal(a.reset(seed=4)[0], b.reset(seed=4)[0])
    for act in ACTIONS[:20]:
        assert np.array_equal(a.step(act)[0], b.step(act)[0])
    venv, singles = _batch_and_singles(kw, [1, 2, 3])
    _step_side_by_side(venv, singles, seed=2)


@pytest.mark.parametrize("bad", [-0.1, 11.0, float("nan"), "1", True])
def test_a_bad_noise_scale_is_refused_naming_it(bad):
    with pytest.raises((TypeError, ValueError), match="observation_noise"):
        gym.make("GimBall-v0", observation_noise=bad)


def test_pushes_change_the_trajectory_reproducibly_and_the_batch_pushes_as_single_envs():
    """pushes=2 per second (impulses 0.5-2 N s): the robot standing on zero commands is moved,
    the same seed pushes it the same way, no force is left on the shell after a step, and the
    batch draws and applies the pushes as single envs do (compared until an episode ends: the
    batch then resets it)."""
    kw = {"pushes": 2.0}
    pushed, again, still = (gym.make("GimBall-v0", **k) for k in (kw, kw, {}))
    for e in (pushed, again, still):
        e.reset(seed=2)
    a, b, c = [], [], []
    for _ in range(25):
        z = np.zeros(2, np.float32)
        a.append(pushed.step(z)[4]["x_position"])
        b.append(again.step(z)[4]["x_position"])
        c.append(still.step(z)[4]["x_position"])
        assert not pushed.unwrapped.data.xfrc_applied.any()
    assert a == b and max(abs(p - q) for p, q in zip(a, c)) > 0.02  # 2 cm: a push (rounding would be 1e-15 m)
    venv, singles = _batch_and_singles(kw, [1, 2, 3])
    rng = np.random.default_rng(3)
    live = [True] * 3
    for _ in range(40):
        act = (rng.uniform(-1, 1, (3, 2)) * 0.3).astype(np.float32)
        obs, _, dones, _ = venv.step(act)
        for i, e in enumerate(singles):
            if live[i]:
                o, _, term, trunc, _ = e.step(act[i])
                live[i] = not (term or trunc)
                if live[i]:
                    assert np.array_equal(o, obs[i])


@pytest.mark.parametrize(
    "bad, words",
    [
        (-1.0, "pushes"),
        (11.0, "pushes"),
        ({"rate": 1, "force": 2}, "pushes"),
        ({"rate": 1, "impulse": (2.0, 1.0)}, "lo <= hi"),
        ("often", "pushes"),
    ],
)
def test_bad_pushes_are_refused_naming_them(bad, words):
    with pytest.raises((TypeError, ValueError), match=words):
        gym.make("GimBall-v0", pushes=bad)
