"""What an evaluated episode was, step by step: one recorder for every evaluator.

:class:`EpisodeRecorder` takes the steps of a batch of episodes (N envs side by side, as a
vector env gives them, or one env) and hands back each finished episode as an
:class:`Episode`: its seed, return, how it ended, and the per-step columns of the task's
``info`` that evaluation reads (cross-track error, slip, speed, curvature, progress, the
friction zone, the reference distance).  The protocol's metrics
(:func:`agents.protocol.episode_metrics`), ``agents.evaluate``'s table rows and the training
callbacks' episode statistics are computed from these records, so each metric has one
definition whatever ran the episode.

A step whose simulation went unstable carries no task fields (``info`` holds only
``sim_unstable``): it counts in the episode's length and time, and its columns hold none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gimball_env.scoring import REWARD_TERMS

REWARD_FIELDS = tuple(f"reward_{t}" for t in REWARD_TERMS)  # summed in this order, as the env sums them
assert len(REWARD_FIELDS) == 8
# the info fields an episode keeps per step (its stable steps)
COLUMNS = (
    "cross_track_error",
    "slip_speed",
    "slipping",
    "friction_zone",
    "path_curvature",
    "speed",
    "progress",
    "path_speed",
    "spin_slip",
    "friction_usage",
    "reference_distance",
)
_BOOL = ("slipping",)
_INT = ("friction_zone",)


@dataclass
class Episode:
    """One finished episode: ``seed`` (None where the env drew its own), ``steps`` (env steps,
    unstable ones included), ``dt`` (s per step), the task's ``target_speed``, ``start_progress`` (the path progress at the
    reset), ``return_``, whether the env ``terminated`` or ``truncated`` it and whether its last
    step was ``unstable``, and ``columns``: arrays over its stable steps of each COLUMNS field.
    ``reference_end``: the profile's distance at the episode's end (its last step's
    ``reference_distance``, or, when that step was unstable, what the env's profile gives at
    that time)."""

    seed: int | None
    steps: int
    dt: float
    target_speed: float
    start_progress: float
    return_: float
    terminated: bool
    truncated: bool
    unstable: bool
    columns: dict = field(repr=False)
    reference_end: float = math.nan

    @property
    def time(self) -> float:
        """The episode's simulated time (s), its steps' dt added one by one as the env's clock."""
        t = 0.0
        for _ in range(self.steps):
            t += self.dt
        return t

    @property
    def covered(self) -> float:
        """Path progress (m) from the reset to the last step (0 when that step was unstable: it
        reports none)."""
        if self.unstable or not len(self.columns["progress"]):
            return 0.0
        return float(self.columns["progress"][-1]) - self.start_progress

    @property
    def ended_early(self) -> bool:
        """Terminated (off the path, fallen over, at the path's end) or unstable."""
        return self.terminated or self.unstable


class EpisodeRecorder:
    """Records the episodes of ``n`` envs stepped side by side.

    ``begin(i, start_progress, seed)`` when env i starts an episode (after its reset);
    ``step(i, terminated, truncated, info)`` for each of its steps, ``info`` that step's info
    dict (of env i alone); when the step ends the episode it returns the :class:`Episode`
    (and env i is idle until the next ``begin``), else None.  The return adds each step's
    reward as the env computed it, the sum of its ``reward_*`` terms in the env's order (a
    vector env's reward array may be a float32 copy), 0 for an unstable step.
    ``dt`` and ``target_speed``: the task's.  ``reference_at(i, t)``: a callable giving env i's reference distance at time t, asked
    only when an episode's last step was unstable."""

    def __init__(self, n: int, dt: float, target_speed: float, reference_at=None):
        self.n, self.dt, self.target_speed, self.reference_at = n, float(dt), float(target_speed), reference_at
        self._open = [None] * n

    def clear(self) -> None:
        """Forget the open episodes (every env idle until its next ``begin``)."""
        self._open = [None] * self.n

    def begin(self, i: int, start_progress: float, seed: int | None = None) -> None:
        self._open[i] = {
            "seed": seed,
            "start": float(start_progress),
            "steps": 0,
            "return": 0.0,
            "rows": {k: [] for k in COLUMNS},
        }

    def active(self, i: int) -> bool:
        return self._open[i] is not None

    def step(self, i: int, terminated: bool, truncated: bool, info: dict) -> Episode | None:
        ep = self._open[i]
        if ep is None:
            return None
        ep["steps"] += 1
        unstable = bool(info.get("sim_unstable", False))
        if not unstable:
            r = [info[key] for key in REWARD_FIELDS]
            ep["return"] += float(r[0] + r[1] + r[2] + r[3] + r[4] + r[5] + r[6] + r[7])
            rows = ep["rows"]
            for key in COLUMNS:
                rows[key].append(info[key])
        if not (terminated or truncated):
            return None
        self._open[i] = None
        cols = {
            k: np.array(v, dtype=bool if k in _BOOL else np.int64 if k in _INT else np.float64)
            for k, v in ep["rows"].items()
        }
        out = Episode(
            ep["seed"],
            ep["steps"],
            self.dt,
            self.target_speed,
            ep["start"],
            ep["return"],
            bool(terminated),
            bool(truncated),
            unstable,
            cols,
        )
        if not unstable:
            out.reference_end = float(info["reference_distance"])
        elif self.reference_at is not None:
            out.reference_end = float(self.reference_at(i, out.time))
        return out
