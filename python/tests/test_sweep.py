"""A sweep from Python gives the rows of `coordinator sweep`: in process, from a dict of
values, and on a Dask cluster. Only the wall-time column may differ."""

import csv
import io
import shutil
import time

import pytest

import agritrain

GOLDEN = "tests/golden/harmonic-steer.toml"
MASSES = [4536.0, 15604.0]
SPEEDS = [2.0, 3.0]


@pytest.fixture(scope="module")
def sweep_dir(root, tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep")
    shutil.copy(root / GOLDEN, d / "base.toml")
    (d / "sweep.toml").write_text(
        'name = "two-by-two"\nbase = "base.toml"\n'
        f'[[vary]]\nkey = "unit.hopper.mass"\nvalues = {MASSES}\n'
        f'[[vary]]\nkey = "start.speed"\nvalues = {SPEEDS}\n'
    )
    return d


@pytest.fixture(scope="module")
def cli_rows(cli, sweep_dir):
    cli("sweep", sweep_dir / "sweep.toml", "--out", sweep_dir / "cli", "--quiet")
    return rows((sweep_dir / "cli" / "sweep.csv").read_text())


def pngs(folder):
    """The figures in a sweep's folder, by their paths in it."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*.png"))


def rows(text):
    """sweep.csv's rows as text fields, without the wall-time column."""
    table = list(csv.reader(io.StringIO(text)))
    wall = table[0].index("wall_seconds")
    assert wall == len(table[0]) - 1
    return [r[:wall] for r in table]


def test_a_sweep_file_in_process_gives_the_clis_rows(sweep_dir, cli_rows):
    r = agritrain.sweep(sweep_dir / "sweep.toml", out=sweep_dir / "py", progress=False)
    assert rows(r.csv) == cli_rows
    assert (sweep_dir / "py" / "sweep.csv").read_text() == r.csv
    assert len(cli_rows) == 1 + 4 and all(row[3] == "ok" for row in cli_rows[1:])
    # Every figure the CLI draws is there.
    cli_pngs = pngs(sweep_dir / "cli")
    assert cli_pngs and pngs(sweep_dir / "py") == cli_pngs
    assert list(r.columns["unit.hopper.mass"]) == [4536.0, 4536.0, 15604.0, 15604.0]
    assert list(r.to_pandas()["status"]) == ["ok"] * 4


def test_a_sweep_of_a_scenario_and_a_dict_gives_the_same_merits(root, sweep_dir, cli_rows):
    s = agritrain.Scenario.load(sweep_dir / "base.toml")
    r = agritrain.sweep(s, {"unit.hopper.mass": MASSES, "start.speed": SPEEDS}, jobs=2, progress=False)
    assert rows(r.csv) == cli_rows
    assert r.folder is None


def test_a_sweep_on_a_dask_local_cluster_gives_the_clis_merits(sweep_dir, cli_rows):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        r = agritrain.sweep(sweep_dir / "sweep.toml", client=client, out=sweep_dir / "dask", progress=False)
        assert rows(r.csv) == cli_rows
        assert pngs(sweep_dir / "dask") == pngs(sweep_dir / "cli")
        # The documented pattern: the cases to the workers, the outcomes merged here.
        plan = agritrain.sweep_plan(sweep_dir / "sweep.toml")
        outcomes = client.gather(client.map(agritrain.run_case, plan.cases(), pure=False))
        merged = agritrain.sweep_merge(plan, outcomes, out=sweep_dir / "merged")
        assert rows(merged.csv) == cli_rows
        # The workers ran them: each is a process of its own.
        pids = client.run(lambda: __import__("os").getpid())
        assert len(set(pids.values())) == 2


def test_a_bad_sweep_is_the_clis_error(cli, sweep_dir):
    bad = sweep_dir / "bad.toml"
    bad.write_text('base = "base.toml"\n[[vary]]\nkey = "start.sped"\nvalues = [1.0]\n')
    p = cli("sweep", bad, "--quiet", check=False)
    assert p.returncode == 2
    with pytest.raises(agritrain.ScenarioError) as e:
        agritrain.sweep(bad, progress=False)
    assert "error: " + str(e.value) == p.stderr.strip().splitlines()[-1]
    s = agritrain.Scenario.load(sweep_dir / "base.toml")
    with pytest.raises(agritrain.ScenarioError, match="start.sped"):
        agritrain.sweep(s, {"start.sped": [1.0]}, progress=False)


def test_a_cancelled_sweep_stops_its_runs_and_writes_what_it_did(root, tmp_path):
    s = agritrain.Scenario.load(root / "scenarios/harmonic-steer.toml")
    plan = agritrain.sweep_plan(s, {"unit.hopper.mass": [4536.0, 10070.0, 15604.0]})
    job = agritrain._native.start_sweep(plan, str(tmp_path / "sweep"), 1)
    time.sleep(0.2)
    job.cancel()
    assert job.wait(60.0)
    with pytest.raises(agritrain.Interrupted):
        job.result()
    status = rows((tmp_path / "sweep" / "sweep.csv").read_text())
    status = [r[2] for r in status[1:]]
    # The run going stopped at its next row; the others never started.
    assert len(status) == 3 and all(s.startswith("error: ") for s in status), status
    assert "interrupted" in status[0] and all("not run" in s for s in status[1:]), status


def test_the_folder_of_a_sweep_given_in_python_reruns_with_the_cli(cli, sweep_dir, tmp_path):
    # A base changed in Python: the folder holds it as base.toml, and its sweep.toml
    # names it, so that `coordinator sweep` of the folder's file makes the same rows.
    s = agritrain.Scenario.load(sweep_dir / "base.toml")
    s.set("unit.tractor.mass", 14000.0)
    r = agritrain.sweep(s, {"start.speed": SPEEDS}, out=tmp_path / "py", progress=False)
    assert (tmp_path / "py" / "base.toml").read_text() == s.text
    cli("sweep", tmp_path / "py" / "sweep.toml", "--out", tmp_path / "cli", "--quiet")
    assert rows(r.csv) == rows((tmp_path / "cli" / "sweep.csv").read_text())
    # An unchanged base is named where it is.
    plain = agritrain.sweep(sweep_dir / "base.toml", {"start.speed": SPEEDS[:1]}, out=tmp_path / "plain", progress=False)
    assert not (tmp_path / "plain" / "base.toml").exists()
    assert str(sweep_dir / "base.toml") in (tmp_path / "plain" / "sweep.toml").read_text()
    assert plain.columns["status"] == ["ok"]
