"""Sweeps and studies: many runs of one scenario, one summary table.

A sweep file is one YAML mapping of the typed fields of :class:`SweepSpec`,
loaded with Drake's ``yaml_load_typed`` after the same strict schema check as a
scenario (an unknown key or a wrong type is one :class:`SweepError` naming the
file and the field)::

    description: "force error vs the ball's stiffness"
    scenario: parabola                 # a scenario name, or a path relative to this file
    overrides: [duration=13.0]         # applied to every point
    seed: 0                            # the sweep seed (each point's seed derives from it)
    grid:                              # the Cartesian product of these lists
      ball.hydroelastic_modulus: [1e5, 1e6, 1e7]
      controller.force.kpf: [0.1, 0.2]
    monte_carlo:                       # and/or random draws
      points: 50
      vary:
        controller_model.tool_mass_scale: {uniform: [0.8, 1.2]}
        controller_model.link_mass_scale: {uniform_each: [0.8, 1.2]}
    metrics: [force_error_rms_N, misalignment_max_deg, window_0.force_error_rms_N]
    figures:
      - {x: ball.hydroelastic_modulus, y: force_error_rms_N, group_by: controller.force.kpf, logx: true}

Points, in order: the grid's Cartesian product with the keys in file order and
the *last* key varying fastest (as :func:`itertools.product`); with Monte Carlo
as well, every grid point is repeated for the ``points`` draws (draw j varies
fastest). Point i is named ``point_{i:04d}``. Grid values are numbers, booleans
or strings; a string is YAML text given verbatim to the override, so a list
value is written as a string: ``sensor.noise_std: ["[0.1, 0.1, 0.2, 0, 0, 0]"]``.
Numbers are written as Python's float() reads them (``1e5``, ``2.5e-3``) for a
float field.
A grid key ``a+b`` links keys: each value is given to both (e.g.
``ball.friction+surfaces[0].material.friction: [0.1, 0.3]``, so that Drake's
combined friction 2 μ₁μ₂ / (μ₁ + μ₂) is the value itself).

Monte Carlo draw j of every key comes from ``numpy.random.default_rng([seed,
j])`` (keys in file order): ``uniform: [lo, hi]``, ``normal: [mean, std]``, and
``uniform_each`` / ``normal_each`` drawing every entry of a list-valued key
independently (the list's length is that of the scenario's value).

Each point's scenario gets ``seed`` and ``sensor.seed`` set to
``SeedSequence([sweep seed, i]).generate_state(1)[0]`` (before the sweep's
overrides, so ``overrides`` or the grid can fix them), ``outputs.progress`` and
``outputs.meshcat`` off and ``outputs.figures`` as ``point_figures``. Every
point's scenario is loaded and checked before anything runs. Results therefore
depend on the spec only, not on the executor or the order points finish in.

The output folder holds ``points/point_XXXX/`` (normal run folders),
``summary.csv`` (one row per point: ``point``, ``seed``, the varied values,
``status``, the chosen metrics, ``reason``; floats written with ``repr``, so
equal runs give byte-identical files), ``timing.csv`` (wall times: machine
dependent, kept out of the summary), ``sweep.json`` (spec, points, versions,
executor) and one PNG per entry of ``figures``. It is written into a temporary
folder beside the target and renamed into place when complete.

A point's status is ``completed``, ``aborted`` (a safety limit stopped it: a
result) or ``error`` (an exception; its message is the row's ``reason`` and
``error.txt`` in its folder has the traceback); no point stops the sweep.

Executors: a local process pool (``spawn``: Drake is not fork-safe, each worker
imports drake_hfp itself), or Dask (``scheduler``: an address given to
``distributed.Client``, or ``"local"`` for a ``LocalCluster``). The point
function :func:`run_point` takes plain data only, so it pickles to Dask
workers; a remote cluster's workers must see ``out_dir`` (shared file system).

The package's modules: the file's typed fields
(:mod:`~drake_hfp.studies.spec`), loading and checking it
(:mod:`~drake_hfp.studies.loading`), the points (:mod:`~drake_hfp.studies.points`),
the executors (:mod:`~drake_hfp.studies.executors`), summary.csv, timing.csv and
sweep.json (:mod:`~drake_hfp.studies.tables`), the summary figures
(:mod:`~drake_hfp.studies.figures`) and the console (:mod:`~drake_hfp.studies.console`);
and :func:`~drake_hfp.studies.sweep.run_sweep` (:mod:`~drake_hfp.studies.sweep`), which runs them.
"""
