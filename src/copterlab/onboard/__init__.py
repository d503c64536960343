"""copterlab.onboard."""
