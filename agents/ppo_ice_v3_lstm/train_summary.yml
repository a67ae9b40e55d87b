timesteps: 1003520
wall_seconds: 2277.8
interrupted: false
signal: null
