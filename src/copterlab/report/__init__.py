"""copterlab.report."""
