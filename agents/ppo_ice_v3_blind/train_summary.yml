timesteps: 1003520
wall_seconds: 945.9
interrupted: false
signal: null
