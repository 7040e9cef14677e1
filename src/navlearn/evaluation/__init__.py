"""Evaluation: the paper's metrics over episode records (more to come: suites, paired trials,
BARN, tables and figures)."""
