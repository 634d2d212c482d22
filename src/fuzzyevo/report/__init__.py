"""Reports from a results database: figures, statistics and ``report.md``."""
