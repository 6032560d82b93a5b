#!/usr/bin/env python3
"""What calling one in-process run from Python costs over the same run in Rust
(issue #24: at most 5 %). Alternates, round by round, N runs of the Rust bench binary
(`run/benches/call.rs`: a folder, scenario.toml, the engine, the run, summary.json read)
with N calls of `agritrain.run(s, out=…)` in this process (the same, plus the columns
kept, the thread, the summary parsed, NumPy arrays), so that the machine's drift hits
both alike. Prints every time and the medians.

    cargo bench -p run --bench call --no-run          # the Rust side, release
    pip install ./python                              # the Python side, release
    python3 bench/python-overhead.py scenarios/harmonic-steer.toml ROUNDS N
"""

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import agritrain

ROOT = Path(__file__).resolve().parents[1]


def rust(scenario: str, n: int):
    p = subprocess.run(
        ["cargo", "bench", "--quiet", "-p", "run", "--bench", "call", "--", scenario, str(n)],
        cwd=ROOT, capture_output=True, text=True, check=True,
    )
    return [float(line.split()[1]) for line in p.stdout.splitlines() if line.startswith("rust ")]


def python(scenario: str, n: int):
    s = agritrain.Scenario.load(scenario)
    times = []
    with tempfile.TemporaryDirectory() as d:
        for k in range(n):
            began = time.perf_counter()
            r = agritrain.run(s, out=Path(d) / str(k), progress=False)
            times.append(time.perf_counter() - began)
            assert len(r.t) > 0
    return times


def main():
    # Absolute: cargo runs a bench in its package's folder.
    scenario, rounds, n = str(Path(sys.argv[1]).resolve()), int(sys.argv[2]), int(sys.argv[3])
    rs, ps = [], []
    for k in range(rounds):
        a, b = rust(scenario, n), python(scenario, n)
        rs += a
        ps += b
        print(f"round {k + 1}: rust {' '.join(f'{t:.4f}' for t in a)} | python {' '.join(f'{t:.4f}' for t in b)}")
    mr, mp = statistics.median(rs), statistics.median(ps)
    print(f"median of {len(rs)}: rust {mr:.4f} s, python {mp:.4f} s, python / rust = {mp / mr:.4f}")
    print(f"min: rust {min(rs):.4f} s, python {min(ps):.4f} s, python / rust = {min(ps) / min(rs):.4f}")


if __name__ == "__main__":
    main()
