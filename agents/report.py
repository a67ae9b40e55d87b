"""``python -m agents.report``: evaluate every shipped policy; write agents/RESULTS.md, the shipped
agents' READMEs and the learning curves. The command lives in :mod:`agents.reporting.shipped`."""

from agents.reporting.shipped import main

if __name__ == "__main__":
    main()
