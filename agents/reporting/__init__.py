"""What the project renders from its records: the pipeline's pages (:mod:`agents.reporting.pages`)."""
