"""The five controllers, one LeafSystem each, on one held-torque base."""
