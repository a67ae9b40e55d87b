"""Slip across friction settings: a grid of (mu, contact model, manoeuvre, seed) cells.

Library: :func:`make_grid`, :func:`run_sweep`; command::

    python -m gimball_env.slip_sweep --mu 0.05 0.1 0.2 0.4 0.8 --contact point patch:0.5 patch:2 \\
        --manoeuvre circle brake ramp onset --out docs/slip_sweep

Scripted manoeuvres run on the ideal lean rig (:mod:`gimball_env.rig`) with the
robot's numbers, so the analytic predictions apply exactly:

- ``circle``: accelerate at omega_dot to omega_end at lean theta (the paper's run), hold.
- ``brake``: the circle, then brake at ``brake_decel`` to rest.
- ``ramp``: constant omega_dot for the whole run: the speed rises until the
  lateral share exhausts the friction, and the onset speed is measured.
- ``onset``: a patch-diameter scan (48 diameters around the elliptic boundary)
  of the circle's acceleration phase; the smallest diameter that does not
  slip is the measured onset diameter.
- ``policy``: episodes of GimBall-v0 under an SB3 zip (with its VecNormalize
  statistics, via ``--policy``) or ``model-based``; slip from the env's info.

The package, one job a module:

- :mod:`~gimball_env.slip_sweep.grid`: the cells and the validation of every setting;
- :mod:`~gimball_env.slip_sweep.simulate`: running cells (the rig through
  ``mujoco.rollout``, policies in the env) and the backends: ``process`` (a
  process pool, each worker running its cells as one batched rollout; the
  default, fastest here, see ``benchmarks/sweep_backends.py``), ``rollout``
  (threads), ``ray``. Results do not depend on the backend;
- :mod:`~gimball_env.slip_sweep.store`: ``cells.csv`` and ``settings.json``,
  crash-safe, and what ``--resume`` may build on;
- :mod:`~gimball_env.slip_sweep.reporting`: ``report.md`` and the figures;
- :mod:`~gimball_env.slip_sweep.cli`: the command.
"""

from gimball_env.slip_sweep.grid import MANOEUVRES, Cell, make_grid, parse_contact
from gimball_env.slip_sweep.reporting import plots, report
from gimball_env.slip_sweep.simulate import BACKENDS, ONSET_SCAN, USAGE_SLIP, run_cells, run_sweep, simulate_batch
from gimball_env.slip_sweep.store import COLUMNS, DATA_COLUMNS, read_csv

from gimball_env.slip_sweep.cli import main  # noqa: E402  (last: it uses the modules above)

__all__ = [
    "BACKENDS",
    "COLUMNS",
    "DATA_COLUMNS",
    "MANOEUVRES",
    "ONSET_SCAN",
    "USAGE_SLIP",
    "Cell",
    "main",
    "make_grid",
    "parse_contact",
    "plots",
    "read_csv",
    "report",
    "run_cells",
    "run_sweep",
    "simulate_batch",
]
