timesteps: 1003520
wall_seconds: 1038.5
interrupted: false
signal: null
