"""Diagnostics of collected data (not used by training or evaluation)."""
