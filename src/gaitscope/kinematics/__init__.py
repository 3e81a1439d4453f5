"""Body frame {H}, floor plane, segment and joint angles (seed 001 Table I, clinical, seed 002, PiG-style)."""
