"""Joint and segment angles.

Body frame {H}, floor plane, seed 001 Table I features, clinical three-plane angles,
seed 002 sagittal definitions and a Plug-in-Gait-style lower-body model.
"""
