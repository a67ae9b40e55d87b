timesteps: 1003520
wall_seconds: 1206.3
interrupted: false
signal: null
