"""The control laws' maths (no Drake systems): the compiled control step, its vectors' layouts, the hybrid state.

The LeafSystems of :mod:`drake_hfp.systems` fill the step's vectors and call it once per update.
"""
