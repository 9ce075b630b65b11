#!/usr/bin/env python3
"""Markdown tables from quadsim_bench JSON (issue 7), for docs/performance.md and the README.

    tools/bench_table.py RUN.json [RUN2.json ...] [--write docs/performance.md]

Each RUN is one quadsim_bench document; with several (e.g. Debian's libsundials and the -O2 source
build) the CPU-time columns are shown side by side, labelled by the SUNDIALS library each run loaded.
With --write the tables replace the text between the markers <!-- bench:begin --> and
<!-- bench:end --> of that file (appended if the markers are missing). Standard library only.
"""
import argparse
import os
import sys

sys.dont_write_bytecode = True  # keep tools/ free of __pycache__
import _common  # noqa: E402

PROG = "bench_table"

BEGIN, END = "<!-- bench:begin -->", "<!-- bench:end -->"


def label(run):
    lib = run["machine"]["sundials_cvode_library"]
    if "sundials-install" not in lib:
        return "Debian libsundials"
    # tools/build_sundials.sh leaves a stamp with its compiler flags next to the library directory.
    stamp = os.path.join(os.path.dirname(os.path.dirname(lib)), ".quadsim-sundials-stamp")
    try:
        flags = open(stamp).read().split("cflags=", 1)[1].strip()
        return f"SUNDIALS source build ({flags})"
    except (OSError, IndexError):
        return "SUNDIALS source build"


def ms(us):
    return f"{us / 1000:.2f}"


def sci(x):
    return f"{x:.1e}"


def flight_table(runs, name, key):
    """One row per integrator setting of flight `name`, section `key` (settings or tuning)."""
    flights = [next(f for f in r["flights"] if f["name"] == name) for r in runs]
    first = flights[0]
    rows = first[key]
    if not rows:
        return ""
    head = ["setting"] + [f"CPU ms/flight, {label(r)}" for r in runs]
    head += ["flights/s (last)", "steps", "RHS evals", "max pos err [m]", "max att err [rad]", "× RK4"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for i, s in enumerate(rows):
        cells = [f"`{s['name']}`" + ("" if s["status"] == "ok" else f" ({s['status']})")]
        cells += [ms(f[key][i]["cpu_us_per_flight"]) for f in flights]
        last = flights[-1][key][i]
        cells += [f"{last['flights_per_s']:.0f}", str(s["steps_per_flight"]), str(s["rhs_evals_per_flight"]),
                  sci(s["max_position_error_m"]), sci(s["max_attitude_error_rad"]),
                  f"{last.get('cost_ratio_to_rk4_x1', float('nan')):.1f}"]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def integ_name(ic):
    if ic["type"] == "rk4":
        return f"rk4 ×{ic['substeps']}"
    n = f"cvode {ic['method']} {ic['rtol']:g}/{ic['atol']:g}"
    if ic.get("eta_max_early_step", 10) != 10:
        n += f", early-step growth {ic['eta_max_early_step']:g}"
    if ic.get("nonlinear_conv_coef", 0.1) != 0.1:
        n += f", convergence coefficient {ic['nonlinear_conv_coef']:g}"
    return n


def mc_table(runs):
    out = ["| SUNDIALS | integrator | flights | threads | flights/s | scaling | CPU ms/flight | projected wall for 10 000 [s] |",
           "|---|---|---|---|---|---|---|---|"]
    for r in runs:
        for b in r["montecarlo"]["batches"]:
            ic = b["integrator"]
            name = integ_name(ic)
            for t in b["runs"]:
                sc = t.get("scaling_vs_1_thread")
                out.append(f"| {label(r)} | {name} | {b['flights']} | {t['threads']} | {t['flights_per_s']:.1f} | "
                           f"{'' if sc is None else f'{sc:.2f}×'} | {ms(t['cpu_us_per_flight'])} | "
                           f"{t['projected_wall_s_for_10000_flights']:.0f} |")
    return "\n".join(out)


def alloc_table(run):
    a = run["allocations"]
    out = [f"Counted with replaced operator new/delete{' and interposed malloc/calloc/realloc' if a['malloc_interposed'] else ''}; "
           f"{a['method']}.", "",
           "| integrator | samples | operator new / sample | malloc / sample | malloc, whole flight |", "|---|---|---|---|---|"]
    for p in a["per_integrator"]:
        out.append(f"| `{p['integrator']}` | {p['samples_long_flight']} | {p['operator_new_per_sample']:g} | "
                   f"{p['malloc_per_sample']:g} | {p['malloc_calls_long_flight']} |")
    return "\n".join(out)


def defaults(run):
    """(label, setting name) of the general default and the default study's integrator."""
    d = run.get("defaults")
    if not d:  # documents from before the bench named its defaults
        return [("general default", "cvode_adams_rtol1e-08_atol1e-10")]
    return [("general default", d["general"]), ("default study", d["study"])]


def targets(runs):
    out = ["| SUNDIALS | default | flight | CPU ms/flight (target ≤ 5) | RK4 ×1 ms | ratio (target ≤ 11) | max pos err [m] (target ≤ 1e-6) |",
           "|---|---|---|---|---|---|---|"]
    for r in runs:
        for which, default in defaults(r):
            for f in r["flights"]:
                d = next((s for s in f["settings"] if s["name"] == default), None)
                k = next((s for s in f["settings"] if s["name"] == "rk4_x1"), None)
                if not d or not k:
                    continue
                out.append(f"| {label(r)} | {which} `{default}` | {f['name']} | {ms(d['cpu_us_per_flight'])} | "
                           f"{ms(k['cpu_us_per_flight'])} | {d['cpu_us_per_flight'] / k['cpu_us_per_flight']:.1f} | "
                           f"{sci(d['max_position_error_m'])} |")
    return "\n".join(out)


def accuracy_table(run):
    a = run.get("accuracy")
    if not a:
        return ""
    out = [f"{a['flights']} random-attitude flights ({a['initial_states'].split(' (')[0]}, seed {a['sampler_seed']}), "
           f"each against its own reference (CVODE {a['reference']['method']} rtol {a['reference']['rtol']:g} "
           f"atol {a['reference']['atol']:g}):", "",
           "| setting | worst max pos err [m] | mean max pos err [m] | worst max att err [rad] | flights over 1e-6 m | mean steps/flight |",
           "|---|---|---|---|---|---|"]
    for s in a["settings"]:
        out.append(f"| `{s['name']}` | {sci(s['max_position_error_m'])} | {sci(s['mean_max_position_error_m'])} | "
                   f"{sci(s['max_attitude_error_rad'])} | {s['flights_over_1e-6_m']} | {s['mean_steps_per_flight']:.0f} |")
    return "\n".join(out)


def mc_targets(runs):
    """Issue 7's Monte-Carlo targets from the 2-thread batches: projected wall time of 10 000 runs of the
    default study (CVODE: target <= 30 s; RK4: <= 5 s) and the 1 -> 2 thread scaling (>= 1.9)."""
    out = ["| SUNDIALS | integrator | 10 000 runs, projected wall on 2 threads [s] | target | scaling 1→2 threads (target ≥ 1.9) |",
           "|---|---|---|---|---|"]
    for r in runs:
        for b in r["montecarlo"]["batches"]:
            ic = b["integrator"]
            two = next((t for t in b["runs"] if t["threads"] == 2), None)
            if two is None:
                continue
            rk4 = ic["type"] == "rk4"
            name = integ_name(ic) + ("" if rk4 else " (the study's own)")
            sc = two.get("scaling_vs_1_thread")
            out.append(f"| {label(r)} | {name} | {two['projected_wall_s_for_10000_flights']:.1f} | ≤ {5 if rk4 else 30} | "
                       f"{'' if sc is None else f'{sc:.2f}×'} |")
    return "\n".join(out)


def render(runs, command):
    r0 = runs[0]
    parts = [f"Measured with `{command}` on a {r0['machine']['hardware_threads']}-thread machine "
             f"(load average {r0['machine']['loadavg_1min_at_start']:.1f} at the start: the machine is shared, "
             "so treat differences below ~10 % as noise). CPU time of the measuring thread, median of "
             f"{r0['options']['repeats']} flights; 10 s flights at 400 Hz (4000 samples); errors are the maximum over "
             "all samples against the reference flight."]
    for f in r0["flights"]:
        ref = f["reference"]
        ri = ref["integrator"]
        parts.append(f"\n#### Flight `{f['name']}` (initial tilt {f['initial_state']['tilt_deg']:.0f}°)\n")
        parts.append(f"Reference: CVODE {ri['method']} rtol {ri['rtol']:g} atol {ri['atol']:g}; it agrees with RK4 "
                     f"×64 to {sci(ref['cross_check_rk4_x64_max_position_error_m'])} m / "
                     f"{sci(ref['cross_check_rk4_x64_max_attitude_error_rad'])} rad.\n")
        parts.append(flight_table(runs, f["name"], "settings"))
        tune = flight_table(runs, f["name"], "tuning")
        if tune:
            parts.append("\nTuning around the default (h0 = CVodeSetInitStep, kept across CVodeReInit, `_h0_estimate` = CVODE's own "
                         "estimate at every restart; `_serial` = nvector_serial instead of the fixed-length ops; maxord = CVodeSetMaxOrd):\n")
            parts.append(tune)
    acc = accuracy_table(r0)
    if acc:
        parts.append("\n#### Accuracy of the defaults over many flights (no timing)\n")
        parts.append(acc)
    parts.append("\n#### Targets of issue 7 (both defaults: the general one, and the default Monte-Carlo study's, "
                 "which `quadsim montecarlo` and the main job run)\n")
    parts.append(targets(runs))
    parts.append("\n#### Monte-Carlo throughput (run_batch on the embedded default study, one Simulator per worker)\n")
    parts.append(mc_table(runs))
    parts.append("\n#### Monte-Carlo targets of issue 7\n")
    parts.append(mc_targets(runs))
    parts.append("\n#### Heap allocations per controller sample\n")
    parts.append(alloc_table(r0))
    return "\n".join(parts) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--write", help="Markdown file whose bench section is replaced")
    ap.add_argument("--command", default="tools/bench.sh", help="the command quoted above the tables")
    a = ap.parse_args()
    try:
        runs = [_common.load_json(p, "bench run") for p in a.runs]
    except _common.InputError as e:
        _common.fail(PROG, str(e))
    if a.write:
        _common.check_output_path(PROG, a.write, "--write")
    text = render(runs, a.command)
    if not a.write:
        sys.stdout.write(text)
        return
    doc = open(a.write).read() if os.path.exists(a.write) else "# Performance\n\n"
    block = f"{BEGIN}\n{text}{END}"
    if BEGIN in doc and END in doc:
        doc = doc[: doc.index(BEGIN)] + block + doc[doc.index(END) + len(END):]
    else:
        doc = doc.rstrip("\n") + "\n\n" + block + "\n"
    _common.write_text(a.write, doc, prefix=".bench_table-")


if __name__ == "__main__":
    main()
