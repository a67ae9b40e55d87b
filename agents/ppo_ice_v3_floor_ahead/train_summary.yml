timesteps: 1003520
wall_seconds: 1310.5
interrupted: false
signal: null
