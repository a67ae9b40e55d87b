"""Command-line helpers of the agents' commands (the shared ones live in gimball_env.cli)."""

from __future__ import annotations

import signal

from gimball_env.cli import ArgumentParser, HelpFormatter, UsageError, check_kwargs, parse_kv, run  # noqa: F401  (re-exported)


def make_env(env_id: str, **kwargs):
    """``gym.make`` with GimBall's environments registered: a picklable factory for
    ``make_vec_env`` whose subprocess workers (forkserver, spawn) start without them.

    In a worker process SIGINT is ignored: Ctrl-C reaches the whole process group,
    and the parent, which saves the run, closes its workers itself."""
    import multiprocessing

    import gymnasium as gym

    import gimball_env  # noqa: F401  (registers GimBall-v0)

    if multiprocessing.parent_process() is not None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    return gym.make(env_id, **kwargs)


def check_env_id(env_id: str) -> None:
    """A UsageError naming ``--env-id`` unless ``env_id`` is a registered Gymnasium id."""
    import gymnasium as gym

    try:
        gym.spec(env_id)
    except gym.error.Error as e:
        raise UsageError(f"--env-id: {e}") from None
