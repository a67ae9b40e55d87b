"""Shipped baselines load with their statistics and track far better than trivial policies."""

from pathlib import Path

import pytest

from agents import evaluate as ev
from agents.report import shipped

AGENTS = Path(ev.__file__).resolve().parent
SEED = 4242  # a fixed held-out seed: training used seeds 1-3 (+ offsets < 1000 per env)


@pytest.fixture(scope="module")
def trivial():
    kw = {"friction": 0.2}
    return {name: ev.run_episodes(ev.make_policy(name), kw, 1, SEED)[0] for name in ("zero", "random")}


def _check_beats(row, trivial, max_cross_track=0.02):
    # The default task asks for 0.5 m/s along a new random path: a PPO tracker stays
    # within 2 cm on average (the target) and keeps >= 90 % of the schedule.
    assert row.terminated == 0
    assert row.cross_track_mean <= max_cross_track
    assert row.progress_ratio >= 0.9
    # zero action: stays at the start (small cross-track, no progress)
    assert trivial["zero"].progress_ratio < 0.05 < row.progress_ratio - 0.8
    # random action: knocked over or far off the path, and far behind schedule
    rnd = trivial["random"]
    assert rnd.terminated > 0 or rnd.cross_track_mean > 5 * row.cross_track_mean
    assert rnd.progress_ratio < 0.5 < row.progress_ratio
    assert row.return_mean > trivial["zero"].return_mean + 300 and row.return_mean > trivial["random"].return_mean + 300


def test_policies_are_shipped():
    names = {p.name for p in shipped()}
    assert {"ppo_point_mu0.2", "ppo_patch_mu0.2", "ppo_robust"} <= names


@pytest.mark.parametrize("path", shipped(), ids=lambda p: p.name)
def test_shipped_policy_beats_zero_and_random(path, trivial):
    from agents.report import task_kwargs

    policy = ev.SB3Policy(path)
    assert policy.obs_rms is not None  # VecNormalize statistics shipped and loaded
    contact = "patch" if "patch" in path.name else "point"
    task = task_kwargs(path)  # the target speed the policy was trained for
    row, _ = ev.run_episodes(policy, {"friction": 0.2, "contact_model": contact, **task}, 1, SEED)
    # 2 cm is the target on the default task (0.5 m/s); a policy trained for a
    # faster task is held to the random-path target, 5 cm
    _check_beats(row, trivial, max_cross_track=0.02 if task.get("target_speed", 0.5) == 0.5 else 0.05)


def test_model_based_controller_beats_zero_and_random(trivial):
    """The analytic baseline cuts corners (pure pursuit 1 m ahead, measured 1.6-2.2 cm):
    held to the random-path target of 5 cm instead of PPO's 2 cm."""
    row, _ = ev.run_episodes(ev.make_policy("model-based"), {"friction": 0.2}, 1, SEED)
    _check_beats(row, trivial, max_cross_track=0.05)


def test_policy_paths_resolve_only_inside_what_the_user_names(tmp_path):
    with pytest.raises(SystemExit, match="neither"):
        ev.resolve_policy_files(tmp_path / "missing.zip")
    with pytest.raises(SystemExit, match="no best_model"):
        ev.resolve_policy_files(tmp_path)
