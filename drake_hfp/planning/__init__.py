"""Planning before the build: the run plan (start by IK, the path's reach, predicted contact poses), the
placement search, ``drake-hfp place``.
"""
