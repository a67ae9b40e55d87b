"""``python -m agents.sweep``: the slip sweep (``gimball_env.slip_sweep``) with policy cells.

    python -m agents.sweep --mu 0.05 0.5 --contact point --manoeuvre policy --policy model-based
    python -m agents.sweep --manoeuvre policy circle --policy ppo_robust --out sweep_robust

The same command, flags and outputs as ``python -m gimball_env.slip_sweep``, which runs the
scripted manoeuvres on its own: policies are this package's (a layer above the env's), so
the sweep is given the two things it needs of them here. :func:`check_policy` loads a
policy before anything runs (a missing or unreadable one is refused) and names the files
it came from by their digest (a resume refuses rows of another model at the same path);
:func:`policy_rows` plays policy cells as every evaluator plays episodes
(:func:`agents.rollout.play`) and scores them by the sweep's rule
(:func:`gimball_env.slip_sweep.simulate.policy_row`). ``gimball-sweep`` is this command.
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

from gimball_env.cli import console_entry, run as run_cli

PROG = "python -m agents.sweep"


def check_policy(spec: str) -> str | None:
    """Load the policy ``spec`` names (refused with a UsageError when it cannot be): the
    sha256 over the files it was loaded from (None for the model-based controller)."""
    from agents.evaluate import make_policy

    policy = make_policy(spec)
    files = [
        Path(p)
        for p in (getattr(policy, "name", None), getattr(policy, "stats", None))
        if p is not None and Path(p).is_file()
    ]
    if not files:
        return None
    h = hashlib.sha256()
    for f in files:
        h.update(f.read_bytes())
    return h.hexdigest()


def policy_rows(cells) -> dict:
    """The rows of policy cells, by key: each cell one episode of its policy
    (:func:`agents.rollout.play`: a trained policy through its SB3 wrappers) on its contact
    and friction, cut at its duration (the env's ``max_episode_seconds``). The cells of one
    policy and floor play side by side, their seeds in one batch (the same episodes, to the
    bit: ``tests/test_slip_sweep.py``)."""
    import gimball_env  # noqa: F401  (registers the envs)
    from agents.evaluate import make_policy, policy_env_id
    from agents.rollout import play
    from gimball_env.slip_sweep.simulate import policy_row

    groups, policies = {}, {}
    for cell in cells:
        groups.setdefault((cell.policy, cell.contact_params(), cell.mu, cell.duration), []).append(cell)
    rows = {}
    for (spec, c, mu, duration), group in groups.items():
        if spec not in policies:
            policies[spec] = make_policy(spec)
        policy = policies[spec]
        task = dict(getattr(policy, "task", {}))  # a trained policy runs on the task it was trained for
        task.update(contact_model=c.model, friction=mu, patch_diameter=c.patch_diameter, max_episode_seconds=duration)
        episodes = play(policy, policy_env_id(policy), task, [cell.seed for cell in group], n_envs=len(group))
        for cell, ep in zip(group, episodes):
            rows[cell.key] = policy_row(cell, ep)
    return rows


def main(argv=None):
    from gimball_env.slip_sweep.cli import command

    return run_cli(PROG, lambda a: command(a, policies=sys.modules[__name__], prog=PROG), argv)


cli = console_entry(main)  # the console script gimball-sweep (pyproject.toml)

if __name__ == "__main__":
    main()
