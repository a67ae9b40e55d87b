timesteps: 1003520
wall_seconds: 3712.6
interrupted: false
signal: null
