"""The physics backends the step sequence runs on (:meth:`gimball_env.core.Tasks.physics`):
one robot's ``MjData`` (the single env) and a ``mujoco.batch``'s arrays (the batched env). Each
sets the shell's push, the controls and the floor-shell pair's friction of the robots it is
given, reads their contact points, and steps them."""

from __future__ import annotations

import mujoco
import numpy as np


class DataSim:
    """One robot's ``model`` and ``data``: ``pair`` the floor-shell pair, ``shell`` the body pushes act on."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, pair: int, shell: int):
        self.model, self.data, self.pair, self.shell = model, data, pair, shell

    def push(self, sel, forces) -> None:
        self.data.xfrc_applied[self.shell, :3] = forces if np.ndim(forces) == 0 else forces[0]

    def control(self, sel, ctrl) -> None:
        self.data.ctrl[:] = ctrl

    def floor(self, sel, rows) -> None:
        self.model.pair_friction[self.pair] = rows[0]

    def contact_points(self, sel):
        q = self.data.qpos
        return q[0:1], q[1:2]

    def advance(self, ids, nstep: int) -> None:
        mujoco.mj_step(self.model, self.data, nstep=nstep)


class BatchSim:
    """A ``mujoco.batch`` and views of its arrays (qpos, ctrl, xfrc_applied, pair_friction), the
    robots picked by rows ``sel`` of the arrays and ``ids`` of the batch (None: all)."""

    def __init__(
        self,
        batch,
        qpos: np.ndarray,
        ctrl: np.ndarray,
        xfrc: np.ndarray,
        pair_friction: np.ndarray,
        pair: int,
        shell: int,
    ):
        self.batch, self.qpos, self.ctrl, self.xfrc, self.pair_friction = batch, qpos, ctrl, xfrc, pair_friction
        self.pair, self.shell = pair, shell

    def push(self, sel, forces) -> None:
        self.xfrc[sel, self.shell, :3] = forces

    def control(self, sel, ctrl) -> None:
        self.ctrl[sel] = ctrl

    def floor(self, sel, rows) -> None:
        self.pair_friction[sel, self.pair] = rows

    def contact_points(self, sel):
        return self.qpos[sel, 0], self.qpos[sel, 1]

    def advance(self, ids, nstep: int) -> None:
        self.batch.step(ids, nstep=nstep)
