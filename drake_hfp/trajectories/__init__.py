"""The task-space path: its segments, their compiled pieces, the TaskTrajectory they make, its exact form."""
