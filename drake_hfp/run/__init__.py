"""A run: simulate(), the simulator loop and its monitor, the log, the run folder, its outputs."""
