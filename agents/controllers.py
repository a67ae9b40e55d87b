"""The names of the controllers the evaluators, the protocol and the baselines manifest take
(no import of the env: a manifest is checked before anything heavy loads)."""

# the oracle (agents.model_based), told the episode's robot, or only the nominal one
# (``robot_randomization``: a controller built from the datasheet)
CONTROLLERS = ("model-based", "model-based-nominal")
