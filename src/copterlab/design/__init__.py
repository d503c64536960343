"""copterlab.design."""
