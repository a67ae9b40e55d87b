interrupted: false
timesteps: 1003520
wall_seconds: 1043.7
