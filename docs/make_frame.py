"""Render the README's picture: the shipped point-contact policy 8 s into a held-out random path.

MUJOCO_GL=egl python docs/make_frame.py [--out docs/gimball.png]
"""

import argparse

import gymnasium as gym
import matplotlib

import gimball_env  # noqa: F401
from agents.evaluate import SB3Policy

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--out", default="docs/gimball.png")
args = ap.parse_args()
env = gym.make("GimBall-v0", render_mode="rgb_array", width=640, height=480)
policy = SB3Policy("agents/ppo_point_mu0.2")
obs, _ = env.reset(seed=7)
for _ in range(160):
    obs, *_ = env.step(policy(obs, env.unwrapped))
plt.imsave(args.out, env.render())
print(f"wrote {args.out}")
