"""The held-out test protocol (agents/protocol.py): a fixed test set, its success rule, its intervals."""

from __future__ import annotations

import json
import math

import gymnasium as gym
import numpy as np
import pytest

from agents import evaluate as ev
from agents import protocol as pr
from gimball_env.params import RobotParams


def test_the_success_rule_on_hand_made_episodes():
    """Protocol v2: ran to its limit, mean |cross-track| <= 5 cm, >= 90 % of the reference
    distance, slipping on <= 5 % of its time: all four, the bounds included. A missing input
    gives NaN (not scored) unless the episode ended early, which fails whatever the rest."""
    assert pr.success(False, 0.05, 0.9, 0.05) == 1.0
    assert pr.success(False, 0.0, 1.3, 0.0) == 1.0
    assert pr.success(True, 0.0, 1.0, 0.0) == 0.0  # ended early: off the path or fallen
    assert pr.success(False, 0.0501, 1.0, 0.0) == 0.0  # tracked too loosely
    assert pr.success(False, 0.01, 0.899, 0.0) == 0.0  # too slow for the floor's feasible speed
    assert pr.success(False, 0.01, 1.0, 0.0501) == 0.0  # slid: anywhere on the floor
    assert pr.success(False, math.inf, 1.0, 0.0) == 0.0  # an unstable first step leaves no cross-track at all
    assert math.isnan(pr.success(False, 0.01, math.nan, 0.0))  # a v1 record without its reference distance
    assert pr.success(True, 0.01, math.nan, 0.0) == 0.0
    np.testing.assert_array_equal(pr.success([0, 0, 1], [0.01, 0.06, 0.0], [1.0, 1.0, 1.0], [0.0, 0.0, 0.0]), [1, 0, 0])
    # protocol v1's rule, still scored for comparison: the schedule, and no slip clause
    assert pr.success_v1(False, 0.05, 0.9) == 1.0 and pr.success_v1(False, 0.01, 0.899) == 0.0


def test_success_without_sliding_on_hand_made_episodes():
    """A success counts without sliding when it slipped on at most 5 % of its time on the zones,
    the bound included, or met no zone (NaN); a failure never counts."""
    success = [1.0, 1.0, 1.0, 1.0, 0.0, 0.0]
    zone = [0.0, 0.05, 0.0501, math.nan, 0.0, math.nan]
    np.testing.assert_array_equal(pr.clean_success(success, zone), [1, 1, 0, 1, 0, 0])


def test_the_test_set_is_fixed_bucketed_and_disjoint_from_training():
    """The same seeds and paths on every machine (the hash pins the points to 1e-6 m);
    every seed's path really has its bucket's largest curvature (recomputed here); the
    seeds start at 10^9, and train.py refuses seeds that could reach them."""
    seeds = pr.held_out_set("GimBallFast-v0", {}, 3)
    assert seeds == {
        "gentle": [1000000011, 1000000013, 1000000020],
        "medium": [1000000000, 1000000001, 1000000002],
        "tight": [1000000003, 1000000006, 1000000007],
    }
    assert pr.held_out_hash("GimBallFast-v0", {}, seeds) == (
        "262e403f260df83514f951725ba6f308895e97b64acb68e647994ef6acc26f6d"
    )
    env = gym.make("GimBallFast-v0", friction=0.2, contact_model="point").unwrapped
    for name, (lo, hi) in pr.CURVATURE_BUCKETS.items():
        for seed in seeds[name]:
            assert seed >= pr.TEST_SEED
            env.reset(seed=seed)
            k = np.abs(env.path.extended(31.0).curvature[:3000]).max()
            assert lo <= k < hi, (name, seed, k)
    # the same seed gives the same path at another mu and contact model (the cells share paths)
    other = gym.make("GimBallFast-v0", friction=1.0, contact_model="patch").unwrapped
    env.reset(seed=seeds["tight"][0])
    other.reset(seed=seeds["tight"][0])
    np.testing.assert_array_equal(env.path.points, other.path.points)
    # the validation set: the same buckets from the validation seeds, below the test set's and
    # above every seed training derives (train.py's checks)
    val = pr.held_out_set("GimBallFast-v0", {}, 3, start=pr.VALIDATION_SEED)
    flat = [x for v in val.values() for x in v]
    assert all(pr.VALIDATION_SEED <= x < pr.VALIDATION_SEED + pr.MAX_SCAN < pr.TEST_SEED for x in flat)
    # the ranges are agents.seeds' (defined once): a training run's seeds, its evaluation envs'
    # offset included, stay below the validation set's
    from agents import seeds as sd

    assert (pr.TEST_SEED, pr.VALIDATION_SEED) == (sd.TEST_SEED, sd.VALIDATION_SEED)
    assert sd.TRAIN_SEED_LIMIT + sd.EVAL_SEED_OFFSET < sd.EVAL_SET_SEED < sd.VALIDATION_SEED
    for name, (lo, hi) in pr.CURVATURE_BUCKETS.items():
        for seed in val[name]:
            env.reset(seed=seed)
            assert lo <= np.abs(env.path.extended(31.0).curvature[:3000]).max() < hi


def test_the_default_task_has_only_the_buckets_its_paths_reach():
    """GimBall-v0 draws paths with |curvature| <= 0.5/m: no tight bucket (its lower edge is
    0.7/m), and gentle and medium with their curvature recomputed here. A scan that still
    asked for a tight bucket would raise after 10^4 seeds instead."""
    assert pr.task_buckets(0.5) == ["gentle", "medium"]
    assert pr.task_buckets(0.7) == ["gentle", "medium"]  # (0.7 is the tight bucket's lower edge: unreachable)
    assert pr.task_buckets(1.0) == ["gentle", "medium", "tight"]
    seeds = pr.held_out_set("GimBall-v0", {}, 3)
    assert seeds == {"gentle": [1000000000, 1000000001, 1000000002], "medium": [1000000003, 1000000022, 1000000026]}
    env = gym.make("GimBall-v0", friction=0.2, contact_model="point").unwrapped
    for name, s in seeds.items():
        lo, hi = pr.CURVATURE_BUCKETS[name]
        for seed in s:
            env.reset(seed=seed)
            k = np.abs(env.path.extended(16.0).curvature[:1500]).max()  # reach: 0.5 m/s x 30 s
            assert lo <= k < hi, (name, seed, k)


def test_train_refuses_seeds_of_the_test_set(tmp_path, refused):
    import train

    refused(train.main, ["--log-dir", str(tmp_path), "--seed", str(pr.TRAIN_SEED_LIMIT)], "train.py")
    assert not (tmp_path / "ppo").exists()


def test_iqm_and_the_bootstrap_interval_on_hand_made_runs():
    # IQM: the mean of the middle half (of 8 values: the 3rd..6th)
    assert pr.iqm([0, 1, 2, 3, 4, 5, 6, 100]) == pytest.approx(3.5)
    # identical runs of identical episodes: a point interval
    assert pr.interval(np.full((3, 4), 0.25)) == (0.25, 0.25, 0.25)
    # one run: the interval is over its episodes, and holds the mean
    p, lo, hi = pr.interval(np.array([[0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0]]))
    assert p == pytest.approx(0.625) and 0.2 < lo < p < hi < 1.0
    # runs that disagree widen it beyond what their episodes alone would
    one = pr.interval(np.array([[0.4, 0.6] * 5]))
    three = pr.interval(np.array([[0.0, 0.2] * 5, [0.4, 0.6] * 5, [0.8, 1.0] * 5]))
    assert (three[2] - three[1]) > 3 * (one[2] - one[1])


def test_the_bootstraps_row_wise_iqm_is_the_iqm_of_each_row():
    """The interval's vectorised IQM over resamples equals, to the bit, ``iqm`` of each row alone
    (its finite values only), on rows with no, some and only NaNs and 1 to 8 values."""
    rng = np.random.default_rng(5)
    for width in range(1, 9):
        x = rng.normal(size=(300, width))
        x[rng.random(x.shape) < 0.3] = np.nan  # (NaN: an episode without a tight bend or a zone)
        x[0] = np.nan
        got = pr._iqm_rows(x)
        want = np.array([pr.iqm(row) for row in x])
        assert np.array_equal(got, want, equal_nan=True), width
        assert math.isnan(got[0])


def test_the_protocol_cli_runs_every_cell_for_every_run(capsys):
    """Two 'runs' (the zero and the random policy) on a 1-second task: 18 cells (3 curvature x
    3 friction x 2 contact buckets), each with both runs; a policy that does not move never
    succeeds."""
    results = ev.main(
        [
            "--protocol",
            "test",
            "--policy",
            "zero",
            "random",
            "--episodes",
            "1",
            "--env-id",
            "GimBallFast-v0",
            "--env-kwargs",
            "max_episode_seconds=1.0",
        ]
    )
    assert len(results) == 18
    assert {(r.curvature, r.friction, r.contact_model) for r in results} == {
        (c, f, m) for c in pr.CURVATURE_BUCKETS for f in pr.FRICTION_BUCKETS for m in pr.CONTACTS
    }
    for r in results:
        assert r.per_run["success"].shape == (2, 1)
        assert r.per_run["success"][0, 0] == 0.0  # the zero policy covers none of the schedule
    out = capsys.readouterr().out
    assert "test set sha256" in out and out.count("| tight |") == 6


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--friction", "0.1"], "--friction"),
        (["--seed", "5"], "--seed"),
        (["--env-kwargs", "contact_model=patch"], "contact_model"),
        (["--env-kwargs", "robot_randomization='mild'"], "--robots"),
        (["--env-kwargs", "observation_noise=1.0"], "--robots"),
        (["--robots", "hard"], "--robots"),
    ],
)
def test_the_protocol_refuses_what_it_fixes_itself(argv, match, refused):
    err = refused(ev.main, ["--protocol", "test", "--policy", "zero", *argv], "python -m agents.evaluate")
    assert match in err


def test_the_robot_sets_outside_the_protocol_are_refused(refused):
    assert "--robots" in refused(ev.main, ["--policy", "zero", "--robots", "perturbed"], "python -m agents.evaluate")


def test_the_perturbed_test_robots_are_the_seeds_hard_draws_on_the_nominal_paths():
    """The perturbed set: each test seed's robot is the one "hard" draws for it (drawn after
    the path: the buckets and paths are the nominal set's); the sensing a policy trained with
    is off in both sets; the hash covers the robots (another range, another hash)."""
    task = {
        "observe_floor_ahead": True,
        "robot_randomization": "mild",
        "observation_noise": 1.0,
        "action_latency": (0, 2),
        "pushes": 0.2,
    }
    assert pr.robot_set_kwargs(task) == {"observe_floor_ahead": True}
    perturbed = pr.robot_set_kwargs(task, "perturbed")
    assert perturbed == {"observe_floor_ahead": True, "robot_randomization": "hard"}
    preset = {"observe_floor_ahead": True, "domain_randomization": "mild"}  # (the four as one preset)
    assert pr.robot_set_kwargs(preset) == {"observe_floor_ahead": True}
    assert pr.robot_set_kwargs(preset, "perturbed") == perturbed
    with pytest.raises(ValueError, match="robots must be one of"):
        pr.robot_set_kwargs(task, "hard")
    nominal_seeds = pr.held_out_set("GimBallFast-v2", {}, 2)
    assert pr.held_out_set("GimBallFast-v2", perturbed, 2) == nominal_seeds
    seed = nominal_seeds["tight"][0]
    env = gym.make("GimBallFast-v2", robot_randomization="hard")
    _, info = env.reset(seed=seed)
    assert RobotParams(**info["robot"]) != RobotParams()
    hashes = {
        pr.held_out_hash("GimBallFast-v2", kw, nominal_seeds)
        for kw in ({}, perturbed, {**perturbed, "robot_randomization": "mild"})
    }
    assert len(hashes) == 3
    # the perturbed set the committed records were scored on (benchmarks/results/baselines/*/
    # protocol_perturbed.json): the seeds' paths to 1e-6 m and their robots' numbers to 1e-9, so a
    # change of the ranges, of the draws or of their order cannot change the test set unnoticed
    five = pr.held_out_set("GimBallFast-v2", {}, 5)
    assert pr.held_out_hash("GimBallFast-v2", {"robot_randomization": "hard"}, five) == (
        "0282a1f4dacded6c97fd828445b25e44991fe4309fa3668031c37d91a8023836"
    )


def test_the_zone_slip_measures_cover_exactly_the_steps_on_zones():
    """A zone covering the whole floor: the on-zone slip measures are the overall ones; no
    zones: they are undefined (NaN, shown as '–')."""
    from agents.evaluate import TIGHT_BEND_ACCEL, ConstantPolicy

    from agents.rollout import play

    for zones, everywhere in (([(0.0, 0.0, 1e3, 0.05)], True), (None, False)):
        kw = dict(friction=1.0, contact_model="point", friction_zones=zones, max_episode_seconds=2.0)
        (run,) = play(ConstantPolicy("random", seed=1), "GimBallFast-v0", kw, [pr.TEST_SEED])
        ep = pr.episode_metrics(run, TIGHT_BEND_ACCEL)
        if everywhere:
            assert ep["zone_slip_speed"] == ep["slip_speed"] and ep["zone_slipping"] == ep["slipping"]
            assert ep["slipping"] > 0  # (mu 0.05 under random commands: it slides)
        else:
            assert math.isnan(ep["zone_slip_speed"]) and math.isnan(ep["zone_slipping"])


@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_the_protocol_record_rebuilds_the_table_and_compares_on_one_test_set(tmp_path, refused):
    """--json keeps every episode: agents.protocol_results renders from it the very table the
    protocol printed, and puts baselines on the same test set (same hash) side by side."""
    from agents.reporting import tables as prs

    base = [
        "--protocol",
        "test",
        "--episodes",
        "1",
        "--env-id",
        "GimBallFast-v0",
        "--env-kwargs",
        "max_episode_seconds=1.0",
    ]
    results = ev.main([*base, "--policy", "zero", "random", "--json", str(tmp_path / "a.json")])
    ev.main([*base, "--policy", "model-based", "--json", str(tmp_path / "b.json")])
    text = prs.main(
        [
            f"zero and random={tmp_path / 'a.json'}",
            f"model-based={tmp_path / 'b.json'}",
            "--out",
            str(tmp_path / "r.md"),
        ]
    )
    assert pr.format_protocol(results) in text  # the table, rebuilt from the record
    assert "Bucket by bucket on one test set" in text and "| zero and random | model-based |" in text
    record = json.loads((tmp_path / "a.json").read_text())
    assert [r["policy"] for r in record["runs"]] == ["zero", "random"] and len(record["cells"]) == 18
    assert "expected LABEL=FILE.json" in refused(
        prs.main, [str(tmp_path / "a.json"), "--out", str(tmp_path / "x.md")], "python -m agents.protocol_results"
    )


@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_records_of_one_baseline_evaluated_apart_merge_into_one(tmp_path, refused):
    """Two runs evaluated apart give, merged, the table of the two evaluated together; records
    on another test set are refused."""
    from agents.reporting import tables as prs

    base = [
        "--protocol",
        "test",
        "--episodes",
        "1",
        "--env-id",
        "GimBallFast-v0",
        "--env-kwargs",
        "max_episode_seconds=1.0",
    ]
    together = ev.main([*base, "--policy", "zero", "random"])
    for name in ("zero", "random"):
        ev.main([*base, "--policy", name, "--json", str(tmp_path / f"{name}.json")])
    manifest = tmp_path / "m.yml"
    manifest.write_text("baselines:\n  - {label: both, record: [zero.json, random.json]}\n")
    assert pr.format_protocol(together) in prs.render_manifest(manifest)
    ev.main([*base[:-1], "max_episode_seconds=2.0", "--policy", "zero", "--json", str(tmp_path / "other.json")])
    manifest.write_text("baselines:\n  - {label: mixed, record: [zero.json, other.json]}\n")
    msg = refused(
        prs.main, ["--manifest", str(manifest), "--out", str(tmp_path / "x.md")], "python -m agents.protocol_results"
    )
    assert "its records differ in env_kwargs" in msg


def test_the_default_task_runs_its_twelve_cells_and_compares_what_it_measures(tmp_path):
    """GimBall-v0: 2 curvature buckets x 3 mu x 2 contacts; its paths have no tight bend (0.5 m/s
    on |curvature| <= 0.5/m is at most 0.013 g, below the 0.05 g that marks one), so the
    comparison leaves out the column of dashes a tight-bend speed would be."""
    from agents.reporting import tables as prs

    base = [
        "--protocol",
        "test",
        "--episodes",
        "1",
        "--env-id",
        "GimBall-v0",
        "--env-kwargs",
        "max_episode_seconds=1.0",
    ]
    results = ev.main([*base, "--policy", "zero", "--json", str(tmp_path / "a.json")])
    assert {(r.curvature, r.friction, r.contact_model) for r in results} == {
        (c, f, m) for c in ("gentle", "medium") for f in pr.FRICTION_BUCKETS for m in pr.CONTACTS
    }
    ev.main([*base, "--policy", "model-based", "--json", str(tmp_path / "b.json")])
    text = prs.main(
        [f"zero={tmp_path / 'a.json'}", f"model-based={tmp_path / 'b.json'}", "--out", str(tmp_path / "r.md")]
    )
    assert "### success rate" in text and "### mean cross-track (cm)" in text
    assert "### speed on tight bends" not in text


def test_each_runs_line_gives_its_own_success_bend_speed_and_zone_slip():
    """A hand-made record of two runs: each run's line averages its own episodes over every cell
    (episodes without a tight bend or a zone left out), not the other run's."""
    from agents.reporting import tables as prs

    nan = math.nan
    cell = {
        "curvature": "tight",
        "friction": "low",
        "contact_model": "point",
        **{m: [[nan, nan], [nan, nan]] for m in pr.METRICS},
    }
    a = {
        **cell,
        "success": [[1, 0], [0, 0]],
        "bend_speed": [[0.5, nan], [0.2, 0.2]],
        "zone_slipping": [[0.04, nan], [0.9, 0.9]],
    }
    b = {
        **cell,
        "success": [[1, 1], [0, 0]],
        "bend_speed": [[0.7, 0.6], [0.2, 0.2]],
        "zone_slipping": [[0.4, nan], [0.9, 0.9]],
    }
    record = {"runs": [{"policy": "one"}, {"policy": "two"}], "cells": [a, b]}
    one, two = prs._runs_text(record)
    # run one: successes at 4 % (clean), 40 % (not) and with no zone met (clean): 2 of 4 episodes
    # (a v1 record without the progress over the schedule: not scored under protocol v2)
    assert (
        "not scored under protocol v2 (its record lacks the progress over the schedule), 75 % under v1 "
        "(50 % without sliding on the zones), 0.600 m/s on tight bends, "
        "slipping 22 % of its time on friction zones"
    ) in one
    assert "75 % under v1" in one and "0 % under v1 (0 % without sliding on the zones), 0.200 m/s on tight" in two
    record["cells"] = [{**c, "zone_slipping": [[nan, nan], [nan, nan]]} for c in (a, b)]
    assert "friction zones" not in prs._runs_text(record)[0]  # a task without zones says nothing of them


def test_the_curvature_summary_pools_a_buckets_cells_per_run():
    """by_curvature pools a bucket's (mu, contact) cells episode by episode per run: with one run,
    success 1 of 2 episodes in one gentle cell and 2 of 2 in the other is 75 %; the tight bucket's
    bend speed is over its own cells only."""
    from agents.reporting import tables as prs

    nan = math.nan

    def cell(curv, fric, success, bend, zone):
        return {
            "curvature": curv,
            "friction": fric,
            "contact_model": "point",
            **{m: [[nan, nan]] for m in pr.METRICS},
            "success": [success],
            "bend_speed": [bend],
            "zone_slipping": [zone],
        }

    record = {
        "runs": [{"policy": "one"}],
        "cells": [
            cell("gentle", "low", [1, 0], [nan, nan], [0.1, 0.3]),
            cell("gentle", "high", [1, 1], [nan, nan], [0.04, 0.2]),
            cell("tight", "low", [0, 0], [0.5, 0.7], [0.9, 0.9]),
            cell("tight", "high", [0, 1], [0.9, 0.9], [0.5, 0.5]),
        ],
    }
    # (a v1 record: its stored success is v1's; without the progress it cannot be scored under v2)
    np.testing.assert_array_equal(prs.pooled(record, "success_v1", "gentle"), [[1, 0, 1, 1]])
    assert np.isnan(prs.pooled(record, "success", "gentle")).all()
    head, _, row = prs.by_curvature([("one", record)], zoned=True)
    assert (
        "success, gentle | success, tight | v1 success, gentle | v1 success, tight | v1 success without sliding, "
        "gentle | v1 success without sliding, tight | time slipping on zones, gentle"
    ) in head
    assert "medium" not in head
    assert row.startswith("| one | 1 | ")  # then each cell's point estimate, its interval after it
    cols = row.split(" | ")
    assert cols[2] == "–" and cols[3] == "–"  # not scored under v2
    assert cols[4].startswith("75 % [") and cols[5].startswith("25 % [")
    assert cols[6].startswith("25 % [") and cols[7].startswith("0 % [")  # only the gentle success at 4 % is clean
    assert cols[8].startswith("16 % [") and cols[9].startswith("70 % [")
    assert cols[10].startswith("0.750 [")  # (0.5 + 0.7 + 0.9 + 0.9) / 4


def test_an_agents_readme_says_what_the_protocol_measured_of_it_and_when_it_never_succeeds(tmp_path):
    """agents.report's protocol section for agents/<label>, from a hand-made manifest: only the
    runs under agents/<label>/ are quoted (not another seed's, not a name that merely starts
    alike); an agent that succeeds in some episode is not called a negative result, one that
    succeeds in none is, in those words."""
    import json

    from agents.reporting.shipped import protocol_section

    nan = math.nan

    def record(policies, success):
        cell = {
            "curvature": "tight",
            "friction": "low",
            "contact_model": "point",
            **{m: [[nan, nan] for _ in policies] for m in pr.METRICS},
            "success": success,
        }
        return {
            "env_id": "GimBallIce-v0",
            "env_kwargs": {"slip_weight": 30},
            "episodes": 2,
            "test_set_sha256": "ab" * 32,
            "runs": [{"policy": p} for p in policies],
            "cells": [cell],
        }

    (tmp_path / "a.json").write_text(
        json.dumps(
            record(
                ["agents/mem/ppo_lstm/GimBallIce-v0.zip", "runs/mem_s2/best_model.zip", "agents/mem2/ppo/x.zip"],
                [[0, 0], [1, 1], [1, 0]],
            )
        )
    )
    manifest = tmp_path / "m.yml"
    manifest.write_text("baselines:\n  - {label: memory, record: a.json}\n")
    text = protocol_section("mem", manifest)
    assert text.count("\n- ") == 1 and "0 % under v1" in text and '"memory", 3 run(s)' in text
    assert "GimBallIce-v0 {'slip_weight': 30} (test set `abababababababab`" in text
    assert "It completes no episode of the test set" in text
    other = protocol_section("mem2", manifest)
    assert "50 % under v1" in other and "completes no episode" not in other
    assert protocol_section("absent", manifest) == ""


def test_an_episodes_progress_and_early_end_are_recorded_as_a_plain_loop_measures_them():
    """The success rule's inputs are kept per episode: progress along the path over target speed
    x elapsed time, and whether it ended early, equal to a plain Gymnasium loop's on the same
    seed with a fresh copy of the same policy (the model-based controller, which rolls to the
    time limit, and random commands, which knock the ball off the path); so another success
    rule can be scored from the records alone."""
    from agents.evaluate import make_policy
    from agents.rollout import play

    kw = {"friction": 0.2, "contact_model": "point", "max_episode_seconds": 4.0}
    for name, ends_early in (("model-based", False), ("random", True)):
        ep = pr.episode_metrics(play(make_policy(name), "GimBallFast-v0", kw, [pr.TEST_SEED])[0])
        hand, policy = gym.make("GimBallFast-v0", **kw), make_policy(name)
        obs, _ = hand.reset(seed=pr.TEST_SEED)
        u = hand.unwrapped
        policy.reset(u)
        s0, steps, term, trunc = u._progress, 0, False, False
        while not (term or trunc):
            obs, _, term, trunc, info = hand.step(policy(obs, u))
            steps += 1
        assert ep["progress"] == pytest.approx((info["progress"] - s0) / (u.target_speed * steps * u.dt), rel=1e-12)
        assert ep["terminated"] == float(term) == float(ends_early)
        if not ends_early:
            assert ep["progress"] > 0.3  # it rolled along the path to the limit (0.46: 4 s from rest)


def test_records_written_before_progress_was_measured_still_render_and_say_nothing_of_it(tmp_path):
    """A record without the later metrics renders as before (no progress column) instead of
    failing; merged with a record that has them, the column is left out rather than shown
    over only the runs that have it."""
    from agents.reporting import tables as prs

    base = [
        "--protocol",
        "test",
        "--episodes",
        "1",
        "--env-id",
        "GimBallFast-v0",
        "--env-kwargs",
        "max_episode_seconds=1.0",
    ]
    ev.main([*base, "--policy", "zero", "--json", str(tmp_path / "new.json")])
    record = json.loads((tmp_path / "new.json").read_text())
    assert "progress / schedule" in pr.format_protocol(pr.cells_of(record))
    assert all(c["progress"] == [[pytest.approx(0.0, abs=0.01)]] for c in record["cells"])  # the zero policy stays
    for c in record["cells"]:
        del c["progress"], c["terminated"]
    (tmp_path / "old.json").write_text(json.dumps(record))
    old = pr.format_protocol(pr.cells_of(record))
    assert "progress / schedule" not in old and old.count("\n") == 19
    merged = prs.merge([json.loads((tmp_path / f).read_text()) for f in ("new.json", "old.json")], "both")
    assert "progress / schedule" not in pr.format_protocol(pr.cells_of(merged))


def test_a_warm_started_runs_line_says_what_it_started_from():
    """A run continued from another model (train.py --trained-agent) counts only its own steps
    and wall time: its line names the parent and that the parent's steps are not in them."""
    from agents.reporting import tables as prs

    nan = math.nan
    cell = (
        {"curvature": "tight", "friction": "low", "contact_model": "point"}
        | {m: [[nan]] for m in pr.METRICS}
        | {"success": [[1.0]]}
    )
    run = {
        "policy": "runs/x/best_model.zip",
        "seed": 0,
        "timesteps": 503808,
        "wall_seconds": 700.0,
        "algo": "ppo",
        "vec_env": "batch",
        "command": "python train.py ...",
        "trained_from": {"model": "agents/ppo_robust_blind/ppo/GimBall-v0.zip", "timesteps": 875000},
    }
    (line,) = prs._runs_text({"runs": [run], "cells": [cell]})
    assert (
        "503,808 steps in 700.0 s (ppo, --vec-env batch, warm-started from "
        "`agents/ppo_robust_blind/ppo/GimBall-v0.zip` (its 875,000 steps not counted here))"
    ) in line
    (plain,) = prs._runs_text({"runs": [{k: v for k, v in run.items() if k != "trained_from"}], "cells": [cell]})
    assert "warm-started" not in plain


def test_rescoring_a_v1_record_gives_what_v2_measured_live():
    """The oracle's v2 record (benchmarks/results/protocol/oracle_gimballfastv1.json), stripped to
    v1's form (no reference_progress, no protocol key): rescore_record recomputes each episode's
    reference distance from its seed, mu and contact alone, and the distance covered from the
    stored progress over the schedule; it gives back the live reference_progress to rounding
    (1e-9: progress x target x 30 s against the env's own distance), and v2's success with it."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    live = json.loads((root / "benchmarks/results/protocol/oracle_gimballfastv1.json").read_text())
    keep = [c for c in live["cells"] if (c["curvature"], c["friction"]) in (("tight", "low"), ("gentle", "high"))]
    old = {k: v for k, v in live.items() if k != "protocol"} | {
        "cells": [
            {k: v for k, v in c.items() if k not in ("reference_progress", "success_v1")} | {"success": c["success_v1"]}
            for c in keep
        ]
    }
    assert np.isnan(pr.cells_of(old)[0].per_run["success"]).all()  # v1's form: not scored under v2
    new = pr.rescore_record(old)
    assert new is not old and pr.rescore_record(new) is new  # (done once)
    for c_new, c_live in zip(new["cells"], keep):
        np.testing.assert_allclose(c_new["reference_progress"], c_live["reference_progress"], rtol=1e-9)
    for r_new, r_live in zip(pr.cells_of(new), pr.cells_of({**live, "cells": keep})):
        np.testing.assert_array_equal(r_new.per_run["success"], r_live.per_run["success"])
    # a record without the progress cannot be rescored: returned as it is
    bare = {**old, "cells": [{k: v for k, v in c.items() if k != "progress"} for c in old["cells"]]}
    assert pr.rescore_record(bare) is bare
    # a record of another test set (paths or zones that changed since) is refused, not rescored
    # against today's paths
    with pytest.raises(ValueError, match="is not this code's"):
        pr.rescore_record({**old, "test_set_sha256": "0" * 64})


def test_records_written_under_both_rules_merge_each_keeping_its_own():
    """A baseline whose runs were evaluated under v1 (a record without the progress) and under v2:
    merged, the v1 run keeps its stored v1 success and is not scored under v2 (NaN), the v2 run
    keeps both of its own."""
    from agents.reporting import tables as prs

    nan = math.nan
    base = {"env_id": "GimBall-v0", "env_kwargs": {}, "episodes": 2, "test_set_sha256": "ab" * 32}
    c1 = {
        "curvature": "gentle",
        "friction": "low",
        "contact_model": "point",
        **{m: [[nan, nan]] for m in pr.METRICS if m not in pr.LATER_METRICS},
        "success": [[1.0, 0.0]],
    }
    v1 = {**base, "runs": [{"policy": "a"}], "cells": [c1]}
    c2 = {
        **c1,
        "success": [[1.0, 0.0]],
        "success_v1": [[1.0, 1.0]],
        "cross_track": [[0.01, 0.01]],
        "terminated": [[0.0, 0.0]],
        "reference_progress": [[0.95, 0.8]],
        "slipping": [[0.0, 0.0]],
        "progress": [[0.95, 0.95]],
        "return": [[1.0, 1.0]],
    }
    v2 = {**base, "protocol": 2, "runs": [{"policy": "b"}], "cells": [c2]}
    for merged in (prs.merge([v1, v2], "x"), prs.merge([v2, v1], "x")):
        (cell,) = pr.cells_of(merged)
        rows = {r["policy"]: i for i, r in enumerate(merged["runs"])}
        a, b = rows["a"], rows["b"]
        np.testing.assert_array_equal(cell.per_run["success_v1"][a], [1, 0])
        assert np.isnan(cell.per_run["success"][a]).all()
        np.testing.assert_array_equal(cell.per_run["success_v1"][b], [1, 1])
        np.testing.assert_array_equal(cell.per_run["success"][b], [1, 0])  # (0.8 of the reference: too slow)


def test_a_cell_that_only_some_runs_measured_says_over_how_many():
    """A baseline whose v1 runs cannot be scored under v2 (all NaN) beside one that can: the IQM is
    over the scored runs only, and the cell says so instead of passing for all of them."""
    nan = math.nan
    text = pr.format_cell([[1.0, 1.0], [nan, nan], [0.0, 1.0]], "success")
    assert text.endswith("(2 of 3 runs)") and text.startswith("75 % [")
    assert "runs)" not in pr.format_cell([[1.0, 1.0], [0.0, 1.0]], "success")
    assert pr.format_cell([[nan, nan]], "success") == "–"


def test_the_gap_between_two_rungs_and_whether_its_interval_resolves_it():
    """gap_interval: IQM(a) - IQM(b) with the interval of the difference of independent
    bootstraps. A rung that succeeds everywhere over one that never does: +1, [1, 1]. Two
    copies of the same runs: 0, and an interval that straddles 0 (unresolved). A hand case:
    3 runs of 30 episodes at 0.9 against 0.5: +0.4, resolved, the interval within +-0.2 of it
    (each side's episode resampling alone spreads it by about 2 x 0.09 at 95 %)."""
    ones, zeros = np.ones((3, 30)), np.zeros((3, 30))
    assert pr.gap_interval(ones, zeros) == (1.0, 1.0, 1.0)
    rng = np.random.default_rng(0)
    a = (rng.random((3, 30)) < 0.6).astype(float)
    gap, lo, hi = pr.gap_interval(a, a.copy())
    assert gap == 0.0 and lo < 0.0 < hi
    top = np.tile((np.arange(30) < 27).astype(float), (3, 1))  # 27 of 30: 0.9 in every run
    low = np.tile((np.arange(30) < 15).astype(float), (3, 1))  # 0.5
    gap, lo, hi = pr.gap_interval(top, low)
    assert gap == pytest.approx(0.4, abs=1e-12) and lo > 0.2 and hi < 0.6


def test_the_iqm_is_scipys_trim_mean_to_the_bit():
    """iqm runs trim_mean's own steps without its wrapper (a report asks for thousands): on rows
    and columns of every width from 1 to 12 and on flat arrays of 3 to 40 values, with ties
    (success is 0 or 1) and values spread over six decades (where a changed summation order
    would show in the last bit), it gives scipy's bits."""
    from scipy.stats import trim_mean

    rng = np.random.default_rng(0)
    for n in range(1, 13):
        for rows in (1, 3, 2000):
            x = rng.random((rows, n))
            x[rng.random(x.shape) < 0.4] = 1.0
            assert np.array_equal(pr.iqm(x, axis=1), trim_mean(x, 0.25, axis=1)), (rows, n)
            assert np.array_equal(pr.iqm(x.T, axis=0), trim_mean(x.T, 0.25, axis=0)), (rows, n)
    for n in range(3, 41):
        for _ in range(20):
            x = rng.standard_normal(n) * 10.0 ** rng.uniform(-3, 3, n)
            x[rng.random(n) < 0.3] = 1.0
            assert pr.iqm(x) == float(trim_mean(x, 0.25)), n


@pytest.mark.parametrize("value", [0.0, 1.0])
def test_a_bootstrap_of_all_zeros_or_ones_is_what_drawing_it_gives(value):
    """_bootstrap skips the draws when every episode is 0 (or 1): the interval is then what the
    draws give, that value at both ends, for one run and for three."""
    for runs in (1, 3):
        x = np.full((runs, 30), value)
        assert pr.interval(x) == (value, value, value)
        almost = x.copy()
        almost[0, 0] = 1.0 - value  # (one episode otherwise: the draws are made, the interval opens)
        point, lo, hi = pr.interval(almost)
        assert lo <= point <= hi and (lo, hi) != (value, value)


def test_a_resumed_runs_line_gives_the_resumed_parts_seed_and_time_as_such():
    """train.py --resume seeds the resumed part's envs with the run's seed plus the steps it had
    (196,490 for seed 2 resumed at 196,488), and times only that part: the line must not give
    that number as the run's seed, nor that time as the run's."""
    from agents.reporting import tables as prs

    nan = math.nan
    cell = (
        {"curvature": "tight", "friction": "low", "contact_model": "point"}
        | {m: [[nan]] for m in pr.METRICS}
        | {"success": [[0.0]]}
    )
    run = {
        "policy": "runs/b/s2-x/ppo/GimBallFast-v2_2/GimBallFast-v2.zip",
        "seed": 196490,
        "timesteps": 1003400,
        "wall_seconds": 906.6,
        "algo": "ppo",
        "vec_env": "batch",
        "command": "python train.py --resume ...",
        "resumed_from": "runs/b/s2-x/ppo/GimBallFast-v2_1",
    }
    (line,) = prs._runs_text({"runs": [run], "cells": [cell]})
    assert (
        "resumed from `runs/b/s2-x/ppo/GimBallFast-v2_1` (the resumed part's envs seeded 196490: the run's seed "
        "plus its steps then), 1,003,400 steps, the resumed part in 906.6 s"
    ) in line, line
    assert "seed 196490" not in line
    (plain,) = prs._runs_text({"runs": [{k: v for k, v in run.items() if k != "resumed_from"}], "cells": [cell]})
    assert "seed 196490, 1,003,400 steps in 906.6 s" in plain
