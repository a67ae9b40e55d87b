timesteps: 1003520
wall_seconds: 1222.6
interrupted: false
signal: null
