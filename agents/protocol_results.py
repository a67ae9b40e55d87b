"""``python -m agents.protocol_results``: the baselines' table on the held-out test protocol, from
the records ``--protocol test --json`` wrote. The command lives in :mod:`agents.reporting.tables`."""

from agents.reporting.tables import main

if __name__ == "__main__":
    main()
