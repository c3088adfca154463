"""Shared ground: the error classes, range checks, the typed-YAML checker, where models/ and diagrams/ are,
numba's compile cache, Meshcat framing. Nothing here imports another drake_hfp package.
"""
