timesteps: 1003520
wall_seconds: 1434.4
interrupted: false
signal: null
