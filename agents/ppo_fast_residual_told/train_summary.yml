timesteps: 1003520
wall_seconds: 1328.0
interrupted: false
signal: null
