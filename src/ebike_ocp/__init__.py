"""Minimum-time pacing and power management of an electric bicycle over a known route."""
