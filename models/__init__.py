"""The model files of drake_hfp, shipped as the subpackage ``drake_hfp.models``.

``puma560/`` holds the PUMA 560 (SDFormat, with the README that gives every number's
source), ``surfaces/`` the example surface meshes. Drake and the scenarios name them
``package://drake_hfp/models/...`` (see :mod:`drake_hfp.common.resources`). No code here.
"""
