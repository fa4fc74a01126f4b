"""Configuration: defaults from SPEC, round trip through TOML, refusals naming the field."""

from __future__ import annotations

import tomllib

import pytest
from hypothesis import given
from hypothesis import strategies as st

from eea.config import Config, config_toml, from_dict, load_config
from eea.errors import ConfigError


def test_defaults_are_the_papers():
    c = Config()
    assert (c.run.passes, c.exploration.population, c.exploration.generations) == (20, 100, 30)
    assert c.exploration.steps == 1000
    assert (c.estimation.population, c.estimation.generations) == (100, 30)
    assert (c.estimation.header, c.estimation.window) == (20, 5)
    assert (c.estimation.max_mass_increase, c.estimation.max_lag) == (3.0, 20)
    g = c.ga
    assert (g.survivor_fraction, g.tournament, g.mutation_rate) == (0.5, 3, 0.01)
    assert (g.nudge, g.nudge_probability, g.crossover_fraction) == (0.0001, 0.5, 0.48)


def test_printed_defaults_parse_back_to_the_same_config():
    text = config_toml(Config())
    assert from_dict(tomllib.loads(text)) == Config()
    for section in ("[run]", "[exploration]", "[estimation]", "[ga]", "[robot]"):
        assert section in text


def test_a_file_overrides_only_what_it_names(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("[exploration]\npopulation = 20\n[robot]\ntorso_half_size = [0.3, 0.2, 0.05]\n")
    c = load_config(path)
    assert c.exploration.population == 20 and c.exploration.generations == 30
    assert c.robot.torso_half_size == (0.3, 0.2, 0.05)


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        ({"runs": {}}, "unknown section [runs]"),
        ({"run": {"pases": 3}}, "[run] has an unknown key 'pases'"),
        ({"run": {"passes": 2.5}}, "[run] passes must be a whole number"),
        ({"run": {"passes": True}}, "[run] passes must be a whole number"),
        ({"run": {"passes": 0}}, "[run] passes must be in [1, "),
        ({"run": {"seed": -1}}, "[run] seed must be in [0, "),
        ({"ga": {"mutation_rate": 1.5}}, "[ga] mutation_rate must be in [0, 1]"),
        ({"ga": {"survivor_fraction": 0}}, "[ga] survivor_fraction must be in (0, 1]"),
        ({"ga": {"nudge": "small"}}, "[ga] nudge must be a number"),
        ({"estimation": {"window": 4}}, "[estimation] window must be odd"),
        ({"estimation": {"window": 25}}, "window must be at most header"),
        ({"estimation": {"header": 2000}}, "header must be at most [exploration] steps"),
        ({"exploration": {"population": 4}}, "[exploration] population: population 4 is too"),
        ({"estimation": {"population": 3}}, "[estimation] population: population 3 is too"),
        ({"robot": {"timestep": -0.01}}, "[robot] timestep must be in [0, 0.1]"),
        ({"robot": {"torso_half_size": [0.1, 0.1]}}, "torso_half_size must be a list of 3"),
        ({"robot": {"torso_half_size": [0.1, -1, 0.1]}}, "torso_half_size[1] must be in"),
        ({"robot": {"kp": float("nan")}}, "[robot] kp must be a finite number"),
        ({"run": 3}, "[run] must be a table"),
    ],
)
def test_bad_values_are_refused_naming_the_field(raw, message):
    with pytest.raises(ConfigError) as err:
        from_dict(raw)
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_unreadable_and_malformed_files(tmp_path):
    with pytest.raises(ConfigError, match="cannot read config file"):
        load_config(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[run\npasses = 3")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(bad)


@given(st.integers(-(2**70), 2**70), st.sampled_from(["passes", "seed", "threads"]))
def test_integer_fields_accept_exactly_their_range(value, key):
    low, high = {"passes": (1, 9_999), "seed": (0, 2**63 - 1), "threads": (0, 4096)}[key]
    if low <= value <= high:
        assert getattr(from_dict({"run": {key: value}}).run, key) == value
    else:
        with pytest.raises(ConfigError, match=f"\\[run\\] {key}"):
            from_dict({"run": {key: value}})


def test_replace_validates():
    c = Config().replace("run", passes=3)
    assert c.run.passes == 3
    with pytest.raises(ConfigError, match="passes"):
        Config().replace("run", passes=-1)


def test_every_example_configuration_loads():
    """examples/*.toml and each example robot's configuration are valid as shipped."""
    from pathlib import Path

    from eea.config import load_config

    root = Path(__file__).resolve().parents[1] / "examples"
    robots = [f for f in sorted(root.glob("robots/*/*.toml")) if f.name != "target.toml"]
    files = sorted(root.glob("*.toml")) + robots
    names = {f.name for f in files}
    assert {"quick.toml", "noisy_robot.toml", "ant.toml", "go1.toml"} <= names
    for path in files:
        load_config(path)
    noisy = load_config(root / "noisy_robot.toml").estimation
    assert (noisy.drive, noisy.header, noisy.start) == ("replay", 50, "recorded")
