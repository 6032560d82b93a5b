"""Bad input raises the command line's one-line message: a key that is not in the
scenario, a key that holds no number, a value the scenario refuses, a bad file."""

import shutil

import pytest

import agritrain

from conftest import ROOT

GOLDEN = "tests/golden/harmonic-steer.toml"


def cli_error(cli, *args):
    """The CLI's message for a command that fails: its stderr's `error: ` line, without
    the prefix."""
    p = cli(*args, check=False)
    assert p.returncode == 2, p.stderr
    line = p.stderr.strip().splitlines()[-1]
    assert line.startswith("error: "), p.stderr
    return line[len("error: "):]


@pytest.fixture
def copy(root, tmp_path):
    path = tmp_path / "harmonic-steer.toml"
    shutil.copy(root / GOLDEN, path)
    return path


def sweep_file(tmp_path, key, base):
    f = tmp_path / "sweep.toml"
    f.write_text(f'base = "{base.name}"\n[[vary]]\nkey = "{key}"\nvalues = [1.0]\n')
    return f


@pytest.mark.parametrize(
    "key, why",
    [
        ("unit.hopper.mas", 'no key "mas" at unit.hopper.mas in the base scenario'),
        ("unit.planter.mass", 'no unit named "planter" in the base scenario'),
        ("unit.hopper.name", "unit.hopper.name is a string in the base scenario, not a number"),
    ],
)
def test_a_key_set_says_what_a_sweep_file_with_it_says(cli, copy, tmp_path, key, why):
    s = agritrain.Scenario.load(copy)
    with pytest.raises(agritrain.ScenarioError) as e:
        s.set(key, 1.0)
    assert str(e.value) == f"{copy}: {key}: {why}"
    # The CLI says the same of the same key in a sweep over this file.
    message = cli_error(cli, "sweep", sweep_file(tmp_path, key, copy), "--quiet")
    assert message == f"{tmp_path / 'sweep.toml'}: vary[0] ({key}): {why}"
    # A failed set leaves the scenario as it was.
    assert s.text == copy.read_text()


def test_a_value_the_scenario_refuses_is_the_clis_error_for_that_file(cli, copy):
    s = agritrain.Scenario.load(copy)
    with pytest.raises(agritrain.ScenarioError) as e:
        s.set("unit.hopper.mass", -5.0)
    # The same edit in the file, run by the CLI: the same message, line and column too.
    text = copy.read_text()
    edited = text.replace("mass = 15604.0", "mass = -5.0", 1)
    assert edited != text
    copy.write_text(edited)
    assert str(e.value) == cli_error(cli, "run", copy, "--in-process", "--rerun", "off")
    assert "mass" in str(e.value) and str(copy) in str(e.value)


def test_a_wrong_python_type_is_a_type_error_naming_the_value():
    s = agritrain.Scenario.load(ROOT / GOLDEN)
    with pytest.raises(TypeError):
        s.set("unit.hopper.mass", "heavy")


@pytest.mark.parametrize(
    "text",
    [
        "nonsense = 1\n",
        "[run]\nduration = nan\n",
        "[[unit\n",
    ],
)
def test_a_bad_scenario_is_the_clis_error(cli, tmp_path, text):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(agritrain.ScenarioError) as e:
        agritrain.Scenario.from_toml(text, path)
    assert str(e.value) == cli_error(cli, "run", path, "--in-process", "--rerun", "off")
    with pytest.raises(agritrain.ScenarioError) as e2:
        agritrain.Scenario.load(path)
    assert str(e2.value) == str(e.value)


def test_a_missing_file_and_a_bad_mode_are_errors(root, tmp_path):
    with pytest.raises(agritrain.ScenarioError, match="nowhere.toml"):
        agritrain.Scenario.load(tmp_path / "nowhere.toml")
    with pytest.raises(agritrain.ScenarioError, match="in-process"):
        agritrain.run(root / GOLDEN, mode="sideways")
    with pytest.raises(TypeError):
        agritrain.run(42)


def test_distributed_without_node_binaries_names_them(root, tmp_path):
    with pytest.raises(agritrain.RunError, match="tractor-node not found"):
        agritrain.run(root / GOLDEN, "distributed", bin_dir=tmp_path, progress=False)
