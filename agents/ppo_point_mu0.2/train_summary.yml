interrupted: false
timesteps: 1003520
wall_seconds: 895.7
