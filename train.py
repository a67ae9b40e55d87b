#!/usr/bin/env python
"""Train PPO on GimBall-v0 with stable-baselines3: a checkout's command line, ``python train.py``.

The command is agents.train_cli's (also installed as the ``gimball-train`` console script, so that
an installed package has no top-level module named ``train``); its docstring and ``--help`` say
what it does. Its names stay importable from here, as they were.
"""

from __future__ import annotations

import sys

from agents.train_cli import *  # noqa: F403  (the command's names, importable from here as before)
from agents.train_cli import eval_zoo_string, _main, cli, main  # noqa: F401

if __name__ == "__main__":
    sys.exit(cli())
