timesteps: 1003520
wall_seconds: 336.7
interrupted: false
signal: null
