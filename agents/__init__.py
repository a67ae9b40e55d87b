"""PPO baselines, the model-based controller and their evaluation for GimBall-v0."""


def load_agent(*args, **kwargs):
    """(model, env) of a shipped agent, run folder or .zip: see :func:`agents.load.load_agent`."""
    from agents.load import load_agent as _load

    return _load(*args, **kwargs)


__all__ = ["load_agent"]
