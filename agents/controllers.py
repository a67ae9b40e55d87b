"""The names the evaluators, the protocol and the baselines manifest take for controllers and
test robot sets (no import of the env: a manifest is checked before anything heavy loads)."""

# the oracle (agents.model_based), told the episode's robot, or only the nominal one
# (``robot_randomization``: a controller built from the datasheet)
CONTROLLERS = ("model-based", "model-based-nominal")

# the protocol's test robot sets: each one's robot_randomization (None: the task's own robot;
# agents.protocol.robot_set_kwargs)
ROBOT_SETS = {"nominal": None, "perturbed": "hard"}
