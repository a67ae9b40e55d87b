timesteps: 1003520
wall_seconds: 4453.1
interrupted: false
signal: null
