"""Thesis-style figures of a run (Goradia, ch. 5), written as PNG, SVG or PDF files.

:func:`make_figures` takes a log with the keys of
:data:`drake_hfp.run.simulate.LOG_KEYS` (N samples, 1 kHz) and writes one file per
figure (:data:`FORMATS`; PNG at ``dpi``); :func:`build_figures` returns the same figures as
:class:`matplotlib.figure.Figure` objects without saving them (for tests and
notebooks).

Figures (file name: content):

* ``pose.png``: desired (dashed) and actual (solid) x, y, z (m) and O, A, T
  (rad) of the tool in the task frame T (thesis Fig. 5.1, 5.15, 5.25, 5.34).
* ``pose_error.png``: y_des − y in mm and mrad, angles wrapped to (−π, π] (Fig. 5.3, 5.17);
  the coordinates the controller's selection does not control by position after the impact
  switch (:func:`not_position_controlled`) are drawn grey on a grey panel, labelled
  "force-controlled" or "alignment-controlled".
* ``force_task.png``: the force **the tool exerts on the environment**, −f_T,
  in T, with the desired force f_des along the controlled axis (dashed, from
  ``f_des_T``; hybrid controllers only) (Fig. 5.13, 5.21, 5.26, 5.35). The
  log's ``f_T``/``f_C`` are the force of the environment on the tool
  (docs/conventions.md); the thesis plots the opposite, so pressing down on a table
  shows −10 N along task z.
* ``force_tool.png``: the same in the tool frame C, −f_C, with the desired
  push f_des along the force axis (dashed; tool z unless ``force_axis`` is
  set) (Fig. 5.22, 5.27, 5.36); a vertical line marks the impact switch
  (first sample with mode ≥ 1) and shading the samples with mode == 2
  (contact lost).
* ``torques.png``: commanded joint torques, one panel per column of ``tau`` (any number of
  joints), the limits ±τ_max dashed (``torque_limits``); every stretch where a joint's torque was
  clipped at its limit is a red band (at least 0.5 % of the run wide) with a ▼ at the top, on
  that joint only.
* ``alignment.png`` (only when the ball touches a surface): x, y, z of tool z
  (solid) against the *inward* surface normal −n (dashed; ``surface_normal_T``
  is the outward one), and the angle between them in degrees (Fig. 5.29, 5.38);
  a last panel shows the angle over the settled window alone.
* ``contact.png`` (the same): push and normal force against f_des, the angles
  ∠(z, −n), ∠(d, −n), ∠(F, d) of tool z, the force axis d and the contact force F, the
  task-plane path error; a second column shows f_des − push, the angles and the path error over
  the settled window (t ≥ t_sw + ``settle_time``, to a contact lost for good: what metrics.json measures) at their own
  scale. Curves that coincide there are drawn once, with both names.
* ``profile.png`` (parabolic cylinder): the x–z path of the tool tip p_TC and of the contact
  point (on top) against the surface z = a x² + b x (a wide grey band), in T (Fig. 5.28).
* ``sphere_metric.png`` (hollow sphere): m = |p − c|² of the contact point
  (the tool tip where there is no contact point) against r² (dashed)
  (Fig. 5.37; the thesis sphere has c = 0, r² = 0.25 m²).

Limits and legends: y limits follow the data (no padding for a legend). In the whole-run
panels of forces, angles and pose errors they come from the samples outside the first second
after the impact switch when the impact's peak would flatten them (:func:`steady_ylim`); the
cut peak is a ▲ or ▼ at the panel's edge, its value in the legend. A signal too dense for a
line is its min–max band over :data:`BINS` bins with its mean. Each panel has its own legend
where it covers the fewest points (a panel with the same entries as an earlier one has none);
no axis uses offset notation.

Sizes and styles: without ``size`` each figure has its own screen size (10 pt text, a title).
With ``size`` (inches) every figure has that size in the paper style (:data:`PAPER_RC`: 8 pt
text, thin lines, no title, constrained layout, one legend above the panels, two columns of
panels under 6 in wide, no settled-window panels under :data:`NARROW_IN`). PDF and PS files embed TrueType (Type 42) fonts, never Type 3
(:data:`COMMON_RC`).

Only the object-oriented matplotlib API is used (``Figure`` with an Agg
canvas, never pyplot), so the module changes no global matplotlib state and
runs headless. Lines are decimated to at most :data:`MAX_POINTS` points.

Drawing a figure is mostly matplotlib's ticks and text (≈ 0.2 s each, the
lines little), and importing matplotlib takes ≈ 0.8 s (done at the first
figure, not at this module's import). The processes that draw a run's
figures beside its other work are :mod:`drake_hfp.analysis.figure_processes`'s.
"""
