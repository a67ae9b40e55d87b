timesteps: 1003520
wall_seconds: 2543.8
interrupted: false
signal: null
