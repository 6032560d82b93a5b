"""Ctrl-C in a Python session stops a run cleanly: KeyboardInterrupt at once, the run's
files finished (its summary saying it was interrupted), every row computed on disk."""

import json
import signal
import subprocess
import sys
import textwrap
import time


def test_ctrl_c_stops_a_run_and_keeps_its_files(root, tmp_path):
    out = tmp_path / "run"
    script = textwrap.dedent(
        f"""
        import sys, agritrain
        try:
            agritrain.run({str(root / "scenarios/harmonic-steer.toml")!r}, out={str(out)!r}, progress=False)
        except KeyboardInterrupt:
            print("KeyboardInterrupt", flush=True)
            sys.exit(3)
        """
    )
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    # Wait for the run to be well under way: rows on disk.
    deadline = time.monotonic() + 120
    csv = out / "timeseries.csv"
    while not (csv.exists() and len(csv.read_text().splitlines()) > 20):
        assert p.poll() is None, "the run ended before it was interrupted"
        assert time.monotonic() < deadline, "no rows after 120 s"
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    stdout, _ = p.communicate(timeout=60)
    assert p.returncode == 3 and "KeyboardInterrupt" in stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["run"]["completed"] is False
    assert "interrupted" in summary["run"]["stopped_by"]
    rows = csv.read_text().splitlines()
    assert 20 < len(rows) < 1 + 1201
    assert all(len(r.split(",")) == len(rows[0].split(",")) for r in rows)
