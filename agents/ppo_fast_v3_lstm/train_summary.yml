timesteps: 1003520
wall_seconds: 3143.5
interrupted: false
signal: null
