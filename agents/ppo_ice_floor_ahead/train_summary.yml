timesteps: 1003520
wall_seconds: 1384.4
interrupted: false
signal: null
