from gimball_env.slip_sweep.cli import main

main()
