"""The named scenarios of drake_hfp, shipped as the subpackage ``drake_hfp.diagrams``.

``NAME.yaml`` is the scenario ``drake-hfp run NAME`` loads, ``studies/NAME.yaml`` the
sweep ``drake-hfp sweep NAME`` runs, and ``custom_diagram.py`` a diagram built by hand.
:mod:`drake_hfp.common.resources` finds them. No code here.
"""
