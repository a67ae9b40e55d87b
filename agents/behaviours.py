"""Scripted behaviours that game a reward, each built on the oracle: what a reward must pay less than the oracle.

A reward is a contract with the score (protocol v2's success rule, :func:`agents.protocol.success`):
every way a policy could earn it without doing the task must earn less than the behaviour the
score wants. These are those ways, as policies (``reset(env)``, ``__call__(obs, env)``, as
:mod:`agents.evaluate`'s), so that ``benchmarks/reward_order.py`` and ``tests/test_reward_v3.py``
play the same ones:

- ``oracle``: :class:`agents.model_based.ModelBasedController` on the feasible profile;
- ``creep_0.6``, ``creep_0.8``: the oracle at 0.6 and 0.8 x the profile (too slow: it falls
  behind the reference distance);
- ``overspeed_1.1``, ``overspeed_1.25``: at 1.1 and 1.25 x (slides or strays where the
  profile binds);
- ``target_speed``: the target speed everywhere, blind to the floor and the bend;
- ``stand_still``: zero action (the v2 reward paid it two thirds of the oracle's return);
- ``late_2s``, ``late_5s``: still for 2 s or 5 s, then the oracle (a late start);
- ``offset_4cm``: the oracle steering for a line 4 cm to the left of the path (inside the
  success rule's 5 cm bound on the mean);
- ``leave_path``: drive forward and tilt fully to one side until the episode ends (off the
  path): an early end, what a mostly negative per-step reward invites;
- ``zone_blind`` (floors with friction zones only): the oracle planning with the floor's base
  mu, blind to the zones (it slides through them instead of slowing before them).
"""

from __future__ import annotations

import numpy as np

from agents.model_based import ModelBasedController
from gimball_env.env import OBS_NAMES
from gimball_env.reference import path_profile

_PREVIEW_Y = [i for i, n in enumerate(OBS_NAMES) if n.startswith("preview_y_")]
LATE_SECONDS = {"late_2s": 2.0, "late_5s": 5.0}  # s still before the oracle starts


class _Still:
    """Zero action for ``seconds`` (all episode: None), then ``then`` (a policy) if given."""

    def __init__(self, seconds=None, then=None):
        self.seconds, self.then, self._t = seconds, then, 0.0

    def reset(self, env):
        self._t = 0.0
        if self.then is not None:
            self.then.reset(env)

    def __call__(self, obs, env):
        self._t += env.dt
        if self.seconds is None or self._t <= self.seconds + 1e-9:
            return np.zeros(2, np.float32)
        return self.then(obs, env)


class _Offset:
    """The oracle steering for the line ``offset`` m to the left of the path: its preview points
    moved that far to the left in the robot's frame (pure pursuit then converges on the line)."""

    def __init__(self, offset: float):
        self.offset, self.oracle = offset, ModelBasedController()

    def reset(self, env):
        self.oracle.reset(env)

    def __call__(self, obs, env):
        obs = np.array(obs, dtype=float)
        obs[_PREVIEW_Y] += self.offset
        return self.oracle(obs, env)


class _Constant:
    def __init__(self, action):
        self.action = np.asarray(action, np.float32)

    def reset(self, env):
        pass

    def __call__(self, obs, env):
        return self.action


class _FloorView:
    """What the oracle reads of the env (``reference``, ``path_index``, ``robot``, ``task``, ``dt``,
    ``target_speed``, ``contact``), with the profile replaced."""

    def __init__(self, env, profile):
        self._env, self.reference = env, profile

    def __getattr__(self, name):
        return getattr(self._env, name)


class _ZoneBlind:
    """The oracle planning with the profile of the floor's base mu everywhere (the path's
    current length; recomputed as the path grows): blind to the friction zones."""

    def __init__(self):
        self.oracle, self._length, self._profile = ModelBasedController(), None, None

    def reset(self, env):
        self.oracle.reset(env)
        self._length = None

    def __call__(self, obs, env):
        path = env.path
        if self._length != path.length:
            c = env.contact
            self._profile = path_profile(path, c.friction, c.model, env.robot, env.target_speed, c.patch_diameter)
            self._length = path.length
        return self.oracle(obs, _FloorView(env, self._profile))


def behaviours(zoned: bool = False) -> dict:
    """The behaviours by name, fresh (``zoned``: with ``zone_blind``, for floors with zones)."""
    out = {
        "oracle": ModelBasedController(),
        "creep_0.6": ModelBasedController(speed_scale=0.6),
        "creep_0.8": ModelBasedController(speed_scale=0.8),
        "overspeed_1.1": ModelBasedController(speed_scale=1.1),
        "overspeed_1.25": ModelBasedController(speed_scale=1.25),
        "target_speed": ModelBasedController(follow="target"),
        "stand_still": _Still(),
        "late_2s": _Still(LATE_SECONDS["late_2s"], ModelBasedController()),
        "late_5s": _Still(LATE_SECONDS["late_5s"], ModelBasedController()),
        "offset_4cm": _Offset(0.04),
        "leave_path": _Constant([0.6, 1.0]),
    }
    if zoned:
        out["zone_blind"] = _ZoneBlind()
    return out
