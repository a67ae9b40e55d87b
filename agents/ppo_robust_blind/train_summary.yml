interrupted: false
timesteps: 1503232
wall_seconds: 1375.0
