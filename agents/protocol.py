"""The held-out test protocol: a fixed test set in buckets, success per bucket, honest intervals.

    python -m agents.evaluate --protocol test --policy ppo_robust                 # one policy
    python -m agents.evaluate --protocol test --policy runs/a runs/b runs/c        # training seeds

**The test set** of a task (an env id and its kwargs) is fixed: episodes reset
with seeds from ``TEST_SEED`` (10^9) upward, which training never uses
(``train.py`` refuses ``--seed`` at or above ``TRAIN_SEED_LIMIT``, and its env,
evaluation and resume seeds stay below the validation seeds, 5 x 10^8). Each seed's path is put in a
curvature bucket by its largest |curvature| over the first
``target_speed x 30 s`` metres; the first ``episodes`` seeds of each bucket are
its episodes (``held_out_set``). A bucket whose lower edge is at or above the
task's ``max_curvature`` cannot be reached by its paths and is not part of its test
set (``task_buckets``): the default task (``max_curvature=0.5``) has the gentle
and medium buckets, the fast and ice tasks all three. Every (curvature bucket, friction bucket, contact
model) cell runs those episodes with that mu and contact model: the same paths
(and, for ``GimBallIce-v0``, the same zone layouts) in every friction and
contact cell. ``held_out_hash`` hashes the seeds and the paths' points rounded
to 1e-6 m; ``tests/test_protocol.py`` pins it.

**The test robots** (``--robots``, ``ROBOT_SETS``): ``nominal``, the robot of the task (the
default), or ``perturbed``, one robot per test seed drawn from the ``"hard"`` ranges of
``gimball_env.randomization`` (drawn after the seed's path and floor, so the paths, zones and
buckets are the nominal set's; the robot is in the episode's reset info and in the hash). Both
sets turn off what a policy may have trained with but the test does not score (robot
randomisation, observation noise, action latency, pushes: ``robot_set_kwargs``), so that runs
trained with and without them meet the same episodes; the record names its set (``robots``).

**Success** of an episode (``success``, protocol v2, one rule for every task): it
ran to its time limit (no early end), its mean |cross-track error| is at most
``SUCCESS_CROSS_TRACK`` (5 cm), it covered at least ``SUCCESS_REFERENCE`` (90 %)
of ``reference_distance`` (the distance the floor's feasible speed profile,
gimball_env.reference, covers from rest in the episode's time) and it slipped on
at most ``SUCCESS_SLIPPING`` (5 %) of its time, anywhere on the floor. The
records keep every input of the rule (``reference_progress`` is the distance
covered over ``reference_distance``). Protocol v1's rule (``success_v1``: 90 %
of the schedule, target speed x time, and no slip clause) is still scored from
the records for comparison, with its **success without sliding**
(``clean_success``): a v1 success that slipped on at most ``CLEAN_ZONE_SLIPPING``
(5 %) of its time on the friction zones. Records written under v1 lack
``reference_progress``: ``rescore_record`` adds it from their stored progress
over the schedule and the reference distance of each of their episodes, which
depends on the episode's path, floor and contact only; a record that lacks the
progress too cannot be scored under v2, and its tables say so.

**Aggregates** per cell: the success rate, mean cross-track, mean slip speed,
share of time slipping and speed on tight bends (TIGHT_BEND_ACCEL), and
on tasks with friction zones the slip speed and share of time slipping on the zones,
each a mean over the cell's episodes per training run; over runs the
interquartile mean (IQM, rliable's recommended point estimate; scipy.stats.trim_mean)
with a 95 % two-level percentile bootstrap interval (runs resampled, and the
episodes within each resampled run), so that both the training seeds and the
evaluation episodes count in its width. (rliable itself resamples runs only and
pulls in arch, pandas and seaborn; with 3 runs per cell the episodes carry most
of the information.)
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

import gimball_env  # noqa: F401
from agents.controllers import ROBOT_SETS
from agents.rollout import DEFAULT_ENVS, play
from agents.seeds import TEST_SEED, TRAIN_SEED_LIMIT, VALIDATION_SEED  # noqa: F401  (re-exported: imported from here)
from gimball_env.params import GRAVITY
from gimball_env.task import REFERENCE_SHARE

# "Tight bends": where the path needs more lateral acceleration at the task's target speed
# than the lowest evaluated friction (mu = 0.05) can give. The same held-out seeds give the same
# paths at every mu, so the speed there shows whether a policy slows down where friction demands
# it (agents.evaluate imports it from here; the protocol imports nothing of agents.evaluate).
TIGHT_BEND_ACCEL = 0.05 * GRAVITY
# (TEST_SEED, VALIDATION_SEED: the test and validation sets' first seeds, from agents/seeds.py,
# which states the rule between every seed range)
CURVATURE_BUCKETS = {"gentle": (0.0, 0.4), "medium": (0.4, 0.7), "tight": (0.7, math.inf)}  # 1/m, largest |curvature|
FRICTION_BUCKETS = {"low": 0.05, "mid": 0.2, "high": 1.0}
CONTACTS = ("point", "patch")
SUCCESS_CROSS_TRACK = 0.05  # m, mean |cross-track error| of a successful episode
SUCCESS_PROGRESS = 0.9  # protocol v1: share of the schedule (target speed x time) a successful episode covers
SUCCESS_REFERENCE = REFERENCE_SHARE  # protocol v2: share of reference_distance a successful episode covers (0.9)
SUCCESS_SLIPPING = 0.05  # protocol v2: most share of its time a successful episode slips
PROTOCOL_VERSION = 2
EPISODE_SECONDS = 30.0  # the registered TimeLimit: 600 steps of 0.05 s
MAX_SCAN = 10_000  # seeds scanned for a bucket before giving up
METRICS = (
    "success",
    "cross_track",
    "slip_speed",
    "slipping",
    "bend_speed",
    "zone_slip_speed",
    "zone_slipping",
    "progress",
    "terminated",
    "return",
    "reference_progress",
    "success_v1",
)
# metrics that records written before they were measured lack (read as NaN: not measured)
LATER_METRICS = ("progress", "terminated", "return", "reference_progress", "success_v1")
# On a floor with friction zones an episode can meet the success rule by sliding through them.
# "Success without sliding" also asks that it slip on at most this share of its time on the
# zones (an episode that meets none counts as it counts for success). Scored from the records'
# per-episode success and zone_slipping: never stored, so old records score it too.
CLEAN_ZONE_SLIPPING = 0.05
# The test robot sets (agents.controllers.ROBOT_SETS): each one's robot_randomization. What a
# policy trained with to be robust, and the test does not score, is off in every set.
HARDWARE_KWARGS = (
    "robot_randomization",
    "observation_noise",
    "action_latency",
    "pushes",
    "domain_randomization",
    "actuator_lag",
)


def robot_set_kwargs(env_kwargs: dict, robots: str = "nominal") -> dict:
    """A task's kwargs on the test robot set ``robots``: its robot randomisation that set's,
    and no observation noise, action latency or pushes (the nominal set: the kwargs without
    them, so a task's records from before the robot sets are the nominal set's)."""
    if robots not in ROBOT_SETS:
        raise ValueError(f"robots must be one of {tuple(ROBOT_SETS)}, got {robots!r}")
    out = {k: v for k, v in env_kwargs.items() if k not in HARDWARE_KWARGS}
    if ROBOT_SETS[robots] is not None:
        out["robot_randomization"] = ROBOT_SETS[robots]
    return out


def success(terminated, cross_track_mean, reference_progress, slipping):
    """The protocol's success rule (v2), elementwise over episodes: no early end, mean
    |cross-track| <= SUCCESS_CROSS_TRACK, distance >= SUCCESS_REFERENCE x reference_distance and
    time slipping <= SUCCESS_SLIPPING. 1.0 or 0.0; NaN where an input is missing (NaN) and the
    episode did not end early (an early end fails whatever the rest)."""
    term, x, r, sl = (np.asarray(v, float) for v in (terminated, cross_track_mean, reference_progress, slipping))
    ok = (term == 0) & (x <= SUCCESS_CROSS_TRACK) & (r >= SUCCESS_REFERENCE) & (sl <= SUCCESS_SLIPPING)
    missing = np.isnan(term) | ((term == 0) & (np.isnan(x) | np.isnan(r) | np.isnan(sl)))
    out = np.where(missing, np.nan, ok.astype(float))
    out = np.where(term == 1, 0.0, out)
    return float(out) if out.ndim == 0 else out


def success_v1(terminated, cross_track_mean, progress_ratio):
    """Protocol v1's rule, elementwise: no early termination, mean |cross-track| <=
    SUCCESS_CROSS_TRACK and >= SUCCESS_PROGRESS of the schedule (target speed x time)."""
    term, x, p = (np.asarray(v, float) for v in (terminated, cross_track_mean, progress_ratio))
    out = ((term == 0) & (x <= SUCCESS_CROSS_TRACK) & (p >= SUCCESS_PROGRESS)).astype(float)
    out = np.where(np.isnan(term) | np.isnan(x) | np.isnan(p), np.nan, out)
    return float(out) if out.ndim == 0 else out


def clean_success(success, zone_slipping) -> np.ndarray:
    """Success without sliding (protocol v1), elementwise: a success whose share of time slipping on the
    friction zones is at most CLEAN_ZONE_SLIPPING, or that met no zone (zone_slipping NaN)."""
    z = np.asarray(zone_slipping, float)
    return np.asarray(success, float) * (~np.isfinite(z) | (z <= CLEAN_ZONE_SLIPPING))


def _with_derived(per_run: dict, version: int) -> dict:
    """A cell's metrics with the success rules scored from their inputs: ``success`` under v2
    (NaN where a v1 record lacks an input), ``success_v1`` (a v1 record's stored success, else
    scored) and ``clean_success`` (v1)."""
    if version == 1:
        v1 = per_run["success"]
    else:  # stored (a v1 record merged into a v2 one keeps its own), else scored from its inputs
        v1 = np.where(
            np.isfinite(per_run["success_v1"]),
            per_run["success_v1"],
            success_v1(per_run["terminated"], per_run["cross_track"], per_run["progress"]),
        )
    v2 = success(per_run["terminated"], per_run["cross_track"], per_run["reference_progress"], per_run["slipping"])
    return {**per_run, "success": v2, "success_v1": v1, "clean_success": clean_success(v1, per_run["zone_slipping"])}


def _bucket(kappa_max: float) -> str | None:
    for name, (lo, hi) in CURVATURE_BUCKETS.items():
        if lo <= kappa_max < hi:
            return name
    return None


def task_buckets(max_curvature: float) -> list[str]:
    """The curvature buckets a task's paths can reach: those whose lower edge is below its
    ``max_curvature`` (random paths never exceed it)."""
    return [name for name, (lo, _) in CURVATURE_BUCKETS.items() if lo < max_curvature]


def held_out_set(env_id: str, env_kwargs: dict, episodes: int, start: int = TEST_SEED) -> dict[str, list[int]]:
    """The seeds of each curvature bucket the task can reach (``task_buckets``): the first
    ``episodes`` from ``start`` (the test set's TEST_SEED; VALIDATION_SEED for the validation
    set of the same shape) up whose path's largest |curvature| over the episode's reach falls
    in it."""
    kwargs = {**env_kwargs, "friction": FRICTION_BUCKETS["mid"], "contact_model": CONTACTS[0]}
    env = gym.make(env_id, **kwargs)
    u = env.unwrapped
    reach = u.target_speed * EPISODE_SECONDS
    out = {name: [] for name in task_buckets(u.max_curvature)}
    for seed in range(start, start + MAX_SCAN):
        env.reset(seed=seed)
        path = u.path if u.path.length >= reach else u.path.extended(reach + 1.0)
        k = float(np.abs(path.curvature[: int(reach / 0.01)]).max())
        name = _bucket(k)
        if name in out and len(out[name]) < episodes:
            out[name].append(seed)
        if all(len(v) == episodes for v in out.values()):
            env.close()
            return out
    env.close()
    short = {k: len(v) for k, v in out.items() if len(v) < episodes}
    raise ValueError(
        f"{env_id} {env_kwargs}: {MAX_SCAN} seeds give too few paths for the buckets {short} "
        f"(max_curvature too low for them?)"
    )


def held_out_hash(env_id: str, env_kwargs: dict, seeds: dict[str, list[int]]) -> str:
    """sha256 of the test set: every bucket's seeds and its paths' points (rounded to 1e-6 m)
    over the episode's reach, the friction zones where the task has them, and each episode's
    drawn robot (its numbers rounded to 1e-9) where the task draws robots."""
    h = hashlib.sha256()
    env = gym.make(env_id, **{**env_kwargs, "friction": FRICTION_BUCKETS["mid"], "contact_model": CONTACTS[0]})
    u = env.unwrapped
    reach = u.target_speed * EPISODE_SECONDS
    for name in seeds:  # (in CURVATURE_BUCKETS order, as held_out_set made them)
        for seed in seeds[name]:
            env.reset(seed=seed)
            path = u.path if u.path.length >= reach else u.path.extended(reach + 1.0)
            pts = np.round(path.points[: int(reach / 0.01)], 6) + 0.0  # (+ 0.0: no negative zeros)
            h.update(f"{name}:{seed}:".encode())
            h.update(pts.tobytes())
            if u.friction_zone_discs is not None:
                h.update((np.round(u.friction_zone_discs, 6) + 0.0).tobytes())
            if u.task.robot_randomization is not None:
                h.update((np.round(np.array(dataclasses.astuple(u.robot), float), 9) + 0.0).tobytes())
    env.close()
    return h.hexdigest()


@dataclass
class CellResult:
    curvature: str
    friction: str
    contact_model: str
    per_run: dict  # metric -> (runs, episodes) array


def run_protocol(
    policies,
    env_id: str,
    env_kwargs: dict,
    episodes: int,
    progress=None,
    seeds: dict | None = None,
    n_envs: int = DEFAULT_ENVS,
    rowwise: bool = True,
) -> list[CellResult]:
    """Every cell's episodes for each policy (one per training run), on ``seeds`` (default:
    ``held_out_set``): a cell's episodes run side by side in one batch (``agents.rollout.play``,
    ``n_envs`` at a time; ``rowwise``: the network one row at a time, so each episode is the
    one-env loop's to the bit; False: the rows together, faster, within closed-loop spread)."""
    seeds = seeds or held_out_set(env_id, env_kwargs, episodes)
    results = []
    for cname in seeds:
        for fname, mu in FRICTION_BUCKETS.items():
            for contact in CONTACTS:
                per_run = {m: [] for m in METRICS}
                kwargs = {**env_kwargs, "friction": mu, "contact_model": contact}
                for policy in policies:
                    eps = [
                        episode_metrics(ep)
                        for ep in play(policy, env_id, kwargs, seeds[cname], n_envs=n_envs, rowwise=rowwise)
                    ]
                    for m in METRICS:
                        per_run[m].append([ep[m] for ep in eps])
                    if progress:
                        progress(cname, fname, contact)
                results.append(
                    CellResult(
                        cname,
                        fname,
                        contact,
                        _with_derived({m: np.array(v, float) for m, v in per_run.items()}, PROTOCOL_VERSION),
                    )
                )
    return results


def episode_metrics(ep, tight_accel: float = TIGHT_BEND_ACCEL) -> dict:
    """The protocol's numbers of one :class:`gimball_env.episodes.Episode` (its stable steps'
    columns): success under the rule of this version and v1's,
    mean |cross-track|, slip, time slipping, speed on the tight bends (target^2 |kappa| above
    ``tight_accel``), slip on the friction zones, progress over the schedule and over the
    reference, early end, return."""
    target_speed = ep.target_speed
    c = ep.columns
    t = ep.time
    covered = ep.covered
    ratio = covered / (target_speed * t)
    ref = ep.reference_end
    ref_ratio = covered / ref if ref > 0 else math.nan
    n = len(c["cross_track_error"])
    xm = float(np.mean(np.abs(c["cross_track_error"]))) if n else math.inf
    sl = float(np.mean(c["slipping"])) if n else math.nan
    zone = c["friction_zone"] >= 0
    bend = c["speed"][target_speed**2 * np.abs(c["path_curvature"]) > tight_accel]
    early = ep.ended_early
    return {
        "success": float(success(early, xm, ref_ratio, sl)),
        "cross_track": xm,
        "slip_speed": float(np.mean(c["slip_speed"])) if n else math.nan,
        "slipping": sl,
        "bend_speed": float(np.mean(bend)) if len(bend) else math.nan,
        "zone_slip_speed": float(c["slip_speed"][zone].mean()) if zone.any() else math.nan,
        "zone_slipping": float(np.mean(c["slipping"][zone])) if zone.any() else math.nan,
        "progress": float(ratio),
        "terminated": float(early),
        "return": ep.return_,
        "reference_progress": float(ref_ratio),
        "success_v1": float(success_v1(early, xm, ratio)),
    }


def validation_episodes(policy, env_id: str, env_kwargs: dict, episodes: int, n_envs: int = DEFAULT_ENVS) -> list[dict]:
    """``episodes`` deterministic episodes of ``policy`` on its task as it was trained
    (``env_kwargs`` as in its run: a friction range and several contact models are drawn per
    episode), reset with seeds ``VALIDATION_SEED ..``: episodes neither training nor the test
    set plays. Each is the protocol's per-episode dict, its ``return`` included
    (benchmarks/ice_returns.py)."""
    seeds = range(VALIDATION_SEED, VALIDATION_SEED + episodes)
    return [episode_metrics(ep) for ep in play(policy, env_id, env_kwargs, seeds, n_envs)]


def validation_scores(policy, env_id: str, env_kwargs: dict, episodes: int) -> dict:
    """A policy on the validation set: the test protocol's cells (curvature buckets x mu x
    contact, ``episodes`` each) on seeds from VALIDATION_SEED instead of TEST_SEED. Its success
    rate and mean return over every episode: what agents.ship ranks training seeds by."""
    kwargs = {k: v for k, v in env_kwargs.items() if k not in ("friction", "contact_model")}  # set per cell
    seeds = held_out_set(env_id, kwargs, episodes, start=VALIDATION_SEED)
    cells = run_protocol([policy], env_id, kwargs, episodes, seeds=seeds)
    return {
        "success": float(np.mean([c.per_run["success"] for c in cells])),
        "return": float(np.mean([c.per_run["return"] for c in cells])),
        "episodes": episodes * len(cells),
    }


def _trim_mean(x: np.ndarray, axis: int) -> np.ndarray:
    """scipy.stats.trim_mean(x, 0.25, axis) for a float NumPy array with values along ``axis``:
    its own steps (a partition at the cuts, NumPy's mean of the middle), so the same bits,
    without its array-API wrapper, which costs more than the sum itself on the few values of a
    cell (a report asks for thousands of them)."""
    n = x.shape[axis]
    lowercut = int(0.25 * n)
    part = np.partition(x, (lowercut, n - lowercut - 1), axis)
    middle = [slice(None)] * part.ndim
    middle[axis] = slice(lowercut, n - lowercut)
    return part[tuple(middle)].mean(axis=axis)


def iqm(x, axis=None):
    """Interquartile mean: the mean of the middle 50 % (scipy.stats.trim_mean, 25 % cut each
    side); non-finite values are left out (axis None only)."""
    x = np.asarray(x, float)
    if axis is not None:
        if x.shape[axis] == 0:
            from scipy.stats import trim_mean

            return trim_mean(x, 0.25, axis=axis)
        return _trim_mean(x, axis)
    x = x[np.isfinite(x)]
    if len(x) <= 2:  # trim_mean cuts nothing from 1 or 2 values: their mean, the same bits, faster
        return float(np.mean(x)) if len(x) else math.nan
    return float(_trim_mean(x, 0))


def _iqm_rows(x: np.ndarray) -> np.ndarray:
    """``iqm`` of each row of ``x`` over its finite values (NaN for a row with none), vectorised
    over the rows that have the same number of finite values: each row's finite values, kept in
    their order, go through the same trim_mean as ``iqm(row)``, so the result is the same."""
    finite = np.isfinite(x)
    if finite.all():
        if x.shape[1] <= 2:  # trim_mean cuts nothing from 1 or 2 values: their mean, the same bits, faster
            return x[:, 0].copy() if x.shape[1] == 1 else (x[:, 0] + x[:, 1]) / 2.0
        return iqm(x, axis=1)
    out = np.full(len(x), math.nan)
    order = np.argsort(~finite, axis=1, kind="stable")  # each row's finite values first, in order
    packed = np.take_along_axis(x, order, axis=1)
    counts = finite.sum(axis=1)
    for n in np.unique(counts[counts > 0]):
        rows = counts == n
        out[rows] = iqm(packed[rows, :n], axis=1)
    return out


def _bootstrap(per_run: np.ndarray, rng: np.random.Generator, resamples: int):
    """(point, stats): the IQM over runs of the runs' episode means, and its two-level bootstrap
    distribution (runs resampled, then the episodes within each resampled run; NaN episodes left
    out of their run's mean); point NaN when no run has a value."""
    per_run = np.asarray(per_run, float)
    runs, eps = per_run.shape
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # (all-NaN runs: their mean is NaN, dropped below)
        point = iqm(np.nanmean(per_run, axis=1))
        if not math.isfinite(point):
            return math.nan, None
        finite = bool(np.isfinite(per_run).all())
        if finite and point in (0.0, 1.0) and (per_run == point).all():
            # every episode 0 (or 1), as a rung's success often is: every resample's mean is that
            # value exactly (n zeros or ones summed and divided by n), so the draws are skipped
            return point, np.full(resamples, point)
        pick = rng.integers(0, runs, (resamples, runs)) if runs > 1 else np.zeros((resamples, 1), int)
        episodes = rng.integers(0, eps, (resamples, runs, eps))
        resampled = per_run[pick[:, :, None], episodes]
        # (np.mean where no episode is NaN: the same sum over the same axis, divided by the same count)
        means = resampled.mean(axis=2) if finite else np.nanmean(resampled, axis=2)  # (resamples, runs)
        return point, _iqm_rows(means)


def interval(per_run: np.ndarray, confidence: float = 0.95, resamples: int = 2000, seed: int = 0):
    """(point, low, high): the IQM over runs of the runs' episode means, and its two-level
    percentile bootstrap interval (runs resampled, then the episodes within each resampled
    run). One run gives the interval over its episodes only. Episodes without a value (NaN:
    e.g. no tight bend to measure a speed on) are left out of their run's mean. The same
    values give the same interval (the draws are seeded): a report asks for the same cell in
    several tables, so the answers are remembered (``_interval``)."""
    a = np.ascontiguousarray(per_run, float)
    return _interval(a.shape, a.tobytes(), confidence, resamples, seed)


@functools.lru_cache(maxsize=16384)
def _interval(shape: tuple, data: bytes, confidence: float, resamples: int, seed: int):
    per_run = np.frombuffer(data, float).reshape(shape)
    point, stats = _bootstrap(per_run, np.random.default_rng(seed), resamples)
    if stats is None:
        return math.nan, math.nan, math.nan
    stats = stats[np.isfinite(stats)]
    lo, hi = np.quantile(stats, [(1 - confidence) / 2, (1 + confidence) / 2])
    return point, float(lo), float(hi)


def gap_interval(a: np.ndarray, b: np.ndarray, confidence: float = 0.95, resamples: int = 2000, seed: int = 0):
    """(gap, low, high): IQM(a) - IQM(b) of two baselines' (runs, episodes) arrays on the same
    episodes, with the percentile interval of the difference of their two-level bootstraps,
    each resampled on its own (the runs of two baselines are independent trainings). The
    interval resolves the gap when it excludes 0."""
    pa, sa = _bootstrap(a, np.random.default_rng(seed), resamples)
    pb, sb = _bootstrap(b, np.random.default_rng(seed + 1), resamples)
    if sa is None or sb is None:
        return math.nan, math.nan, math.nan
    d = sa - sb
    d = d[np.isfinite(d)]
    lo, hi = np.quantile(d, [(1 - confidence) / 2, (1 + confidence) / 2])
    return pa - pb, float(lo), float(hi)


# How each metric is shown: (scale, decimals, as a percentage)
METRIC_FORMAT = {
    "success": (1, 0, True),
    "cross_track": (100, 2, False),
    "slip_speed": (100, 3, False),
    "slipping": (1, 0, True),
    "bend_speed": (1, 3, False),
    "zone_slip_speed": (100, 3, False),
    "zone_slipping": (1, 0, True),
    "progress": (1, 2, False),
    "terminated": (1, 0, True),
    "clean_success": (1, 0, True),
    "success_v1": (1, 0, True),
    "reference_progress": (1, 2, False),
}


def cell_metric(cell: dict, metric: str) -> list:
    """A record cell's (runs, episodes) values of ``metric``; NaN for one that the record, written
    before the metric was measured, lacks."""
    if metric in cell:
        return cell[metric]
    if metric not in LATER_METRICS:
        raise KeyError(f"a protocol record cell lacks {metric!r}")
    return [[math.nan] * len(row) for row in cell["success"]]


def format_cell(values, metric: str) -> str:
    """A cell of a protocol table: the metric's IQM over runs [95 % CI], or '–' without data;
    where only some runs have it (e.g. the runs of a baseline whose v1 records cannot be scored
    under v2), the cell says over how many."""
    p, lo, hi = interval(values)
    if not math.isfinite(p):
        return "–"
    scale, digits, pct = METRIC_FORMAT[metric]
    f = (lambda v: f"{100 * v:.0f} %") if pct else (lambda v: f"{scale * v:.{digits}f}")
    rows = np.asarray(values, float)
    have = int(np.isfinite(rows).any(axis=1).sum()) if rows.ndim == 2 else 1
    some = f" ({have} of {len(rows)} runs)" if rows.ndim == 2 and have < len(rows) else ""
    return f"{f(p)} [{f(lo)}, {f(hi)}]{some}"


def format_protocol(results: list[CellResult]) -> str:
    """One row per cell: IQM over runs [95 % CI] of each metric."""
    zoned = any(np.isfinite(r.per_run["zone_slip_speed"]).any() for r in results)
    # (records from before lack progress: shown only where every run of every cell has it, never an
    # IQM over the runs that happen to have it under a "runs x episodes" that counts them all)
    measured = all(np.isfinite(r.per_run["progress"]).all() for r in results)
    ref = all((np.isfinite(r.per_run["reference_progress"]) | (r.per_run["terminated"] == 1)).all() for r in results)
    head = (
        "| curvature | μ | contact | runs × episodes | success (v2) | success (v1) | cross-track (cm) | slip (cm/s) "
        "| time slipping "
        "| speed on tight bends (m/s) |"
        + (" slip on zones (cm/s) | time slipping on zones | success without sliding (v1) |" if zoned else "")
        + (" progress / schedule | ended early |" if measured else "")
        + (" distance / reference |" if ref else "")
    )
    lines = [head, "|" + "---|" * (head.count("|") - 1)]

    shown = ["success", "success_v1", "cross_track", "slip_speed", "slipping", "bend_speed"]
    shown += ["zone_slip_speed", "zone_slipping", "clean_success"] if zoned else []
    shown += ["progress", "terminated"] if measured else []
    shown += ["reference_progress"] if ref else []
    for r in results:
        runs, eps = r.per_run["success"].shape
        lines.append(
            f"| {r.curvature} | {FRICTION_BUCKETS[r.friction]:g} | {r.contact_model} | {runs} × {eps} | "
            + " | ".join(format_cell(r.per_run[m], m) for m in shown)
            + " |"
        )
    return "\n".join(lines)


# ------------------------------------------------------------------ records of a protocol run


def load_record(spec: str) -> tuple[str, dict]:
    """``LABEL=FILE.json``: the label and the protocol record that ``--protocol test --json`` wrote there;
    a UsageError naming the label if the file is missing, unreadable or not such a record."""
    import json

    from gimball_env.cli import UsageError

    label, sep, path = spec.rpartition("=")
    if not sep or not label:
        raise UsageError(f"baseline {spec!r}: expected LABEL=FILE.json")
    try:
        record = json.loads(Path(path).read_text())
    except (OSError, ValueError) as e:
        raise UsageError(f"baseline {label!r}: cannot read {path}: {e}") from None
    if not isinstance(record, dict) or "cells" not in record or "test_set_sha256" not in record:
        raise UsageError(
            f"baseline {label!r}: {path} is not a protocol record (agents.evaluate --protocol test --json)"
        )
    return label, record


def results_record(
    policies, env_id: str, env_kwargs: dict, episodes: int, seeds: dict, results, robots: str = "nominal"
) -> dict:
    """What ``--protocol test --json`` writes: the task, the test set's hash, each run (its
    model file and, from its run folder, its training steps, wall time and command), and every
    cell's per-run, per-episode metrics -- enough to recompute every number of the table."""
    from agents.runs import find_run_config, read_yaml, repo_relative

    runs = []
    for p in policies:
        model = getattr(p, "name", None)
        shown = str(model or p)
        # a model inside a checkout by its path there (no machine paths in records)
        entry = {"policy": repo_relative(Path(shown)) if shown.endswith(".zip") else shown}
        cfg = find_run_config(Path(model)) if model and model.endswith(".zip") else None
        if cfg is not None:
            summary = cfg.parent / "train_summary.yml"
            if summary.exists():
                entry.update(
                    {
                        k: v
                        for k, v in read_yaml(summary, "train_summary").items()
                        if k in ("timesteps", "wall_seconds", "interrupted")
                    }
                )
            config = read_yaml(cfg, "config")
            entry.update(
                command=config.get("command"),
                seed=config.get("seed"),
                algo=config.get("algo", "ppo"),
                vec_env=config.get("vec_env"),
            )
            if config.get("trained_from"):  # a warm start: its steps and wall time are this stage's only
                entry["trained_from"] = {k: config["trained_from"].get(k) for k in ("model", "timesteps")}
        runs.append(entry)
    return {
        "protocol": PROTOCOL_VERSION,
        "env_id": env_id,
        "env_kwargs": env_kwargs,
        "episodes": episodes,
        "robots": robots,
        "test_set_sha256": held_out_hash(env_id, env_kwargs, seeds),
        "runs": runs,
        "cells": [
            {
                "curvature": r.curvature,
                "friction": r.friction,
                "contact_model": r.contact_model,
                **{m: r.per_run[m].tolist() for m in METRICS},
            }
            for r in results
        ],
    }


def cells_of(record: dict) -> list[CellResult]:
    """The CellResults of a ``results_record``."""
    version = record.get("protocol", 1)
    return [
        CellResult(
            c["curvature"],
            c["friction"],
            c["contact_model"],
            _with_derived({m: np.array(cell_metric(c, m), float) for m in METRICS}, version),
        )
        for c in record["cells"]
    ]


def as_v2(record: dict) -> dict:
    """A record in protocol v2's form: a v1 record's cells get ``success_v1`` (its stored success)
    and ``success`` scored under v2 from its inputs (NaN where it lacks them). For merging records
    written under both."""
    if record.get("protocol", 1) >= 2:
        return record
    cells = []
    for c, r in zip(record["cells"], cells_of(record)):
        cells.append({**c, "success_v1": c["success"], "success": r.per_run["success"].tolist()})
    return {**record, "protocol": PROTOCOL_VERSION, "cells": cells}


def rescore_record(record: dict) -> dict:
    """A protocol v1 record with ``reference_progress`` added to each episode, from its stored
    progress over the schedule: the distance covered, progress x target speed x EPISODE_SECONDS
    (an episode that did not end early ran the whole time), over the reference distance of the
    same episode (the same seed, mu and contact: its path, zones and profile do not depend on the
    policy). Episodes that ended early get NaN (they fail v2 whatever it is); a record without
    progress is returned unchanged (v2 cannot be scored from it). Returns a new record."""
    if (
        record.get("protocol", 1) >= 2
        or "rescored" in record
        or not all("progress" in c and "terminated" in c for c in record["cells"])
    ):
        return record
    kwargs = {k: v for k, v in record["env_kwargs"].items() if k not in ("friction", "contact_model")}
    seeds = held_out_set(record["env_id"], kwargs, record["episodes"])
    # the reference distances are those of today's paths and zones: only right if they are the record's
    now = held_out_hash(record["env_id"], kwargs, seeds)
    if now != record["test_set_sha256"]:
        raise ValueError(
            f"{record['env_id']} {record['env_kwargs']}: the record's test set (sha256 "
            f"{record['test_set_sha256'][:16]}) is not this code's ({now[:16]}): its episodes' paths or "
            "zones have changed, so their reference distances cannot be recomputed"
        )
    cells = []
    for c in record["cells"]:
        env = gym.make(
            record["env_id"],
            **{**kwargs, "friction": FRICTION_BUCKETS[c["friction"]], "contact_model": c["contact_model"]},
        )
        u = env.unwrapped
        refs = []
        for seed in seeds[c["curvature"]]:
            env.reset(seed=seed)
            refs.append(u.reference_distance_at(EPISODE_SECONDS))
        env.close()
        rows = []
        for prog, term in zip(c["progress"], c["terminated"]):
            rows.append(
                [
                    p * u.target_speed * EPISODE_SECONDS / r if (t == 0 and r > 0) else math.nan
                    for p, t, r in zip(prog, term, refs)
                ]
            )
        cells.append({**c, "reference_progress": rows})
    return {
        **record,
        "cells": cells,
        "rescored": "reference_progress added from the stored progress by agents.protocol.rescore_record (protocol v2)",
    }
