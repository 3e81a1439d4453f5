"""Single RGB-D camera: depth filtering, back-projection, keyframe map, masked relocalization (seed 001 §II)."""
