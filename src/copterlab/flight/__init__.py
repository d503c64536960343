"""copterlab.flight."""
