timesteps: 1003520
wall_seconds: 346.5
interrupted: false
signal: null
