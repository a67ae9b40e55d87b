"""``python -m agents.report``: evaluate every shipped policy; write agents/RESULTS.json, the shipped
agents' READMEs and the learning curves, and render the one results page from them. The command lives in :mod:`agents.reporting.shipped`."""

from agents.reporting.shipped import main

if __name__ == "__main__":
    main()
