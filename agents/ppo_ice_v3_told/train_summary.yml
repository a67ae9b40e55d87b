timesteps: 1003520
wall_seconds: 1779.6
interrupted: false
signal: null
