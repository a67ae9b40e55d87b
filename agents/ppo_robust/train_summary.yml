timesteps: 1503232
wall_seconds: 4217.9
interrupted: false
signal: null
