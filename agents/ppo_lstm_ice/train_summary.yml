timesteps: 503808
wall_seconds: 1756.6
interrupted: false
signal: null
