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

import shutil
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from gimball_env.files import atomic_write

METRICS = ("cross_track_mean", "slip_speed_mean", "slipping_fraction", "progress_ratio", "speed_mean",
           "terminated_early")  # fmt: skip


class EpisodeStats:
    """Per-env sums over the running episode; a dict of METRICS for each finished one."""

    def __init__(self, target_speed: float):
        self.target_speed = float(target_speed)
        self.running: dict[int, list] = {}
        self.finished: list[dict] = []

    def add(self, env_index: int, info: dict, done: bool):
        acc = self.running.setdefault(env_index, [0, 0.0, 0.0, 0, 0.0, 0.0])
        if "cross_track_error" in info:  # (a truncation by instability carries no task fields)
            acc[0] += 1
            acc[1] += abs(info["cross_track_error"])
            acc[2] += info["slip_speed"]
            acc[3] += bool(info["slipping"])
            acc[4] += info["path_speed"]
            acc[5] += info["speed"]
        if done:
            n = max(acc[0], 1)
            truncated = bool(info.get("TimeLimit.truncated", False)) or bool(info.get("sim_unstable", False))
            self.finished.append({
                "cross_track_mean": acc[1] / n, "slip_speed_mean": acc[2] / n, "slipping_fraction": acc[3] / n,
                "progress_ratio": acc[4] / n / self.target_speed, "speed_mean": acc[5] / n,
                "terminated_early": float(not truncated),
            })  # fmt: skip
            del self.running[env_index]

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


def _target_speed(venv) -> float:
    return float(venv.get_attr("target_speed")[0])


class RolloutMetrics(BaseCallback):
    """``gimball/rollout/*`` from the training envs' infos."""

    def _on_training_start(self):
        self.stats = EpisodeStats(_target_speed(self.training_env))

    def _on_step(self) -> bool:
        for i, (info, done) in enumerate(zip(self.locals["infos"], self.locals["dones"])):
            self.stats.add(i, info, bool(done))
        return True

    def _on_rollout_end(self):
        self.stats.flush(self.logger, "gimball/rollout")


class GimBallEval(EvalCallback):
    """EvalCallback that also logs ``gimball/eval/*`` and prints one line of them per evaluation,
    and writes ``<log_dir>/evaluations.npz`` atomically (SB3 writes it in place: a kill in the
    middle of ``np.savez`` would leave a broken learning curve)."""

    def __init__(self, eval_env, log_dir: Path, **kwargs):
        self._final = Path(log_dir) / "evaluations.npz"
        self._pending = Path(log_dir) / ".pending"
        super().__init__(eval_env, log_path=str(self._pending), **kwargs)
        self.stats = EpisodeStats(_target_speed(eval_env))

    def _log_success_callback(self, locals_, globals_):
        super()._log_success_callback(locals_, globals_)
        self.stats.add(locals_["i"], locals_["info"], bool(locals_["done"]))

    def _on_step(self) -> bool:
        evaluating = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
        if evaluating:
            self.stats.running.clear()
        keep_going = super()._on_step()
        if evaluating:
            eps = self.stats.finished
            if eps and self.verbose >= 1:
                means = {k: float(np.mean([e[k] for e in eps])) for k in METRICS}
                print(f"Eval gimball: cross-track {100 * means['cross_track_mean']:.2f} cm, slip "
                      f"{100 * means['slip_speed_mean']:.3f} cm/s ({100 * means['slipping_fraction']:.1f} % of the time), "
                      f"progress {means['progress_ratio']:.3f} of schedule, speed {means['speed_mean']:.3f} m/s, "
                      f"{int(sum(e['terminated_early'] for e in eps))} of {len(eps)} ended early")  # fmt: skip
            self.stats.flush(self.logger, "gimball/eval")
            self.logger.dump(self.num_timesteps)
            written = self._pending / "evaluations.npz"
            if written.exists():
                data = written.read_bytes()
                atomic_write(self._final, lambda f: f.write(data))
        return keep_going

    def _on_training_end(self):
        shutil.rmtree(self._pending, ignore_errors=True)
