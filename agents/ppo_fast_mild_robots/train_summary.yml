timesteps: 1003520
wall_seconds: 1398.1
interrupted: false
signal: null
