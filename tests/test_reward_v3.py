"""The v3 reward (``reward_form="progress"``): each term against its formula, and its return against the score.

The formula test recomputes every term from the measured quantities in ``info``, the action,
the reset's path progress and the profile the env plans with (``env.reference``, read at the
robot's own sample), so a term paid against the wrong speed or to the wrong robot fails it.
The ordering tests play the scripted behaviours of :mod:`agents.behaviours` (the ways to game
a reward) against the oracle on validation paths: the full table is
``benchmarks/reward_order.py``'s (benchmarks/results/reward_order.md).
"""

import math

import gymnasium as gym
import numpy as np
import pytest

import gimball_env
from gimball_env.contact import SLIP_SPEED_THRESHOLD
from agents.model_based import ModelBasedController
from gimball_env.env import REWARD_TERMS, GimBallEnv

V3 = {**gimball_env.V3_REWARD, **gimball_env.V3_STEP}  # the v3 tasks' reward on their step
# written here, not imported: the formula's constants as the docs state them
OVERSPEED_COST = 2.0  # each m/s above the speed asked for costs twice what one below earns
REFERENCE_SHARE = 0.9  # the success rule's share of the reference distance (agents.protocol.SUCCESS_REFERENCE)
LAG_CAP = 2.0  # the lag charged a step standing still; m: the due distance below which the shortfall is its share of it
HORIZON = 600  # steps: the episode the v3 tasks know (30 s at 50 ms)
FINAL_POWER, FINAL_EPS = 0.25, 1e-3  # the final shortfall's cost, ((s + e)^p - e^p) / ((1 + e)^p - e^p)


def _share(due, covered):
    """The lag's charge a step: LAG_CAP x the share of the due distance short, b / max(due,
    LAG_CAP) in [0, 1] (b = due - covered)."""
    return LAG_CAP * min(max(due - covered, 0.0) / max(due, LAG_CAP), 1.0)


def _potential(due, covered, steps):
    """The lag's potential after ``steps`` steps: LAG_CAP x min(steps, HORIZON) x the cost of
    the share of the due distance short, ((s + e)^p - e^p) / ((1 + e)^p - e^p)."""
    share = _share(due, covered) / LAG_CAP
    e, p = FINAL_EPS, FINAL_POWER
    cost = ((share + e) ** p - e**p) / ((1 + e) ** p - e**p)
    return LAG_CAP * min(steps, HORIZON) * cost


def _v3_env(**kwargs):
    return GimBallEnv(
        **{**V3, "path": "circle", "path_radius": 3.0, "friction": 0.05, "reset_noise_scale": 0.05, **kwargs}
    )


def _expected(env, info, action, start, steps, early, before):
    """Every v3 term from its formula (gimball_env.scoring.reward_terms' docstring), written here
    again, and the lag's potential after the step (``before``: before it); the lag is the share
    of the due distance short this step and the potential's rise; at an early end, each cost of
    standing still where it ended charged for the rest of the horizon (600 steps): the lag's
    share at each step to it and the potential there, from the profile's distances
    (env.reference_distance_at, the accessor a stored record is scored with)."""
    w, v_t = env.task.weights, env.target_speed
    v_s, v_r = info["path_speed"], info["reference_speed"]
    u = (min(v_s, v_r) - OVERSPEED_COST * max(v_s - v_r, 0.0)) / v_t
    slipping = 1.0 if info["slip_speed"] > SLIP_SPEED_THRESHOLD else 0.0
    rest = HORIZON - steps if early else 0
    covered = info["progress"] - start
    due = REFERENCE_SHARE * info["reference_distance"]
    after = _potential(due, covered, steps)
    lag = _share(due, covered) + after - before  # the share short this step, and the potential's rise
    if early:  # standing still from here to the horizon: each step's share, and the potential there
        dues = [REFERENCE_SHARE * env.reference_distance_at(k * env.dt) for k in range(steps + 1, HORIZON + 1)]
        lag += sum(_share(d, covered) for d in dues)
        stand = _potential(dues[-1], covered, HORIZON)
        lag, after = lag + stand - after, stand
    return {
        "cross_track": -w["cross_track"]
        * (1.0 - math.exp(-((info["cross_track_error"] / env.tracking_scale) ** 2)))
        * (1 + rest),
        "heading": -w["heading"] * (1.0 - math.cos(info["heading_error"])) * (1 + rest),
        "progress": w["progress"] * u,
        "slip": -w["progress"] * max(u, 0.0) * slipping - w["slip"] * info["slip_speed"] - w["slipping"] * slipping,
        "spin": -w["spin"] * abs(info["spin_slip"]),
        "ctrl": -w["ctrl"] * float(action @ action),
        "lag": -w["lag"] * lag,
        "termination": -w["termination"] * (1.0 if early else 0.0),
    }, after


@pytest.mark.parametrize("reverse", [False, True], ids=["lively", "off the path"])
def test_each_v3_term_is_its_formula_with_the_speed_asked_at_the_robots_own_position(reverse):
    """A lively episode (a sinusoidal drive and tilt at a 1 m/s target on a mu = 0.05 circle of
    2 m: off the path, turned, sliding, faster and slower than the profile, until it leaves the
    path) and one that drives off the path at full tilt at once (the end's charge). Each term equals its formula, where the speed asked
    for is the profile's at the robot's closest sample (env.reference, as the oracle reads it),
    not at the episode's time; the terms sum to the reward."""
    env = _v3_env(path_radius=2.0, target_speed=1.0)
    env.reset(seed=3)
    start = env.path_progress
    seen = {t: 0.0 for t in REWARD_TERMS}
    over, potential = 0, 0.0
    for i in range(1, 601):
        if reverse:
            a = np.array([0.6, 1.0])
        else:
            a = np.array([0.7 + 0.3 * math.sin(0.05 * i), 0.4 * math.sin(0.03 * i)])
        obs, r, term, trunc, info = env.step(a)
        # the speed asked for: the profile at the robot's own sample
        assert info["reference_speed"] == env.reference.speed[env.path_index]
        expect, potential = _expected(env, info, np.clip(a, -1, 1), start, i, term, potential)
        for t in REWARD_TERMS:
            # rel 1e-9, abs 1e-9: the same double arithmetic in another order (the lag: a difference
            # of potentials of up to 1200, so its absolute rounding is of 1e-13)
            assert info[f"reward_{t}"] == pytest.approx(expect[t], rel=1e-9, abs=1e-9), (t, i)
            seen[t] = max(seen[t], abs(expect[t]))
        assert r == pytest.approx(sum(info[f"reward_{t}"] for t in REWARD_TERMS), rel=1e-12, abs=1e-12)
        over += info["path_speed"] > info["reference_speed"] + 0.05
        if term or trunc:
            break
    if reverse:
        assert term and i < 200 and seen["termination"] == gimball_env.V3_REWARD["termination_weight"]
        assert -info["reward_lag"] > 100.0  # the lag of standing still for the rest: hundreds of steps' worth
    else:
        assert over > 20  # it ran faster than the profile asked: the overspeed cost was exercised
        for t in REWARD_TERMS:
            assert seen[t] > 1e-3, (t, seen[t])


def test_a_robot_standing_on_the_path_earns_nothing_but_its_lag():
    """The v2 flaw: cross-track and heading were paid whether or not the robot moved. On v3
    they are costs, and a robot that never moves earns no tracking, heading or progress income
    (none of the three sums to more than 1e-3 over 200 steps; the reset's noise rolls it by
    millimetres, which the progress term pays as distance over v_t dt: under 1 of it is under
    5 cm) and pays the lag of a reference that leaves it behind."""
    env = gym.make("GimBallFast-v3", friction=0.5, contact_model="point")
    env.reset(seed=5)
    total = {t: 0.0 for t in REWARD_TERMS}
    for _ in range(200):
        *_, info = env.step(np.zeros(2, np.float32))
        for t in REWARD_TERMS:
            total[t] += info[f"reward_{t}"]
    for t in ("cross_track", "heading", "progress"):
        assert total[t] < 1e-3, (t, total[t])
    assert abs(total["progress"]) < 1.0
    assert total["lag"] < -100.0


def test_the_lag_charges_the_share_short_and_the_final_shortfall_and_pays_a_slow_robot_for_what_it_covers():
    """The lag has two parts: each step, 2 x the share of the due distance (0.9 x the reference
    distance) short, and the cost of the final shortfall, 1200 x ((s + e)^p - e^p) / ((1 + e)^p
    - e^p), s the share short at the end, charged as a potential's rise. Played on one validation
    path and summed against hand computations from the episode's own distances:

    - standing still pays both in full: about 2 a step, and 1200 (rel 1e-9);
    - creeping at half the profile covers 0.5 of the reference, 1 - 0.5 / 0.9 = 0.44 short: it
      pays 0.44 of the per-step part and 0.78 of the final one, 0.6-0.7 of what standing still
      pays in all. The lag first capped flat at 2 m a step charged every robot more than 2 m
      behind as much as one standing still: creeping saved 3 % of it, and PPO stood still;
    - starting 2 s late and then driving as the oracle ends above 0.9 of the reference (0.93 in
      benchmarks/results/reward_order.md): the final part charges it nothing (within 1e-6),
      though it was behind for 20 s.

    One env plays the three, reset between them: each episode's lag starts from nothing."""
    from agents.behaviours import behaviours

    e, p = FINAL_EPS, FINAL_POWER
    cost = lambda s: ((s + e) ** p - e**p) / ((1 + e) ** p - e**p)  # noqa: E731
    lag, per_step, final_share = {}, {}, {}
    env = gym.make("GimBallFast-v3", friction=1.0, contact_model="point")
    for name in ("stand_still", "creep", "late_2s"):
        policy = ModelBasedController(speed_scale=0.5) if name == "creep" else behaviours()[name]
        obs, _ = env.reset(seed=500_000_003)
        policy.reset(env.unwrapped)
        start, lag[name], per_step[name] = env.unwrapped.path_progress, 0.0, 0.0
        for _ in range(HORIZON):
            obs, _, term, trunc, info = env.step(policy(obs, env.unwrapped))
            lag[name] += info["reward_lag"]
            due, covered = REFERENCE_SHARE * info["reference_distance"], info["progress"] - start
            per_step[name] += _share(due, covered)
            assert not term
        final_share[name] = _share(due, covered) / LAG_CAP
    for name in lag:  # rel 1e-9: sums of the same doubles in another order
        assert lag[name] == pytest.approx(-per_step[name] - 1200.0 * cost(final_share[name]), rel=1e-9), name
    assert final_share["stand_still"] > 0.999 and per_step["stand_still"] > 1100.0
    assert 0.6 < lag["creep"] / lag["stand_still"] < 0.7, lag
    assert final_share["late_2s"] == 0.0 and abs(lag["late_2s"] + per_step["late_2s"]) < 1e-6, lag


def test_v3_validates_its_arguments():
    with pytest.raises(ValueError, match="reward_form"):
        GimBallEnv(reward_form="multiplicative")
    with pytest.raises(ValueError, match="lag_form"):
        GimBallEnv(lag_form="uncapped")
    for name in ("lag_weight", "slipping_weight", "termination_weight"):
        with pytest.raises(ValueError, match=name):
            GimBallEnv(**{name: -1.0})


def _returns(env_id: str, contact: str, mu: float, seed: int, names) -> dict:
    from agents.behaviours import behaviours
    from agents.reference_check import oracle_episode

    env = gym.make(env_id, contact_model=contact, friction=mu)
    pols = behaviours(zoned=env.unwrapped.task.friction_zones is not None)
    out = {n: oracle_episode(env, seed, policy=pols[n]) for n in names}
    env.close()
    return out


# one validation path of the tight bucket (the first seed from 5 x 10^8 whose path bends at
# over 0.7 /m), found by agents.protocol.held_out_set("GimBallFast-v3", {}, 1, VALIDATION_SEED)
TIGHT_VALIDATION_SEED = 500000002


def test_the_tight_seed_is_a_validation_path_of_the_tight_bucket():
    from agents.protocol import VALIDATION_SEED, held_out_set

    assert held_out_set("GimBallFast-v3", {}, 1, start=VALIDATION_SEED)["tight"] == [TIGHT_VALIDATION_SEED]


ALL = (
    "oracle",
    "creep_0.6",
    "creep_0.8",
    "overspeed_1.1",
    "overspeed_1.25",
    "target_speed",
    "stand_still",
    "late_2s",
    "late_5s",
    "offset_4cm",
    "leave_path",
)


@pytest.mark.parametrize("contact, mu", [("point", 0.05), pytest.param("patch", 1.0, marks=pytest.mark.slow)])
def test_on_v3_the_oracle_out_earns_every_gaming_behaviour_and_an_early_end_never_pays(contact, mu):
    """On a tight validation path every behaviour earns less than the oracle; standing still
    earns at most 5 % of it (it pays the lag: far below 0), and so does driving off the path at
    once, the early end that a mostly negative per-step reward invites (its end is charged the
    lag of standing still to the horizon: the formula test holds that charge).
    The same episodes on v2 (the same physics) pay standing still over half the oracle's
    return: the defect v3 removes. Margins: the closest behaviour (offset_4cm, 0.88 of the
    oracle in benchmarks/results/reward_order.md) is 5 % below it on this path, far above the
    rounding spread of a return across machines (below 0.1 %)."""
    v3 = _returns("GimBallFast-v3", contact, mu, TIGHT_VALIDATION_SEED, ALL)
    oracle = v3["oracle"]["env"]
    assert oracle > 0
    for name, ep in v3.items():
        if name != "oracle":
            assert ep["env"] < 0.99 * oracle, (name, ep["env"], oracle)
    assert v3["stand_still"]["env"] <= 0.05 * oracle
    assert v3["leave_path"]["env"] <= 0.05 * oracle and v3["leave_path"]["terminated"]
    v2 = _returns("GimBallFast-v2", contact, mu, TIGHT_VALIDATION_SEED, ("oracle", "stand_still"))
    assert v2["stand_still"]["env"] > 0.5 * v2["oracle"]["env"]


@pytest.mark.slow
def test_on_ice_v3_the_oracle_out_earns_the_oracle_blind_to_the_zones():
    """Sliding through a zone earns less than slowing before it: on ice validation paths where
    the zone-blind oracle slides (more than 5 % of its time slipping: it fails the rule), it
    earns less than the oracle, which slows for the zones."""
    from agents.protocol import VALIDATION_SEED, held_out_set

    seeds = held_out_set("GimBallIce-v3", {}, 3, start=VALIDATION_SEED)["tight"]
    slid = 0
    for seed in seeds:
        got = _returns("GimBallIce-v3", "point", 0.2, seed, ("oracle", "zone_blind"))
        if got["zone_blind"]["slipping"] > 0.05:
            slid += 1
            assert got["zone_blind"]["env"] < 0.9 * got["oracle"]["env"], seed
        assert got["zone_blind"]["env"] <= got["oracle"]["env"] + 1e-3 * abs(got["oracle"]["env"]), seed
    assert slid >= 1  # (the paths were chosen by the bucket rule; at least one met a zone that binds)


def test_an_early_ends_charge_leaves_the_robots_path_as_it_was():
    """The end's lag needs the profile up to the horizon, past the end of the path the robot has
    so far: it is computed on a grown copy. Growing the robot's own path there would re-lay the
    batch's PathTable under the rows the step still reads for the other robots (their target
    markers) and change what a robot that is not reset sees."""
    env = _v3_env(path="random", max_curvature=0.5, friction=0.5)
    env.reset(seed=3)
    for _ in range(600):
        length, profile = env.path.length, env.reference
        *_, term, trunc, info = env.step(np.array([0.6, 1.0]))
        if term or trunc:
            break
    assert term and info["reward_lag"] < -50.0  # an early end whose charge needed the horizon's profile
    assert env.path.length == length and env.reference is profile
