"""A run from Python is the command line's run: the same timeseries.csv byte for byte in
process and distributed, its columns the CSV's numbers, its summary the summary.json."""

import csv
import json
import threading
import time

import numpy as np
import pytest

import agritrain

from conftest import bin_dir

GOLDEN = "tests/golden/harmonic-steer.toml"


def read_csv_columns(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {name: np.array([float(r[i]) for r in body]) for i, name in enumerate(header)}


@pytest.mark.parametrize("mode", ["in-process", "distributed"])
def test_a_run_writes_the_clis_csv_byte_for_byte(root, cli, tmp_path, mode):
    scenario = root / GOLDEN
    flags = ["--in-process"] if mode == "in-process" else []
    cli("run", scenario, "--out", tmp_path / "cli", "--rerun", "off", "--quiet", *flags)
    r = agritrain.run(scenario, mode, out=tmp_path / "py", bin_dir=bin_dir(), progress=False)
    ours = (tmp_path / "py" / "timeseries.csv").read_bytes()
    assert ours == (tmp_path / "cli" / "timeseries.csv").read_bytes()
    # The golden file, too: what the CLI wrote is the reference of every earlier test.
    assert ours == (root / "tests/golden/harmonic-steer.csv").read_bytes()
    assert (tmp_path / "py" / "scenario.toml").read_bytes() == scenario.read_bytes()
    assert r.folder == tmp_path / "py"
    # The columns are the CSV's numbers exactly (its text is the shortest round trip).
    expected = read_csv_columns(tmp_path / "cli" / "timeseries.csv")
    assert list(r.columns) == list(expected)
    for name, values in expected.items():
        np.testing.assert_array_equal(r.columns[name], values, err_msg=name)
    # The summary is summary.json; only how long the run took differs from the CLI's.
    cli_summary = json.loads((tmp_path / "cli" / "summary.json").read_text())
    for s in (r.summary, cli_summary):
        for k in ("wall_seconds", "real_time_factor"):
            s["run"].pop(k)
    assert r.summary == cli_summary
    assert r.summary["run"]["completed"] is True


def test_a_run_without_out_leaves_no_folder_and_keeps_its_rows(root):
    s = agritrain.Scenario.load(root / GOLDEN)
    r = agritrain.run(s, progress=False)
    assert r.folder is None
    assert len(r.t) == 81 and r.t[-1] == 4.0
    df = r.to_pandas()
    assert list(df.columns) == list(r.columns) and len(df) == 81
    assert r.summary["run"]["scenario"] == "harmonic-steer"


def test_set_changes_the_run_as_the_same_edit_of_the_file_does(root, cli, tmp_path):
    s = agritrain.Scenario.load(root / GOLDEN)
    s.set("unit.hopper.mass", 10070.0)
    s.set("start.speed", 2.5)
    assert "mass = 10070.0" in s.text and s.name == "harmonic-steer"
    edited = tmp_path / "edited.toml"
    edited.write_text(s.text)
    cli("run", edited, "--in-process", "--out", tmp_path / "cli", "--rerun", "off", "--quiet")
    r = agritrain.run(s, out=tmp_path / "py", progress=False)
    assert (tmp_path / "py" / "timeseries.csv").read_bytes() == (
        tmp_path / "cli" / "timeseries.csv"
    ).read_bytes()
    # And it changed something: the half-full hopper rides higher than the full one.
    golden = read_csv_columns(root / "tests/golden/harmonic-steer.csv")
    assert not np.array_equal(r.columns["hopper.z"], golden["hopper.z"])


def test_the_gil_is_released_while_a_run_goes(root):
    s = agritrain.Scenario.load(root / GOLDEN)
    ticks = 0
    stop = threading.Event()

    def count():
        nonlocal ticks
        while not stop.is_set():
            ticks += 1
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    began = time.monotonic()
    agritrain.run(s, progress=False)
    took = time.monotonic() - began
    stop.set()
    t.join()
    # A thread that needs the GIL a thousand times a second kept running: with the GIL
    # held by the run it would count about once per switch interval (5 ms) at best, and
    # not at all inside one long native call.
    assert ticks > 0.3 * took / 0.001 * 0.5, (ticks, took)


def test_cancel_stops_a_run_at_its_next_row_and_keeps_its_files(root, tmp_path):
    s = agritrain.Scenario.load(root / "scenarios/harmonic-steer.toml")
    job = agritrain._native.start_run(s, "in-process", str(tmp_path / "run"))
    while job.progress() < 1.0:
        assert not job.wait(0.01), "the 60 s run ended before it was cancelled"
    job.cancel()
    assert job.wait(30.0)
    with pytest.raises(agritrain.Interrupted, match="interrupted"):
        job.result()
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["run"]["completed"] is False
    assert "interrupted" in summary["run"]["stopped_by"]
    rows = (tmp_path / "run" / "timeseries.csv").read_text().splitlines()
    # Every row computed is on disk, each whole: the run went past t = 1 s and stopped
    # long before its 60 s.
    assert 1 + 20 <= len(rows) < 1 + 1201
    assert all(len(r.split(",")) == len(rows[0].split(",")) for r in rows)
