"""agritrain.modes gives the rows of `coordinator modes`: modes.csv to the byte and the
same critical speeds."""

import json

import pytest

import agritrain

SCENARIO = "scenarios/modes-harmonic-train.toml"


def test_modes_are_the_clis_rows(root, cli, tmp_path):
    cli("modes", root / SCENARIO, "--speeds", "2:4:1", "--no-figures", "--quiet", "--out", tmp_path / "cli")
    r = agritrain.modes(root / SCENARIO, [2.0, 3.0, 4.0], out=tmp_path / "py", progress=False)
    assert r.csv == (tmp_path / "cli" / "modes.csv").read_text()
    assert r.critical == json.loads((tmp_path / "cli" / "critical_speeds.json").read_text())
    # 4 m/s is beyond this train's power: skipped, with its reason, as the CLI does.
    assert sorted(set(r.columns["speed"])) == [2.0, 3.0]
    assert [s["speed"] for s in r.critical["skipped"]] == [4.0]
    assert r.folder == tmp_path / "py"
    # Without out: the same rows, no folder.
    again = agritrain.modes(root / SCENARIO, [2.0, 3.0, 4.0], progress=False)
    assert again.csv == r.csv and again.folder is None


def test_a_bad_about_is_the_clis_message(root):
    with pytest.raises(agritrain.RunError, match="--about takes `straight` or `turn`, not `sideways`"):
        agritrain.modes(root / SCENARIO, [2.0], about="sideways", progress=False)
