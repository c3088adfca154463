#!/usr/bin/env python3
"""What a controller LeafSystem's update and its port reads cost in a run in contact.

Two measurements in one window of a scenario's run (default ``table_tool_hybrid``, 1.5–3.5 s: pressing
10 N after the impact; ``parabola`` 10–12 s: the slide), CPU time of the thread (``time.thread_time``:
a shared machine's waits are not counted). Nothing here asserts a time.

``update`` — the controller's ``_update`` (its port reads, the compiled step, the state writes), timed
on the instance: the median and mean over the window's updates, per repetition (a fresh diagram each).

``reads`` — the port reads alone, ``_read_inputs`` replaced by each way pydrake offers to read a
vector input port, alternated in chunks of the window (all give the same input vector): ``Eval`` per
port (the controllers' way, with the bound method kept), ``EvalBasicVector(...).get_value()``,
``EvalVectorInput(...).get_value()``, one ``np.concatenate`` of the ``Eval`` results, and ``Eval``
read a second time right after a first (the read alone, the upstream values already computed).

    python -m benchmarks.port_cost update [--scenario NAME] [--window START STOP] [--reps 3]
    python -m benchmarks.port_cost reads [--scenario NAME] [--window START STOP] [--chunks 4]

To compare with another version of the code, run ``update`` from outside the checkout with
``PYTHONPATH`` pointing at the other checkout (an earlier controller Diagram's core is timed).
"""

import argparse
import statistics
import time

import numpy as np

CLOCK = time.thread_time


def _simulator(name: str, stop: float):
    from pydrake.systems.analysis import Simulator

    from drake_hfp.scenario.loading import load_scenario
    from drake_hfp.station import build_diagram

    scenario = load_scenario(name, ["outputs.figures=false", "outputs.progress=false", f"duration={stop}"])
    built = build_diagram(scenario)
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    built.plant.SetPositions(built.plant.GetMyContextFromRoot(context), built.robot.instance, built.q0)
    return built, simulator


def update_cost(name: str, start: float, stop: float) -> dict:
    """µs of the controller's ``_update`` over the window [start, stop) of one run."""
    built, simulator = _simulator(name, stop)
    controller = getattr(built.controller, "core", built.controller)  # an earlier version: the Diagram's core
    original, samples = controller._update, []

    def timed(context, discrete_state, dt):
        begin = CLOCK()
        original(context, discrete_state, dt)
        samples.append((context.get_time(), CLOCK() - begin))

    controller._update = timed
    simulator.Initialize()
    simulator.AdvanceTo(stop)
    us = np.array([d for t, d in samples if start <= t < stop]) * 1e6
    return {
        "updates": int(us.size),
        "median_us": float(np.median(us)),
        "mean_us": float(us.mean()),
        "p90_us": float(np.percentile(us, 90)),
    }


def _read_variants(controller):
    """name → a replacement of ``controller._read_inputs`` (the same input vector, read another way)."""
    from drake_hfp.control import vectors

    u, reads = controller._u, controller._reads
    ports = [controller.get_input_port(i) for i in range(len(reads))]
    slices = [part for _, part in reads]
    n = slices[-1].stop

    def finish(context):
        u[vectors.U.T] = context.get_time()
        return u

    def bound_eval(context):
        for evaluate, part in reads:
            u[part] = evaluate(context)
        return finish(context)

    def basic_vector(context):
        for port, part in zip(ports, slices):
            u[part] = port.EvalBasicVector(context).get_value()
        return finish(context)

    def vector_input(context):
        for i, part in enumerate(slices):
            u[part] = controller.EvalVectorInput(context, i).get_value()
        return finish(context)

    def concatenate(context):
        np.concatenate([evaluate(context) for evaluate, _ in reads], out=u[:n])
        return finish(context)

    return {
        "Eval": bound_eval,
        "EvalBasicVector.get_value": basic_vector,
        "EvalVectorInput.get_value": vector_input,
        "concatenate": concatenate,
    }


def read_costs(name: str, start: float, stop: float, chunks: int) -> dict:
    """Median µs of each way of reading the ports, alternated over the window in ``chunks`` rounds."""
    built, simulator = _simulator(name, stop)
    controller = built.controller
    variants = _read_variants(controller)
    samples = {key: [] for key in [*variants, "Eval, second read"]}

    def timed(key, read):
        def run(context):
            begin = CLOCK()
            out = read(context)
            samples[key].append(CLOCK() - begin)
            return out

        return run

    def second_read(context):
        variants["Eval"](context)  # brings the upstream values up to date
        begin = CLOCK()
        out = variants["Eval"](context)
        samples["Eval, second read"].append(CLOCK() - begin)
        return out

    simulator.Initialize()
    simulator.AdvanceTo(start)
    t, step = start, (stop - start) / (chunks * (len(variants) + 1))
    for _ in range(chunks):
        for key, read in [*variants.items(), ("Eval, second read", second_read)]:
            controller._read_inputs = timed(key, read) if key != "Eval, second read" else read
            t += step
            simulator.AdvanceTo(t)
    del controller._read_inputs
    return {
        "ports": controller.num_input_ports(),
        "median_us": {key: float(np.median(v) * 1e6) for key, v in samples.items() if v},
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("what", choices=["update", "reads"])
    parser.add_argument("--scenario", default="table_tool_hybrid")
    parser.add_argument("--window", type=float, nargs=2, default=[1.5, 3.5], metavar=("START", "STOP"))
    parser.add_argument("--reps", type=int, default=3, help="update: fresh runs")
    parser.add_argument("--chunks", type=int, default=4, help="reads: rounds of the alternation")
    args = parser.parse_args(argv)
    if args.what == "update":
        runs = [update_cost(args.scenario, *args.window) for _ in range(args.reps)]
        for run in runs:
            print(
                f"{args.scenario}: {run['updates']} updates, median {run['median_us']:.1f} µs, "
                f"mean {run['mean_us']:.1f}, p90 {run['p90_us']:.1f}"
            )
        print(f"median of the runs' medians: {statistics.median(r['median_us'] for r in runs):.1f} µs")
    else:
        result = read_costs(args.scenario, *args.window, args.chunks)
        print(f"{args.scenario}, {result['ports']} input ports, median µs a read of them all:")
        for key, us in result["median_us"].items():
            print(f"  {key:28s} {us:6.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
