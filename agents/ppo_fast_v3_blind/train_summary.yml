timesteps: 1003520
wall_seconds: 929.7
interrupted: false
signal: null
