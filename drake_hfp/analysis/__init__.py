"""After the run: metrics, their null reasons, events, the figures and the processes that draw them."""
