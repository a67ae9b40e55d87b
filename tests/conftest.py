import os

# Headless rendering on machines without a display (PHYSICS.md: EGL works here).
os.environ.setdefault("MUJOCO_GL", "egl")
