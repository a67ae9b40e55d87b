timesteps: 1003520
wall_seconds: 1228.9
interrupted: false
signal: null
