timesteps: 1003520
wall_seconds: 1007.6
interrupted: false
signal: null
