timesteps: 1003520
wall_seconds: 4729.9
interrupted: false
signal: null
