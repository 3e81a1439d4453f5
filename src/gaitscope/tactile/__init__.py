"""Pressure walkway analysis and vision–tactile fusion into an equal-proportion skeleton (seed 000)."""
