timesteps: 1003520
wall_seconds: 803.7
interrupted: false
signal: null
