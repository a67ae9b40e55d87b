"""Training callbacks: the task's own metrics in TensorBoard, evaluations written safely.

Every finished episode adds, from the ``info`` GimBall-v0 returns each step,
under ``gimball/rollout/`` (training episodes) and ``gimball/eval/``
(EvalCallback's deterministic episodes):

- ``cross_track_mean`` (m): mean |cross-track error|;
- ``slip_speed_mean`` (m/s): mean slip speed of the contact point;
- ``slipping_fraction``: share of steps with the contact sliding;
- ``progress_ratio``: mean speed along the path over the target speed (1: on schedule);
- ``speed_mean`` (m/s): mean speed of the ball;
- ``terminated_early``: 1 for an episode ended by a termination (off the path, fallen), 0 for one
  that ran to its time limit.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from gimball_env.episodes import EpisodeRecorder
from gimball_env.files import atomic_write

METRICS = (
    "cross_track_mean",
    "slip_speed_mean",
    "slipping_fraction",
    "progress_ratio",
    "speed_mean",
    "terminated_early",
)


class EpisodeStats:
    """A dict of METRICS for each finished episode of ``n`` envs, from SB3's per-step infos,
    recorded by gimball_env.episodes.EpisodeRecorder (the evaluators' recorder)."""

    def __init__(self, n: int, dt: float, target_speed: float):
        self.recorder = EpisodeRecorder(n, dt, target_speed)
        self.finished: list[dict] = []

    def clear(self) -> None:
        self.recorder.clear()

    def add(self, env_index: int, info: dict, done: bool):
        rec = self.recorder
        if not rec.active(env_index):
            rec.begin(env_index, math.nan)
        # SB3 marks a time limit and an unstable simulation alike as a truncation
        truncated = bool(info.get("TimeLimit.truncated", False)) or bool(info.get("sim_unstable", False))
        ep = rec.step(env_index, done and not truncated, done and truncated, info)
        if ep is not None:
            c, n = ep.columns, len(ep.columns["cross_track_error"])
            mean = (lambda x: float(np.mean(x))) if n else (lambda x: 0.0)  # noqa: E731  (no stable step: 0)
            self.finished.append(
                {
                    "cross_track_mean": mean(np.abs(c["cross_track_error"])),
                    "slip_speed_mean": mean(c["slip_speed"]),
                    "slipping_fraction": mean(c["slipping"]),
                    "progress_ratio": mean(c["path_speed"]) / ep.target_speed,
                    "speed_mean": mean(c["speed"]),
                    "terminated_early": float(ep.terminated),
                }
            )

    def flush(self, logger, prefix: str) -> int:
        """Record every finished episode's metrics (means over episodes at the next dump)."""
        n = len(self.finished)
        for ep in self.finished:
            for k in METRICS:
                logger.record_mean(f"{prefix}/{k}", ep[k])
        if n:
            logger.record(f"{prefix}/episodes", n)
        self.finished = []
        return n


def _stats(venv) -> EpisodeStats:
    """An EpisodeStats for ``venv``'s envs (its task's dt and target speed)."""
    return EpisodeStats(venv.num_envs, float(venv.get_attr("dt")[0]), float(venv.get_attr("target_speed")[0]))


class RolloutMetrics(BaseCallback):
    """``gimball/rollout/*`` from the training envs' infos."""

    def _on_training_start(self):
        self.stats = _stats(self.training_env)

    def _on_step(self) -> bool:
        for i, (info, done) in enumerate(zip(self.locals["infos"], self.locals["dones"])):
            self.stats.add(i, info, bool(done))
        return True

    def _on_rollout_end(self):
        self.stats.flush(self.logger, "gimball/rollout")


class GimBallEval(EvalCallback):
    """EvalCallback that also logs ``gimball/eval/*`` and prints one line of them per evaluation,
    and writes ``<log_dir>/evaluations.npz`` atomically (SB3 writes it in place: a kill in the
    middle of ``np.savez`` would leave a broken learning curve).

    ``fixed_seed``: every evaluation first seeds the eval envs with it (env i: ``fixed_seed + i``
    at the reset that starts the evaluation, SB3's ``VecEnv.seed``), so each plays the same
    episodes; with ``n_eval_episodes`` a multiple of the envs, each env plays its own seeds'
    episodes. None: each evaluation goes on with the envs' random stream (SB3's behaviour)."""

    def __init__(self, eval_env, log_dir: Path, fixed_seed: int | None = None, **kwargs):
        self._fixed_seed = fixed_seed
        self._final = Path(log_dir) / "evaluations.npz"
        self._pending = Path(log_dir) / ".pending"
        super().__init__(eval_env, log_path=str(self._pending), **kwargs)
        self.stats = _stats(eval_env)

    def _log_success_callback(self, locals_, globals_):
        super()._log_success_callback(locals_, globals_)
        self.stats.add(locals_["i"], locals_["info"], bool(locals_["done"]))

    def _on_step(self) -> bool:
        evaluating = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
        if evaluating:
            self.stats.clear()
            if self._fixed_seed is not None:
                self.eval_env.seed(self._fixed_seed)
        keep_going = super()._on_step()
        if evaluating:
            eps = self.stats.finished
            if eps and self.verbose >= 1:
                means = {k: float(np.mean([e[k] for e in eps])) for k in METRICS}
                print(
                    f"Eval gimball: cross-track {100 * means['cross_track_mean']:.2f} cm, slip "
                    f"{100 * means['slip_speed_mean']:.3f} cm/s ({100 * means['slipping_fraction']:.1f} % of the time), "
                    f"progress {means['progress_ratio']:.3f} of schedule, speed {means['speed_mean']:.3f} m/s, "
                    f"{int(sum(e['terminated_early'] for e in eps))} of {len(eps)} ended early"
                )
            self.stats.flush(self.logger, "gimball/eval")
            self.logger.dump(self.num_timesteps)
            written = self._pending / "evaluations.npz"
            if written.exists():
                data = written.read_bytes()
                atomic_write(self._final, lambda f: f.write(data))
        return keep_going

    def _on_training_end(self):
        shutil.rmtree(self._pending, ignore_errors=True)
