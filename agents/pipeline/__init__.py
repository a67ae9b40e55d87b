"""The baselines pipeline: every published baseline rebuilt from one manifest, ``python -m agents.baselines``.

Its parts: :mod:`~agents.pipeline.manifest` (the schema and its checks), :mod:`~agents.pipeline.jobs`
(runs and their hashes), :mod:`~agents.pipeline.store` (run folders, records, atomic writes,
digests, version checks), :mod:`~agents.pipeline.scheduler` (training and evaluating: a pool,
Ray, SIGTERM); the pages it renders are :mod:`agents.reporting.pages`, and its command line is
:mod:`agents.baselines`, above both.

What it does and how to run it: the command's own documentation, :mod:`agents.baselines`.
"""
