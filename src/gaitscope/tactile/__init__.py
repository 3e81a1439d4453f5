"""Pressure walkway analysis and vision–tactile fusion (seed 000)."""
