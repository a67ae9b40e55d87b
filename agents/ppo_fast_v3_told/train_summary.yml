timesteps: 1003520
wall_seconds: 1344.8
interrupted: false
signal: null
