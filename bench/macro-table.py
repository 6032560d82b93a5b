#!/usr/bin/env python3
"""The macro-step coupling against the exact coupling (numbers for BENCHMARKS.md).

Runs the 60 s harmonic scenario with the release binaries, RK4 at one sub-step h for
every run: the exact coupling, then macro steps of H = 5, 10, 20, 50, 100 ms, each
distributed (3 spawned nodes, as the main job) and in process, and prints a Markdown
table of the largest CM position error of any unit, the largest hitch-force error and
the largest |energy balance| over the run against the exact run, with the real-time
factor of both modes. Then the wall time per step as units are added (3, 5, 8 units),
exact and macro. Every distributed CSV is checked equal to its in-process CSV.

    bench/macro-table.py [--bin target/release] [--step 0.005] [--units-only | --table-only]

Standard library only. The rows compared are every 0.1 s (a whole number of every H).
"""

import argparse
import csv
import math
import pathlib
import re
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
UNITS = ("tractor", "hopper", "seeder")


def scenario(text, duration, step, coupling=None, extra_units=0):
    """The harmonic scenario with its [run] table set (and seeders added behind)."""
    text = re.sub(r"(?m)^duration = .*$", f"duration = {duration}", text)
    text = re.sub(r"(?m)^step = .*$", f"step = {step}", text)
    text = re.sub(r"(?m)^output_interval = .*$", "output_interval = 0.1", text)
    text = re.sub(r"(?m)^steady_from = .*$", f"steady_from = {duration / 2}", text)
    if coupling:
        text = text.replace("[run]\n", f'[run]\ncoupling = "macro"\nmacro_step = {coupling}\n', 1)
    if extra_units:
        # The seeder gets a rear hitch, and more seeders follow (the last without one).
        text = text.replace(
            "tool_height = 0.0 }\n",
            "tool_height = 0.0 }\nrear_hitch_behind_axle = 1.0\nrear_hitch_height = 0.6\n",
        )
        for k in range(extra_units):
            hitch = "rear_hitch_behind_axle = 1.0\nrear_hitch_height = 0.6\n" if k + 1 < extra_units else ""
            text += f'\n[[unit]]\nname = "seeder{k + 2}"\npreset = "jd-1840"\n{hitch}'
    return text


def run(binary, path, out, in_process):
    args = [str(binary / "coordinator"), "run", str(path), "--out", str(out), "--quiet"]
    if in_process:
        args.append("--in-process")
    began = time.perf_counter()
    subprocess.run(args, check=True, env={"AGRITRAIN_BIN_DIR": str(binary), "PATH": "/usr/bin:/bin"})
    return time.perf_counter() - began


def read(path):
    rows = list(csv.reader(open(path)))
    return rows[0], [[float(x) for x in r] for r in rows[1:]]


def errors(ref_csv, run_csv):
    header, ref = read(ref_csv)
    header2, run = read(run_csv)
    assert header == header2 and len(ref) == len(run), (run_csv, len(ref), len(run))
    at = {k: i for i, k in enumerate(header)}
    units = [u for u in dict.fromkeys(k.split(".")[0] for k in header) if f"{u}.x" in at]
    hitched = [u for u in units if f"{u}.hitch.fx" in at]
    vec = lambda row, u, names: [row[at[f"{u}.{n}"]] for n in names]
    pos = max(
        math.dist(vec(a, u, "xyz"), vec(b, u, "xyz")) for a, b in zip(ref, run) for u in units
    )
    hitch = ("hitch.fx", "hitch.fy", "hitch.fz")
    force = max(
        math.dist(vec(a, u, hitch), vec(b, u, hitch)) for a, b in zip(ref, run) for u in hitched
    )
    balance = max(abs(r[at["energy.balance"]]) for r in run)
    return pos, force, balance


def table(binary, step, work):
    base = (ROOT / "scenarios" / "harmonic-steer.toml").read_text()
    print(f"| H [ms] | sub-steps | largest CM position error [m] | largest hitch-force error [N] | largest \\|energy balance\\| [J] | distributed: wall [s] | × real time | in process: wall [s] | × real time |")
    print("|---|---|---|---|---|---|---|---|---|")
    ref = None
    for big_h in [None, 0.005, 0.01, 0.02, 0.05, 0.1]:
        name = "exact" if big_h is None else f"macro-{big_h}"
        path = work / f"{name}.toml"
        path.write_text(scenario(base, 60.0, step, big_h))
        wall_d = run(binary, path, work / f"{name}-dist", False)
        wall_i = run(binary, path, work / f"{name}-inproc", True)
        dist, inproc = (work / f"{name}-{m}" / "timeseries.csv" for m in ("dist", "inproc"))
        assert dist.read_bytes() == inproc.read_bytes(), f"{name}: distributed ≠ in process"
        if ref is None:
            ref = inproc
        pos, force, balance = errors(ref, inproc)
        label = "exact" if big_h is None else f"{big_h * 1000:g}"
        subs = "—" if big_h is None else f"{round(big_h / step)}"
        print(
            f"| {label} | {subs} | {pos:.2e} | {force:.2e} | {balance:.3g} | {wall_d:.2f} | {60 / wall_d:.1f} | {wall_i:.2f} | {60 / wall_i:.0f} |",
            flush=True,
        )


def per_unit(binary, work):
    base = (ROOT / "scenarios" / "harmonic-steer.toml").read_text()
    duration, step = 10.0, 0.01
    print("| units | coupling | distributed: wall per macro/RK4 step [ms] | × real time | in process: per step [ms] |")
    print("|---|---|---|---|---|")
    for n in (3, 5, 8):
        for big_h in (None, 0.05):
            name = f"units{n}-{'exact' if big_h is None else 'macro'}"
            path = work / f"{name}.toml"
            path.write_text(scenario(base, duration, step, big_h, extra_units=n - 3))
            wall_d = run(binary, path, work / f"{name}-dist", False)
            wall_i = run(binary, path, work / f"{name}-inproc", True)
            steps = duration / (big_h or step)
            label = "exact (RK4 10 ms)" if big_h is None else "macro H = 50 ms"
            print(
                f"| {n} | {label} | {1000 * wall_d / steps:.3f} | {duration / wall_d:.1f} | {1000 * wall_i / steps:.3f} |",
                flush=True,
            )


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--bin", default=str(ROOT / "target" / "release"))
    p.add_argument("--step", type=float, default=0.005)
    p.add_argument("--units-only", action="store_true")
    p.add_argument("--table-only", action="store_true")
    a = p.parse_args()
    binary = pathlib.Path(a.bin).resolve()
    with tempfile.TemporaryDirectory(prefix="agritrain-macro-") as work:
        work = pathlib.Path(work)
        if not a.units_only:
            table(binary, a.step, work)
            print()
        if not a.table_only:
            per_unit(binary, work)


if __name__ == "__main__":
    sys.exit(main())
