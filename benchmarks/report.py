"""The report: targets, the Markdown tables, the sweep figure and the README's results section."""

import pathlib

import numpy as np

from benchmarks.measure import bench_scenario, fmt
from benchmarks.scenarios import CONTACT_SCENARIOS
from benchmarks.step_cost import python_systems_us, steps_markdown

BENCH_DIR = pathlib.Path(__file__).resolve().parent
DEFAULT_OUT = BENCH_DIR / "results"
README = BENCH_DIR / "README.md"
README_START, README_END = "<!-- results:start -->", "<!-- results:end -->"

# The performance targets.
TARGET_TOOL_HYBRID_VS_IDC = 1.5  # (e) wall time <= 1.5 x (b)
TARGET_JOINT_CT_VS_IDC = 1.2  # (c) wall time <= 1.2 x (b)
TARGET_JOINT_CT_UPDATE_US = 15.0  # JointComputedTorque's update, median, free motion
TARGET_TOOL_HYBRID_CONTACT_UPDATE_US = 40.0  # ToolHybrid's update, median, in contact (table, parabola)
TARGET_COMMAND_OVER_FLOOR = 0.7  # whole command's real-time factor >= 0.7 x its C++ replay floor's
TARGET_PYTHON_SYSTEMS_US = 60.0  # all the Python systems of a step together (table press, parabola)
TARGET_CIRCLE_COMMAND_VS_IDC = 4.0  # drake-hfp run circle_tool_ct process <= 4 x a C++ IDC process
TARGET_OUTPUT_SHARE = 0.15  # figures and log <= 15 % of a full-length table run
TARGET_CONTACT_RTF = 2.0  # the sweep figure's reference line: 2x real time


def plot_sweep(sweep: dict, path: pathlib.Path) -> pathlib.Path | None:
    """Wall time (and the accuracy metrics) against the resolution, one panel per sweep."""
    if not sweep:
        return None
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.5 * len(sweep), 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(sweep), squeeze=False)[0]
    for ax, (title, data) in zip(axes, sweep.items()):
        rows = [r for r in data["points"] if "error" not in r]
        if not rows:
            continue
        x = np.array([r["value"] for r in rows]) * 1e3
        wall = np.array([r["wall_sim"]["median"] for r in rows])
        ax.plot(x, wall, "o-", color="C0", label="wall time (simulation)")
        ax.axhline(data["duration_s"], color="C0", ls=":", lw=1, label="real time")
        ax.axhline(data["duration_s"] / TARGET_CONTACT_RTF, color="C0", ls="--", lw=1, label="2x real time")
        for r, xi, wi in zip(rows, x, wall):
            if r["default"]:
                ax.annotate("default", (xi, wi), textcoords="offset points", xytext=(4, 6), fontsize=8)
        ax.set_xscale("log")
        ax.set_xticks(x, [f"{v:g}" for v in x])
        ax.minorticks_off()
        ax.invert_xaxis()  # finer to the right
        ax.set_xlabel(f"{rows[0]['key']} (mm), finer to the right")
        ax.set_ylabel(f"wall time for {data['duration_s']:g} s simulated (s)", color="C0")
        ax.set_title(f"{data['scenario']}: {title.split('_', 1)[1].replace('_', ' ')}")
        twin = ax.twinx()
        for key, style, color in (("force_error_rms_N", "s--", "C1"), ("misalignment_rms_deg", "^--", "C2")):
            values = [r["metrics"].get(key) for r in rows]
            values = [np.nan if v is None else v for v in values]
            twin.plot(x, values, style, color=color, label=key.replace("_", " "))
        twin.set_ylabel("force error RMS (N) / misalignment RMS (deg)")
        ax.set_ylim(bottom=0.0)
        twin.set_ylim(bottom=0.0)
        handles = ax.get_legend_handles_labels()
        handles2 = twin.get_legend_handles_labels()
        ax.legend(handles[0] + handles2[0], handles[1] + handles2[1], fontsize=7, loc="lower right")
    fig.savefig(path, dpi=110)
    return path


def _target(name: str, measured, limit: float, kind: str, note: str = "") -> dict:
    if measured is None:
        return {
            "name": name,
            "target": f"{kind} {limit:g}",
            "measured": None,
            "met": None,
            "verdict": "not measured",
            "note": note,
        }
    met = measured <= limit if kind == "<=" else measured >= limit
    verdict = "met" if met else f"not met (measured {measured:.2f})"
    return {
        "name": name,
        "target": f"{kind} {limit:g}",
        "measured": measured,
        "met": met,
        "verdict": verdict,
        "note": note,
    }


def evaluate_targets(results: dict) -> list[dict]:
    quick = results["settings"]["quick"]
    note = "quick run (shortened, 1 repetition): indicative only" if quick else ""
    free = results.get("free_motion", {}).get("contenders", {})
    contact = results.get("contact", {})
    targets = [
        _target(
            "(e) ToolHybrid free motion / (b) IDC, wall time",
            free.get("e", {}).get("ratio_to_b_median"),
            TARGET_TOOL_HYBRID_VS_IDC,
            "<=",
            note,
        ),
        _target(
            "(c) JointComputedTorque / (b) IDC, wall time",
            free.get("c", {}).get("ratio_to_b_median"),
            TARGET_JOINT_CT_VS_IDC,
            "<=",
            note,
        ),
        _target(
            "JointComputedTorque update, median µs (free motion)",
            free.get("c", {}).get("controller_update", {}).get("median_us"),
            TARGET_JOINT_CT_UPDATE_US,
            "<=",
            note,
        ),
    ]
    for name in CONTACT_SCENARIOS:
        entry = contact.get(name, {})
        if not entry:
            continue
        full = bench_scenario(name, []).duration
        scen_note = note
        if entry.get("duration_s") is not None and entry["duration_s"] < full:
            scen_note = f"shortened to {entry['duration_s']:g} s of {full:g} s: indicative only"
        if name in ("table_tool_hybrid", "parabola"):
            targets.append(
                _target(
                    f"{name}: ToolHybrid update in the run, median µs",
                    entry.get("controller_update", {}).get("median_us"),
                    TARGET_TOOL_HYBRID_CONTACT_UPDATE_US,
                    "<=",
                    scen_note,
                )
            )
        targets.append(
            _target(
                f"{name} full length: whole command's real-time factor / its floor's",
                entry.get("command_over_floor", {}).get("median"),
                TARGET_COMMAND_OVER_FLOOR,
                ">=",
                scen_note,
            )
        )
    steps = results.get("steps", {})
    for name, systems in steps.get("systems", {}).items():
        window = "–".join(f"{w:g}" for w in systems["window_s"])
        targets.append(
            _target(
                f"{name} ({window} s): all the Python systems together, µs a step",
                python_systems_us(systems),
                TARGET_PYTHON_SYSTEMS_US,
                "<=",
                note,
            )
        )
    if "circle" in steps:
        targets.append(
            _target(
                "drake-hfp run circle_tool_ct / a C++ IDC process, whole process",
                steps["circle"]["ratio"],
                TARGET_CIRCLE_COMMAND_VS_IDC,
                "<=",
                note,
            )
        )
    if "parts" in steps:
        parts_note = note or ("" if not results["settings"]["quick"] else "2 s run: indicative only")
        targets.append(
            _target(
                "table_tool_hybrid: figures and log, share of the whole command",
                steps["parts"]["output_share"],
                TARGET_OUTPUT_SHARE,
                "<=",
                parts_note,
            )
        )
    return targets


def _acceptance_text(acc: dict) -> str:
    if acc["within"] is None:
        return "n/a (no " + ", ".join(acc["missing"]) + ": run too short for the metric windows?)"
    return "within" if acc["within"] else "OUTSIDE: " + "; ".join(acc["failed"])


def _scaled(x, factor):
    return None if x is None else x * factor


def _cost(cu: dict) -> str:
    """'mean (median)' µs per update, or –."""
    if not cu or not cu.get("count"):
        return "–"
    return f"{fmt(cu.get('mean_us'), '.1f')} ({fmt(cu.get('median_us'), '.1f')})"


def _floor_text(floor: dict) -> str:
    if not floor:
        return "–"
    if floor.get("error"):
        return "error: " + floor["error"]
    return f"{fmt(floor.get('rtf_median'))} ({floor['in_contact_fraction']:.0%}; run {floor['run_in_contact_fraction']:.0%})"


def make_markdown(results: dict) -> str:
    machine = results["machine"]
    lines = [
        f"Measured {machine['date']} on {machine['cpu_model'] or machine['processor'] or 'unknown CPU'}, "
        f"{machine['cpu_count']} cores ({machine['platform']}), Python {machine['python']}, drake "
        f"{machine['drake']}, drake_hfp {machine['drake_hfp']} (sources {machine['drake_hfp_source_sha256']})"
        + (
            f", changed to {machine['drake_hfp_source_sha256_at_end']} during the run"
            if machine.get("drake_hfp_source_sha256_at_end", machine["drake_hfp_source_sha256"])
            != machine["drake_hfp_source_sha256"]
            else ""
        )
        + (" — **quick run**" if results["settings"]["quick"] else "")
        + ".",
        "",
    ]
    targets = results.get("targets", [])
    if targets:
        lines += ["**Targets**", "", "| target | limit | measured | verdict |", "|---|---|---|---|"]
        for t in targets:
            lines.append(
                f"| {t['name']} | {t['target']} | {fmt(t['measured'])} | {t['verdict']}"
                f"{' (' + t['note'] + ')' if t['note'] else ''} |"
            )
        lines.append("")
    free = results.get("free_motion")
    if free:
        lines += [
            f"**Free motion** (§5.2 circle, {free['duration_s']:g} s simulated, 1 ms SAP, "
            f"{free['reps']} run(s) each, alternated; load {free['load_before']} → {free['load_after']})",
            "",
            "| contender | wall median (min–max) s | real-time factor | ratio to (b) | step µs | "
            "over (a) µs/step | controller µs/update mean (median) | final pos. error mm | cpu/wall |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for key, c in free["contenders"].items():
            if c.get("error") and not c["wall_s"]:
                lines.append(f"| ({key}) {c['name']} | error: {c['error']} | | | | | | | |")
                continue
            w = c["wall"]
            cu = c.get("controller_update", {})
            cost = (
                f"{fmt(cu.get('mean_us'), '.1f')} ({fmt(cu.get('median_us'), '.1f')})"
                if cu.get("count")
                else ("C++ (inside step)" if key == "b" else ("–" if key == "a" else cu.get("note", "–")))
            )
            lines.append(
                f"| ({key}) {c['name']} | {fmt(w['median'], '.3f')} ({fmt(w['min'], '.3f')}–"
                f"{fmt(w['max'], '.3f')}) | {fmt(c['rtf_median'], '.1f')} | {fmt(c.get('ratio_to_b_median'))} | "
                f"{fmt(c['step_us_median'], '.1f')} | {fmt(c.get('over_floor_us_per_step'), '.1f')} | {cost} | "
                f"{fmt(_scaled(c['final_position_error_m'], 1e3), '.3f')} | "
                f"{fmt(c.get('cpu_over_wall_median'))} |"
            )
        cs = free["contenders"]
        step_a, step_b = cs.get("a", {}).get("step_us_median"), cs.get("b", {}).get("step_us_median")
        if step_a is not None and step_b is not None:
            budget = []
            for key, limit in (("c", TARGET_JOINT_CT_VS_IDC), ("e", TARGET_TOOL_HYBRID_VS_IDC)):
                now = cs.get(key, {}).get("over_floor_us_per_step")
                budget.append(f"({key}) ≤ {limit * step_b - step_a:.0f} µs/step over (a) (now {fmt(now, '.0f')})")
            lines += ["", "Budget for the targets at these (a) and (b) times: " + ", ".join(budget) + "."]
        lines += [
            "",
            f"Timer overhead per update ≈ {free['timer_overhead_us']:.2f} µs (not subtracted). "
            "(b) has "
            + str(free["contenders"].get("b", {}).get("num_continuous_states"))
            + " continuous states (the PID integral), so its simulator also integrates between the 1 ms steps. "
            "Final pos. error: tool vs path at the end ((a) does not track). cpu/wall below ≈ 0.95: the "
            "process waited for a CPU (machine busy; numbers suspect).",
            "",
        ]
    lines += _kernel_lines(results.get("kernel"))
    contact = results.get("contact")
    if contact:
        lines += [
            "**Contact scenarios** (the whole `drake-hfp run NAME --no-meshcat` command in a fresh process, "
            "figures and log included, each paired with its floor: the plant replaying the run's torque, "
            "no Python)",
            "",
            "| scenario | simulated s | pairs | whole command s, median (min–max) | its real-time factor | "
            "simulation s | floor: real-time factor (in contact) | command / floor, median (min–max) | "
            "probe µs/step | controller µs/update mean (median) | force err RMS / max N | "
            "misalign. RMS / max ° | losses | accuracy (provisional limits) |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for name, e in contact.items():
            if not e.get("runs"):
                lines.append(f"| {name} | | 0 | error: {e.get('error')} | | | | | | | | | | |")
                continue
            m, cu = e["metrics"], e.get("controller_update", {})
            acc, ratio = e["acceptance"], e.get("command_over_floor", {})
            lines.append(
                f"| {name} | {e['duration_s']:g} | {e['reps']} | {fmt(e['wall_total']['median'])} "
                f"({fmt(e['wall_total']['min'])}–{fmt(e['wall_total']['max'])}) | {fmt(e.get('rtf_command_median'))} | "
                f"{fmt(e['wall_sim']['median'])} | {_floor_text(e.get('floor', {}))} | "
                f"{fmt(ratio.get('median'), '.3f')} ({fmt(ratio.get('min'), '.3f')}–{fmt(ratio.get('max'), '.3f')}) | "
                f"{fmt(e.get('probe_us_per_step'), '.1f')} | {_cost(cu)} | "
                f"{fmt(m.get('force_error_rms_N'), '.3f')} / {fmt(m.get('force_error_max_N'), '.3f')} | "
                f"{fmt(m.get('misalignment_rms_deg'), '.2f')} / {fmt(m.get('misalignment_max_deg'), '.2f')} | "
                f"{m.get('contact_losses')} | {_acceptance_text(acc)} |"
            )
        lines.append("")
    if results.get("steps"):
        lines += [
            "**Steps** (`step_cost.py`: the systems per step in CPU time, the circle command against a C++ "
            "process, the parts of a run)",
            "",
            steps_markdown(results["steps"]),
        ]
    output = results.get("output")
    if output:
        a, b = output["without_meshcat"], output["with_meshcat"]
        lines += [
            f"**Output size and recording cost** ({output['scenario']}, {output['duration_s']:g} s, "
            f"{output['reps']} alternated pair(s), medians)",
            "",
            "| | sim wall s | total wall s | log.npz | meshcat.html |",
            "|---|---|---|---|---|",
            f"| without Meshcat | {fmt(a['wall_sim_s'])} | {fmt(a['wall_total_s'])} | "
            f"{(a.get('log_npz_bytes') or 0) / 1e3:.0f} kB | – |",
            f"| with Meshcat recording | {fmt(b['wall_sim_s'])} | {fmt(b['wall_total_s'])} | "
            f"{(b.get('log_npz_bytes') or 0) / 1e3:.0f} kB | "
            f"{(b.get('meshcat_html_bytes') or 0) / 1e3:.0f} kB |",
            "",
            f"log.npz: {output['log_npz_bytes_per_s'] / 1e3:.0f} kB per simulated second"
            + "".join(
                f"; {n}: {e['log_npz_bytes_per_s'] / 1e3:.0f} kB/s"
                for n, e in (contact or {}).items()
                if e.get("log_npz_bytes_per_s")
            )
            + f". Meshcat recording: {output['meshcat_extra_sim_s']:+.2f} s simulation, "
            f"{output['meshcat_extra_total_s']:+.2f} s total (median of the pairs; below ≈ 10 % it is noise), "
            f"{output['meshcat_html_bytes_per_s'] / 1e3:.0f} kB of meshcat.html per simulated second.",
            "",
        ]
    sweep = results.get("sweep")
    if sweep:
        for title, data in sweep.items():
            lines += [
                f"**Sweep: {data['scenario']}, {title.split('_', 1)[1].replace('_', ' ')}** "
                f"({data['duration_s']:g} s simulated with {', '.join(data['overrides'])}; {data['reps']} "
                f"run(s); default {data['default']:g})",
                "",
                "| setting | sim wall median s | real-time factor | probe µs/step | force err RMS / max N | "
                "misalign. RMS / max ° | losses | accuracy |",
                "|---|---|---|---|---|---|---|---|",
            ]
            for r in data["points"]:
                label = f"{r['key']} = {r['value']:g} ({r['label']}){' **default**' if r.get('default') else ''}"
                if "error" in r:
                    lines.append(f"| {label} | error: {r['error']} | | | | | | |")
                    continue
                m = r["metrics"]
                lines.append(
                    f"| {label} | {fmt(r['wall_sim']['median'])} | {fmt(r['rtf_median'])} | "
                    f"{fmt(r.get('probe_us_per_step'), '.1f')} | "
                    f"{fmt(m.get('force_error_rms_N'), '.3f')} / {fmt(m.get('force_error_max_N'), '.3f')} | "
                    f"{fmt(m.get('misalignment_rms_deg'), '.2f')} / "
                    f"{fmt(m.get('misalignment_max_deg'), '.2f')} | "
                    f"{m.get('contact_losses')} | "
                    f"{_acceptance_text(r['acceptance'])} |"
                )
            best = data.get("fastest_within_limits")
            lines += [
                "",
                "Fastest setting within the limits: "
                + (f"{best['key']} = {best['value']:g} ({best['rtf_median']:.2f}x real time)." if best else "none."),
                "",
            ]
        if results.get("sweep_plot"):
            lines += [f"![sweep]({pathlib.Path(results['sweep_plot']).name})", ""]
    if contact or sweep or output:
        lines += [
            "probe µs/step: the floor (a) timed for 1 s right before each scenario run — the machine's speed "
            "at that moment; compare rows only where it is similar.",
            "",
        ]
    lines.append(f"Benchmark wall time: {results['elapsed_s']:.0f} s.")
    return "\n".join(lines) + "\n"


def _kernel_lines(kernel: dict | None) -> list[str]:
    """The controller model's per-update cost (compiled kernel vs Drake's queries) and its compile times."""
    if not kernel:
        return []
    update = kernel["update"]
    lines = [
        f"**Controller model per update** (set_state, tool_kinematics, torque; {update['updates_per_rep']} "
        f"random states, {update['reps']} alternated repetition(s); load {kernel['load_before']} → "
        f"{kernel['load_after']})",
        "",
        "| path | µs/update median (min–max) | CPU µs/update | ratio to Drake's queries |",
        "|---|---|---|---|",
    ]
    names = {
        "kernel": "ControllerModel on the compiled kernel",
        "drake": "Drake's queries (the previous path)",
        "kernel_calls_only": "the two kernel calls alone (no Python wrapper)",
    }
    for key, p in update["paths"].items():
        w = p["wall_us"]
        lines.append(
            f"| {names.get(key, key)} | {fmt(w['median'], '.2f')} ({fmt(w['min'], '.2f')}–"
            f"{fmt(w['max'], '.2f')}) | {fmt(p['cpu_us']['median'], '.2f')} | "
            f"{fmt(p['ratio_to_drake']['median'], '.3f')} |"
        )
    runs = {r["run"]: r for r in kernel["compile"]["runs"]}
    first, second = runs.get("first"), runs.get("second")
    if first and second:
        lines += [
            "",
            f"Compile: a fresh process with an empty numba cache spends "
            f"{first['construct_s'] + first['first_calls_s']:.2f} s building ControllerModel and making its "
            f"first calls (whole process {first['process_s']:.2f} s wall, {first['process_cpu_s']:.2f} s CPU); "
            f"the next fresh process, with the cache, {second['construct_s'] + second['first_calls_s']:.2f} s "
            f"(whole process {second['process_s']:.2f} s wall, {second['process_cpu_s']:.2f} s CPU).",
        ]
    return lines + [""]


def update_readme(markdown: str, readme: pathlib.Path = README) -> bool:
    text = readme.read_text() if readme.is_file() else ""
    if README_START not in text or README_END not in text:
        return False
    head, rest = text.split(README_START, 1)
    _, tail = rest.split(README_END, 1)
    readme.write_text(f"{head}{README_START}\n{markdown.replace('](sweep', '](results/sweep')}{README_END}{tail}")
    return True
