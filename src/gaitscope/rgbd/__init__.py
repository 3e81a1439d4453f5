"""Single RGB-D camera (seed 001 §II).

Depth filtering, back-projection, keyframe map and masked relocalization.
"""
