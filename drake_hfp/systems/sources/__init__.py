"""The desired-value sources: the task-space trajectory and the force profile."""
