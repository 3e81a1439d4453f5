"""Signal filters for trajectories: zero-lag Butterworth, gap filling, Kalman + RTS smoothing."""
