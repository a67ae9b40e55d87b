"""Shipped baselines load with their statistics and track far better than trivial policies."""

import math
from pathlib import Path

import numpy as np
import pytest

from agents import evaluate as ev
from agents.reporting.shipped import never_succeeding, protocol_runs, shipped

AGENTS = Path(ev.__file__).resolve().parent
REPO = AGENTS.parent
# Shipped agents that do their task, and those shipped as a measured negative result: the
# held-out protocol's records (benchmarks/results/protocol) show no successful episode of them.
_NEVER = never_succeeding()  # (the records read once: never_succeeds of each name)
SOLVERS = [p for p in shipped() if p.name not in _NEVER]
NEGATIVE = [p for p in shipped() if p.name in _NEVER]
SEED = 4242  # a fixed held-out seed: training used seeds 1-3 (+ offsets < 1000 per env)


_TRIVIAL: dict = {}


def trivial_on(env_id: str, kwargs: dict) -> dict:
    """The zero and random policies' rows on the shipped policy's own task (its env id and kwargs, the
    same seed): a v3 task's return is on another scale than GimBall-v0's, and standing still earns
    almost nothing there, so a trivial policy is only a bar on the task it is compared on. Played
    once per task and physics: neither policy reads its observations, so what a task lets the
    policy observe (``observe_*``) cannot change their episodes (checked on both v3 tasks: told,
    floor ahead and blind give the same rows to the bit), and the 22 agents need 8 tasks' rows."""
    key = (env_id, repr(sorted((k, v) for k, v in kwargs.items() if not k.startswith("observe_"))))
    if key not in _TRIVIAL:
        _TRIVIAL[key] = {
            name: ev.run_episodes(ev.make_policy(name), kwargs, 1, SEED, env_id=env_id)[0]
            for name in ("zero", "random")
        }
    return _TRIVIAL[key]


def _check_beats(row, trivial, max_cross_track=0.02, min_progress=0.9, margin=300.0):
    # The default task asks for 0.5 m/s along a new random path.  The shipped PPO
    # trackers hold 0.3-1.4 cm mean cross-track and 0.96-0.99 of the schedule on
    # held-out paths (docs/baselines.md, from `python -m agents.report`); 2 cm and
    # 90 % leave room for a retrained policy and still fail one that does not track
    # (the zero and random policies below: no progress, or metres off).
    assert row.terminated == 0
    assert row.cross_track_mean <= max_cross_track
    assert row.progress_ratio >= min_progress
    # zero action: stays at the start (small cross-track, no progress)
    assert trivial["zero"].progress_ratio < 0.05 < row.progress_ratio - 0.75
    # random action: knocked over or far off the path, and far behind schedule
    rnd = trivial["random"]
    assert rnd.terminated > 0 or rnd.cross_track_mean > 5 * row.cross_track_mean
    assert rnd.progress_ratio < 0.5 < row.progress_ratio
    # returns over the 600-step episode of GimBall-v0: standing still earns the tracking and
    # heading terms, 895, a tracker 1477 (ppo_point_mu0.2; both at mu 0.2 over held-out seeds
    # 1000-1009, the results page), random actions about 0; 300 is half the margin. On the v3
    # tasks standing still earns at most 5 % of the oracle's ~500 (benchmarks/results/reward_order.md)
    # and the residual agents ~500, so the same 300 holds there
    assert row.return_mean > trivial["zero"].return_mean + margin
    assert row.return_mean > trivial["random"].return_mean + margin


def test_policies_are_shipped():
    names = {p.name for p in shipped()}
    assert {"ppo_point_mu0.2", "ppo_patch_mu0.2", "ppo_robust", "ppo_robust_blind", "ppo_lstm_ice"} <= names
    # only the ice memory policy is a negative result: a solver whose record lost every episode
    # would drop out of the beats-zero-and-random check below, and fail here instead
    assert {p.name for p in NEGATIVE} == {"ppo_lstm_ice"}


def _worst_bucket_success(agent: Path):
    """The lowest share of its record's test episodes that succeed in a curvature bucket (μ and
    contact pooled), for an agent shipped from the manifest (its source.yml names the record);
    None for the others."""
    import json

    import yaml

    source = agent / "source.yml"
    if not source.is_file():
        return None
    record = json.loads((REPO / yaml.safe_load(source.read_text())["record"] / "protocol.json").read_text())
    buckets: dict = {}
    for c in record["cells"]:
        buckets.setdefault(c["curvature"], []).append(np.ravel(np.asarray(c["success"], float)))
    return min(float(np.nanmean(np.concatenate(v))) for v in buckets.values())


@pytest.mark.parametrize("path", SOLVERS, ids=lambda p: p.name)
@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_shipped_policy_beats_zero_and_random(path):
    from agents.reporting.shipped import task_kwargs

    policy = ev.SB3Policy(path)
    assert policy.obs_rms is not None  # VecNormalize statistics shipped and loaded
    contact = "patch" if "patch" in path.name else "point"
    task = task_kwargs(path)  # the task the policy was trained for
    assert policy.task == task
    kwargs = {"friction": 0.2, "contact_model": contact, **task}
    row, _ = ev.run_episodes(policy, kwargs, 1, SEED)
    trivial = trivial_on(ev.policy_env_id(policy), kwargs)
    import gymnasium as gym

    # the task's target speed: its kwargs', else its env id's registered one (GimBallFast-v2: 1 m/s)
    target = gym.make(ev.policy_env_id(policy), **task).unwrapped.task.target_speed
    if target == 0.5:
        _check_beats(row, trivial)
    elif ev.policy_env_id(policy) == "GimBallIce-v2":
        # The v2 ice task's rungs are partial solvers (their records: 20-73 % of the test
        # episodes succeed), and on its medium and tight bends their mean cross-track runs
        # 4-10 cm in most cells (ppo_ice_residual_told, seed 1's record), so the success rule's
        # 5 cm fails a typical episode of theirs (that agent: 5.09 cm on this one). Held to 10 cm,
        # twice the rule's, which a policy that does not track misses by far (the random one:
        # metres off or knocked over; the zero one: no progress), and 80 % of the schedule.
        # Its reward pays standing on the path 0.66 of the oracle's return (issue 36's table: why v3
        # exists): on this seed standing still earns 937, the oracle 1421 on the test set's mean, so the margin is 150,
        # a third of that gap (ppo_ice_residual_told: 1212, 275 above standing still).
        _check_beats(row, trivial, max_cross_track=0.10, min_progress=0.8, margin=150.0)
    elif (worst := _worst_bucket_success(path)) is not None and worst < 0.5:
        # A partial solver shipped from the manifest: its record fails most test episodes of a
        # curvature bucket (the v3 LSTM rungs: 13-20 % on the tight bends; the fast one tracks
        # this episode at 4.9 cm, the ice one at 5.4 cm), and this random path has bends of every
        # bucket, so the success rule's 5 cm would fail a typical episode of theirs. Held as the v2
        # ice rungs above, to 10 cm, twice the success rule's, and 80 % of the schedule, which the
        # random policy (metres off or knocked over) and the zero one (no progress) miss by far.
        _check_beats(row, trivial, max_cross_track=0.10, min_progress=0.8)
    else:
        # The faster task (1 m/s, curvature up to 1/m) asks for more lateral acceleration
        # on its tight bends than the pendulum can lean for (about 0.075 g at full tilt),
        # so every policy must run below the schedule there: held to the random-path
        # target of 5 cm and 80 % of the schedule (ppo_robust: 0.92 over 10 seeds at mu 0.2).
        _check_beats(row, trivial, max_cross_track=0.05, min_progress=0.8)


@pytest.mark.parametrize("path", [p for p in shipped() if (p / "source.yml").is_file()], ids=lambda p: p.name)
def test_an_agent_shipped_from_the_manifest_is_the_model_its_record_measured(path):
    """An agent shipped by ``agents.ship --baseline`` quotes its record's numbers in its README:
    its files must be that record's run. Its weights' sha256 is the record's ``model_sha256``
    (computed from the run folder when the build recorded it; independent of the CPU), or, for a
    record made before the digest existed, its evaluations during training are the record's."""
    import yaml

    from agents.pipeline import manifest as pmanifest
    from agents.pipeline import store as pstore
    from agents.runs import shipped_model

    source = yaml.safe_load((path / "source.yml").read_text())
    record = pmanifest.REPO / source["record"]
    meta = yaml.safe_load((record / "run.yml").read_text())
    assert (meta["baseline"], meta["seed"], meta["hash"]) == (source["baseline"], source["seed"], source["run_hash"])
    if meta.get("model_sha256"):
        assert pstore.model_digest(shipped_model(path)) == meta["model_sha256"]
    else:
        assert pstore._same_arrays(path / "evaluations.npz", record / "evaluations.npz")


@pytest.mark.parametrize("path", NEGATIVE, ids=lambda p: p.name)
@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_a_negative_result_is_the_policy_its_record_measured(path):
    """A shipped negative result is held to the record its page quotes: one protocol episode of
    it (the tight bucket's first seed whose episode met a friction zone, at mu = 0.05, point
    contact: where an ice policy has to slow down), rerun here from the shipped files, gives that
    record's episode. And it is not the zero policy in disguise: it rolls through the bends and
    onto the zones."""
    from agents import protocol as pr
    from agents.evaluate import TIGHT_BEND_ACCEL

    [(_, rec, i)] = [r for r in protocol_runs(path.name) if r[1]["env_id"] == ev.SB3Policy(path).env_id]
    seeds = pr.held_out_set(rec["env_id"], rec["env_kwargs"], rec["episodes"])
    assert pr.held_out_hash(rec["env_id"], rec["env_kwargs"], seeds) == rec["test_set_sha256"]
    [cell] = [
        c for c in rec["cells"] if (c["curvature"], c["friction"], c["contact_model"]) == ("tight", "low", "point")
    ]
    from agents.rollout import play

    policy = ev.make_policy(str(path))
    kw = {**rec["env_kwargs"], "friction": pr.FRICTION_BUCKETS["low"], "contact_model": "point"}
    j = next(j for j, z in enumerate(cell["zone_slipping"][i]) if math.isfinite(z))  # (NaN: no zone met)
    ep = pr.episode_metrics(play(policy, rec["env_id"], kw, [seeds["tight"][j]])[0], TIGHT_BEND_ACCEL)
    # A closed-loop episode amplifies float rounding: on a second machine this episode's
    # cross-track came out 0.204904 against the record's 0.205429 (rel 2.6e-3). Measured spread
    # (the episode rerun with one initial velocity moved by +-1e-12, 5 variants, on
    # 2026-12-18): cross-track 0.204904-0.206418 (rel 7e-3), slip speed 0.071485-0.071636 (rel
    # 2e-3), bend speed and zone slipping unchanged. rel 2e-2 is about 3x that spread, while a
    # different model (another seed of the same LSTM) differs in this episode by 10 % or more.
    for m in ("cross_track", "slip_speed", "bend_speed", "zone_slipping"):
        assert ep[m] == pytest.approx(cell[m][i][j], rel=2e-2, abs=1e-9), m
    # both rules' success (a v1 record's stored success is v1's; a v2 record keeps both)
    v2 = rec.get("protocol", 1) >= 2
    assert ep["success_v1"] == (cell["success_v1"] if v2 else cell["success"])[i][j]
    if v2:
        assert ep["success"] == cell["success"][i][j]
    assert ep["bend_speed"] > 0.2 and ep["zone_slipping"] > 0  # it moves through the bends and onto the zones


@pytest.mark.slow  # (two 600-step episodes of two policies: 8 s; see docs/testing.md: the tiers)
def test_friction_robust_policy_slows_down_on_low_friction_instead_of_sliding():
    """Same held-out path at mu = 0.05 and 1: on the bends that need more than 0.05 g
    at the target speed, ppo_robust runs slower on the slippery floor, stays on the
    path and barely slides. Measured on seed 4242 with the seed shipped since 2026-12-17
    (13): 0.741 vs 0.767 m/s (ratio 0.967), slip 0.019 cm/s, cross-track 2.2 cm (seed 12,
    shipped before: ratio 0.83, slip 0.008 cm/s). A policy that cannot see mu
    (ppo_robust_blind, seed 4242: ratio 0.99, slip 1.05 cm/s) fails both bounds: the
    ratio's 0.98, and above all the slip's 0.1 cm/s, 5x the measured slip and 1/10 of
    the blind one's."""
    policy = ev.SB3Policy(AGENTS / "ppo_robust")
    rows = {mu: ev.run_episodes(policy, {**policy.task, "friction": mu}, 1, SEED)[0] for mu in (0.05, 1.0)}
    slow, fast = rows[0.05], rows[1.0]
    assert slow.terminated == 0 and slow.tight_bend_fraction > 0.05  # the path has such bends
    assert slow.tight_bend_speed < 0.98 * fast.tight_bend_speed
    assert slow.slip_mean <= 0.001  # m/s: sliding instead of slowing fails
    assert slow.cross_track_mean <= 0.05


def test_model_based_controller_beats_zero_and_random():
    """The analytic baseline cuts corners (pure pursuit 1 m ahead; 1.5-1.6 cm mean over
    held-out seeds 1000-1009 on the results page):
    held to the random-path target of 5 cm instead of PPO's 2 cm."""
    row, _ = ev.run_episodes(ev.make_policy("model-based"), {"friction": 0.2}, 1, SEED)
    _check_beats(row, trivial_on("GimBall-v0", {"friction": 0.2}), max_cross_track=0.05)


def test_model_based_controller_slows_down_on_the_faster_task_at_low_friction():
    """At 1 m/s on tight random bends it plans its speed with the feasible profile, which knows mu:
    measured on seed 4242 (2026-12-18), 0.797 m/s on the tight bends at mu = 0.05 against 0.972
    at mu = 1 (ratio 0.82), slip 0.014 cm/s mean, cross-track 2.5 cm, no early end. The ratio's
    0.9 and the slip's 1 cm/s are margins for retuning, still failing a controller that ignores
    mu (it would take the bends at mu = 1's speed and slide)."""
    task = {"target_speed": 1.0, "max_curvature": 1.0}
    rows = {
        mu: ev.run_episodes(ev.make_policy("model-based"), {**task, "friction": mu}, 1, SEED)[0] for mu in (0.05, 1.0)
    }
    assert rows[0.05].terminated == 0 and rows[1.0].terminated == 0
    assert rows[0.05].tight_bend_speed < 0.9 * rows[1.0].tight_bend_speed
    assert rows[0.05].slip_mean <= 0.01 and rows[0.05].cross_track_mean <= 0.05


def test_policy_paths_resolve_only_inside_what_the_user_names(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        ev.resolve_policy_files(tmp_path / "missing.zip")
    with pytest.raises(ValueError, match="no best_model"):
        ev.resolve_policy_files(tmp_path)


def test_a_run_folders_model_is_the_one_named(tmp_path):
    """A run folder holds two models: best_model.zip (its best evaluation's during training, with
    vecnormalize_best.pkl) and its final <env-id>.zip (with <env-id>/vecnormalize.pkl, the zoo's
    layout). ``model`` picks one and its own statistics, never the other's; an agent folder holds
    one model, so "final" there is refused with the reason; another choice names the flag."""
    run = tmp_path / "run"
    (run / "GimBallFast-v3").mkdir(parents=True)
    for f in ("best_model.zip", "vecnormalize_best.pkl", "GimBallFast-v3.zip", "GimBallFast-v3/vecnormalize.pkl"):
        (run / f).write_bytes(b"x")
    assert ev.resolve_policy_files(run) == (run / "best_model.zip", run / "vecnormalize_best.pkl")
    assert ev.resolve_policy_files(run, "best") == (run / "best_model.zip", run / "vecnormalize_best.pkl")
    final = (run / "GimBallFast-v3.zip", run / "GimBallFast-v3" / "vecnormalize.pkl")
    assert ev.resolve_policy_files(run, "final") == final
    agent = tmp_path / "agent"
    (agent / "ppo").mkdir(parents=True)
    (agent / MODEL).write_bytes(b"x")
    with pytest.raises(ValueError, match="agent folder holds the one model"):
        ev.resolve_policy_files(agent, "final")
    with pytest.raises(ValueError, match="--model must be one of best, final"):
        ev.resolve_policy_files(run, "last")


MODEL, STATS = "ppo/GimBall-v0.zip", "ppo/GimBall-v0/vecnormalize.pkl"  # a shipped agent's (the zoo's layout)


def _copy_agent(src, dest, files):
    for f in files:
        (dest / f).parent.mkdir(parents=True, exist_ok=True)
        (dest / f).write_bytes((src / f).read_bytes())
    return dest


def test_evaluate_refuses_a_normalised_policy_without_its_statistics(tmp_path, refused):
    """Without its VecNormalize statistics a policy sees raw observations and acts on
    nonsense (the default task: 6.2 cm cross-track instead of 0.8): refused unless asked."""
    agent = _copy_agent(AGENTS / "ppo_point_mu0.2", tmp_path / "agent", [MODEL, "config.yml"])
    err = refused(ev.main, ["--policy", str(agent), "--episodes", "1"], "python -m agents.evaluate")
    assert "no VecNormalize statistics" in err and "config.yml says it was trained with VecNormalize" in err
    policy = ev.SB3Policy(agent, allow_unnormalized=True)  # the explicit way to run it anyway
    assert policy.obs_rms is None
    # with no config.yml to say otherwise, the same
    (agent / "config.yml").unlink()
    with pytest.raises(ValueError, match="no config.yml to say"):
        ev.SB3Policy(agent)


def test_evaluate_refuses_foreign_or_broken_files_naming_them(tmp_path, refused):
    robust = AGENTS / "ppo_robust"
    err = refused(
        ev.main,
        ["--policy", str(robust), "--stats", str(AGENTS / "ppo_point_mu0.2" / STATS), "--episodes", "1"],
        "python -m agents.evaluate",
    )
    assert "shape (26,)" in err and "takes (27,)" in err  # 26-entry statistics for a 27-entry policy
    agent = _copy_agent(robust, tmp_path / "agent", [MODEL, "config.yml", STATS])
    raw = bytearray((agent / STATS).read_bytes())
    i = raw.find(b"stable_baselines3")
    raw[i + 8] = ord("8")  # one flipped byte: 'stable_b8selines3'
    (agent / STATS).write_bytes(bytes(raw))
    with pytest.raises(ValueError, match=f"{agent / STATS} is not readable VecNormalize statistics"):
        ev.SB3Policy(agent)
    (agent / STATS).write_bytes((robust / STATS).read_bytes())
    (agent / "config.yml").write_text("env_id: [")
    with pytest.raises(ValueError, match=f"{agent / 'config.yml'} is not valid YAML"):
        ev.SB3Policy(agent)
    (agent / MODEL).write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(ValueError, match=f"{agent / MODEL} is not a loadable SB3 PPO model"):
        ev.SB3Policy(agent)


def test_evaluation_keeps_the_whole_task_reward_weights_included():
    """ppo_robust was trained with slip_weight 30: its returns are computed with 30, and the
    reward's slip term is -30 x slip speed."""
    policy = ev.SB3Policy(AGENTS / "ppo_robust")
    assert policy.task["slip_weight"] == 30 and policy.task["target_speed"] == 1.0
    assert "friction" not in policy.task and "contact_model" not in policy.task  # the evaluation's grid
    import gymnasium as gym

    env = gym.make("GimBall-v0", **policy.task, friction=0.05)
    obs, _ = env.reset(seed=SEED)
    policy.reset(env.unwrapped)
    for _ in range(100):
        obs, r, term, trunc, info = env.step(policy(obs, env.unwrapped))
        assert info["reward_slip"] == pytest.approx(-30 * info["slip_speed"], rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("name", ["ppo_point_mu0.2", "ppo_robust", "ppo_lstm_ice"])
@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_load_agent_acts_in_its_own_task_like_the_evaluation(name):
    """load_agent's model and env (the run's task, VecNormalize in evaluation mode) give the
    deterministic return agents.evaluate gives on the same seed; a recurrent model with its
    LSTM state carried through the episode, as SB3's documentation loops it."""
    import numpy as np

    from agents import load_agent

    model, env = load_agent(name, env_kwargs={"friction": 0.2, "contact_model": "point"})
    assert env.training is False and env.norm_reward is False
    env.seed(SEED)
    obs, total, done = env.reset(), 0.0, False
    state, start = None, np.ones(1, bool)
    while not done:
        action, state = model.predict(obs, state=state, episode_start=start, deterministic=True)
        start = np.zeros(1, bool)
        obs, r, dones, infos = env.step(action)
        total += float(r[0])
        done = bool(dones[0])
    env.close()
    policy = ev.SB3Policy(AGENTS / name)
    row, _ = ev.run_episodes(policy, {**policy.task, "friction": 0.2, "contact_model": "point"}, 1, SEED)
    # rel 1e-6: SB3's VecEnv hands rewards out as float32 (7 digits), 600 of them summed
    assert total == pytest.approx(row.return_mean, rel=1e-6)


# One MLP and one recurrent agent: the zoo finds and loads every shipped MLP agent the same way
# (its <algo>/<env-id>.zip, the statistics beside it, its config.yml's env_kwargs), and
# ppo_robust is the one of them whose task differs from its env id's defaults (observe_friction,
# target_speed, max_curvature): a plain agent such as ppo_point_mu0.2 adds a zoo start-up, not a path
@pytest.mark.parametrize("name", ["ppo_robust", "ppo_lstm_ice"])
@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_the_rl_zoo_plays_a_shipped_agent(name, tmp_path):
    """-f agents/<name> with the zoo's default --exp-id 0 finds <algo>/<env-id>.zip, loads its
    statistics and its task (ppo_robust's 27-entry observations need observe_friction=True;
    ppo_lstm_ice is sb3-contrib's RecurrentPPO on GimBallIce-v0)."""
    import os
    import subprocess
    import sys

    import yaml

    pytest.importorskip("rl_zoo3")
    cfg = yaml.safe_load((AGENTS / name / "config.yml").read_text())
    algo, env_id = cfg.get("algo", "ppo"), cfg["env_id"]
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "rl_zoo3.enjoy",
            "--algo",
            algo,
            "--env",
            env_id,
            "--gym-packages",
            "gimball_env",
            "-f",
            str(AGENTS / name),
            "-n",
            "40",
            "--no-render",
            "--deterministic",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
        env={**os.environ, "MUJOCO_GL": "egl"},
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert "Loading running average" in out.stdout and f"{name}/{algo}/{env_id}.zip" in out.stdout


def test_a_shipped_agent_is_named_as_in_enjoy():
    """agents.evaluate --policy ppo_robust finds agents/ppo_robust, as gimball-enjoy does."""
    policy = ev.make_policy("ppo_robust")
    assert policy.name.endswith("ppo_robust/ppo/GimBall-v0.zip") and policy.task["observe_friction"] is True


def _random_policy_by_hand(mus, seeds):
    """What `agents.evaluate --policy random` must report, computed here with a plain
    Gymnasium loop: the random policy draws uniform actions from one generator seeded
    0, shared by every episode and cell in order."""
    import gymnasium as gym
    import numpy as np

    rng = np.random.default_rng(0)
    out = {}
    for mu in mus:
        env = gym.make("GimBall-v0", contact_model="point", friction=mu, path="random")
        returns, xte, speed, slip, slipping, terminated = [], [], [], [], [], 0
        for seed in seeds:
            env.reset(seed=seed)
            total, done = 0.0, False
            while not done:
                _, r, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
                total += r
                done = term or trunc
                xte.append(abs(info["cross_track_error"]))
                speed.append(info["speed"])
                slip.append(info["slip_speed"])
                slipping.append(info["slipping"])
            terminated += int(term)
            returns.append(total)
        out[mu] = {
            "return_mean": np.mean(returns),
            "return_std": np.std(returns),
            "cross_track_mean": np.mean(xte),
            "cross_track_max": np.max(xte),
            "speed_mean": np.mean(speed),
            "slip_max": np.max(slip),
            "slipping_fraction": np.mean(slipping),
            "terminated": terminated,
        }
    return out


def test_evaluate_cli_reports_the_episodes_it_ran(tmp_path, capsys):
    """`python -m agents.evaluate --policy random ...`: every number in its JSON against
    the same episodes run by hand (same seeds, same action stream: equal to rounding,
    1e-12), and the printed table carries them."""
    import json

    out = tmp_path / "rows.json"
    rows = ev.main(
        ["--policy", "random", "--friction", "0.2", "0.05", "--episodes", "2", "--seed", "7", "--json", str(out)]
    )
    printed = capsys.readouterr().out
    stored = json.loads(out.read_text())
    assert [r["friction"] for r in stored] == [0.2, 0.05] and all(r["episodes"] == 2 for r in stored)
    hand = _random_policy_by_hand((0.2, 0.05), (7, 8))
    for row, st in zip(rows, stored):
        for k, v in hand[st["friction"]].items():
            assert st[k] == pytest.approx(float(v), rel=1e-12, abs=1e-15), k
        # the JSON is the returned rows (compared as JSON text: nan == nan there)
        assert json.dumps(st, sort_keys=True) == json.dumps(ev.asdict(row), sort_keys=True)
        assert f"| point | {st['friction']:g} | 2 | {st['return_mean']:.0f} ± {st['return_std']:.0f} " in printed
    assert "seeds 7..8" in printed


@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_report_writes_what_evaluate_measures(tmp_path):
    """`python -m agents.report` on one shipped agent (copied, so the checkout is not
    rewritten), one cell, one episode: its RESULTS.json rows are what `agents.evaluate`
    gives for the same policy, cell and held-out seed; the results page's part and the
    agent's README carry the same table; the learning-curve figure is drawn from the agent's history."""
    import json
    import shutil

    root = tmp_path / "agents"
    shutil.copytree(AGENTS / "ppo_point_mu0.2", root / "ppo_point_mu0.2")
    results = tmp_path / "RESULTS.json"
    from agents.reporting import shipped as report

    report.main(
        ["--episodes", "1", "--friction", "0.2", "--contact", "point", "--agents", str(root), "--out", str(results)]
    )
    data = json.loads(results.read_text())
    assert set(data) == {"ppo_point_mu0.2", "model-based", "zero", "random"}
    for label, spec in (
        ("ppo_point_mu0.2", str(root / "ppo_point_mu0.2")),
        ("model-based", "model-based"),
        ("random", "random"),
    ):
        (row,) = ev.main(["--policy", spec, "--friction", "0.2", "--episodes", "1", "--seed", "1000"])
        assert json.dumps(data[label]["rows"], sort_keys=True) == json.dumps([ev.asdict(row)], sort_keys=True), label
    from agents.reporting.pages import held_out_sections

    md = "\n".join(held_out_sections(data, root, str))  # (the results page's part for them)
    assert "--episodes 1" in md and ev.format_table([ev.EvalRow(**data["zero"]["rows"][0])]) in md
    readme = (root / "ppo_point_mu0.2" / "README.md").read_text()
    assert ev.format_table([ev.EvalRow(**data["ppo_point_mu0.2"]["rows"][0])]) in readme
    assert (root / "learning_curves.png").stat().st_size > 10_000


def test_report_refuses_bad_arguments(tmp_path, refused):
    from agents.reporting import shipped as report

    prog = "python -m agents.report"
    assert "--episodes" in refused(report.main, ["--episodes", "0"], prog)
    assert "--agents" in refused(report.main, ["--agents", str(tmp_path / "none")], prog)
    assert "--friction" in refused(report.main, ["--friction", "-1"], prog)


@pytest.mark.slow  # (see docs/testing.md: the tiers)
def test_slow_down_figure_draws_the_robust_policies_episodes(tmp_path, monkeypatch):
    """agents.report's figure of ppo_robust slowing down: it runs the four documented episodes
    (ppo_robust at mu 1, 0.2, 0.05 and the blind one at 0.05) on held-out path 1000 and draws
    each one's speed against distance."""
    from agents.reporting import shipped as report

    runs = []
    real = report.run_episodes
    monkeypatch.setattr(
        report, "run_episodes", lambda policy, kw, *a, **k: runs.append(kw["friction"]) or real(policy, kw, *a, **k)
    )
    report.slow_down_figure(tmp_path / "slow.png")
    assert runs == [1.0, 0.2, 0.05, 0.05]
    assert (tmp_path / "slow.png").stat().st_size > 10_000


def test_a_resumed_runs_training_seed_is_its_origins(tmp_path):
    """agents.ship's selection table names each competing run by its training seed. A resumed
    attempt's config holds the seed its envs were reseeded with (its origin's plus the steps it
    resumed at: agents.training), so the seed is followed back through ``resumed_from``: two
    resumes of seed 3 are seed 3 (a run that showed 588905 for seed 1 before); an origin whose
    folder is gone gives None, not a wrong seed."""
    import yaml

    from agents.ship import training_seed

    def attempt(name, config):
        (tmp_path / name).mkdir()
        (tmp_path / name / "config.yml").write_text(yaml.safe_dump(config))
        return str(tmp_path / name / "GimBallFast-v3.zip")

    first = attempt("a_1", {"seed": 3})
    second = attempt("a_2", {"seed": 3 + 1000, "resumed_from": first, "resumed_at_timesteps": 1000})
    third = {"seed": 3 + 1000 + 5000, "resumed_from": second, "resumed_at_timesteps": 5000}
    assert training_seed(third) == 3 and training_seed({"seed": 7}) == 7
    assert training_seed({"seed": 99, "resumed_from": str(tmp_path / "gone" / "m.zip")}) is None


def test_a_run_is_named_relative_to_the_repository_also_behind_a_linked_runs_folder(tmp_path):
    """agents.ship names the competing runs in a committed selection.yml relative to the
    repository. The manifest resolves its ``runs`` folder, and where that is a link to another
    disk the resolved path is not under the checkout: it must still be named ``runs/...``, not the
    machine's folder (ppo_fast_v3_lstm's table once named the other disk's absolute path)."""
    from agents.ship import repo_relative

    repo, disk = tmp_path / "repo", tmp_path / "disk"
    (repo / "agents").mkdir(parents=True)
    (disk / "baselines" / "x").mkdir(parents=True)
    (repo / "runs").symlink_to(disk)
    run = disk / "baselines" / "x"
    assert repo_relative(run, repo) == "runs/baselines/x"  # the resolved path, as the manifest gives it
    assert repo_relative(repo / "runs" / "baselines" / "x", repo) == "runs/baselines/x"
    assert repo_relative(repo / "agents", repo) == "agents"
    assert repo_relative(tmp_path / "elsewhere", repo) == str(tmp_path / "elsewhere")  # outside: as given


@pytest.mark.parametrize("path", sorted(AGENTS.glob("*/selection.yml")), ids=lambda p: p.parent.name)
def test_a_shipped_selection_names_no_machines_folder(path):
    import yaml

    table = yaml.safe_load(path.read_text())
    for name in [r["run"] for r in table["runs"]] + [table["shipped"]]:
        assert not Path(name.split(" (")[0]).is_absolute(), name
