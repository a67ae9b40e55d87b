timesteps: 1003520
wall_seconds: 1023.8
interrupted: false
signal: null
