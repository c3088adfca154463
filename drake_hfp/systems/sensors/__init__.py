"""The sensing systems: the six-axis force/torque sensor and the ground-truth contact."""
