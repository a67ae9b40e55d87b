"""Draw docs/protocol_reference.png: one ice test path, its floor, the feasible speed and who drives it.

    MUJOCO_GL=egl python docs/make_reference_figure.py            # the figure of docs/protocol.md

The fourth tight test path of the ice task (seed 1000000010, mu = 0.2 off the zones, point
contact; the one where the blind policy's protocol record slides most on the zones, 60 % of its
zone time): its curvature, the floor's mu under it (the friction zones), the feasible speed
profile (info["reference_speed"]'s source, gimball_env.reference), the speed along the path
of the oracle (agents.model_based, which plans with the profile) and of a blind policy
(agents/ppo_robust_blind: no mu, no zones in training), each over its own episode, and the
v3 reward each earns along the path: every episode on GimBallIce-v3 (its physics at 50/12 ms;
the v1 figure's episodes, at 2 ms, look the same to the eye).
"""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import gimball_env  # noqa: E402,F401
from agents.evaluate import make_policy  # noqa: E402
from agents.model_based import ModelBasedController  # noqa: E402
from agents.protocol import held_out_set  # noqa: E402
from gimball_env.files import atomic_write  # noqa: E402

ENV_ID, MU, CONTACT, PATH_INDEX = "GimBallIce-v3", 0.2, "point", 3
OUT = ROOT / "docs" / "protocol_reference.png"


def ride(policy, seed):
    env = gym.make(ENV_ID, friction=MU, contact_model=CONTACT)
    u = env.unwrapped
    obs, _ = env.reset(seed=seed)
    policy.reset(u)
    s, v, slip, r = [], [], [], []
    while True:
        obs, reward, term, trunc, info = env.step(policy(obs, u))
        s.append(info["progress"])
        v.append(info["path_speed"])
        slip.append(info["slipping"])
        r.append(reward)
        if term or trunc:
            break
    return env, np.array(s), np.array(v), np.array(slip, bool), np.array(r)


def main():
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    seed = held_out_set(ENV_ID, {}, PATH_INDEX + 1)["tight"][PATH_INDEX]
    env, s_o, v_o, slip_o, r_o = ride(ModelBasedController(), seed)
    _, s_b, v_b, slip_b, r_b = ride(make_policy("ppo_robust_blind"), seed)
    u = env.unwrapped
    reach = max(s_o.max(), s_b.max())
    path = u.path
    n = int(np.searchsorted(path.s, reach)) + 1
    prof = u.reference
    mu = u.friction_at(path.points[:n])
    fig, ax = plt.subplots(4, 1, figsize=(8, 9), sharex=True, constrained_layout=True)
    ax[0].plot(path.s[:n], path.curvature[:n], color="k")
    ax[0].set_ylabel("curvature (1/m)")
    ax[1].plot(path.s[:n], mu, color="tab:blue")
    ax[1].set_yscale("log")
    ax[1].set_ylabel("floor μ")
    ax[2].plot(path.s[:n], prof.speed[:n], color="k", lw=2, label="feasible speed profile (reference)")
    ax[2].plot(s_o, v_o, color="tab:green", label="oracle (model-based, plans with the profile)")
    ax[2].plot(s_b, v_b, color="tab:red", alpha=0.8, label="blind policy (ppo_robust_blind)")
    ax[2].scatter(s_b[slip_b], v_b[slip_b], s=6, color="tab:red", label="blind policy slipping")
    if slip_o.any():
        ax[2].scatter(s_o[slip_o], v_o[slip_o], s=6, color="tab:green", marker="x", label="oracle slipping")
    ax[2].set_ylabel("speed along the path (m/s)")
    ax[2].legend(fontsize=8, loc="lower left")
    ax[3].plot(s_o, r_o, color="tab:green", label=f"oracle: return {r_o.sum():.0f}")
    ax[3].plot(s_b, r_b, color="tab:red", alpha=0.8, label=f"blind policy: return {r_b.sum():.0f}")
    ax[3].axhline(0.0, color="k", lw=0.5)
    ax[3].set_ylabel("v3 reward per step")
    ax[3].set_xlabel("arc length s (m)")
    ax[3].legend(fontsize=8, loc="lower left")
    ax[0].set_title(f"{ENV_ID}, tight test path {seed}, μ = {MU:g} off the zones, {CONTACT} contact")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    atomic_write(OUT, lambda f: f.write(buf.getvalue()))
    print(
        f"wrote {OUT}: oracle slipping {100 * slip_o.mean():.0f} % of its time, blind policy "
        f"{100 * slip_b.mean():.0f} %; v3 return: oracle {r_o.sum():.0f}, blind policy {r_b.sum():.0f}"
    )


if __name__ == "__main__":
    main()
