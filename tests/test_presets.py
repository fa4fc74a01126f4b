"""--preset paper, and the defaults a configuration written by an older eea assumed."""

from __future__ import annotations

import json
import tomllib

import pytest

from eea.cli import main
from eea.config import Config, RetiredError, from_dict, legacy_defaults, preset_config, with_legacy
from eea.errors import ConfigError
from eea.study.replicate import _same_config, resolve


def test_the_paper_preset_is_the_papers_ga_with_a_file_over_it(tmp_path):
    assert preset_config("paper").estimation.optimizer == "ga"
    (tmp_path / "f.toml").write_text("[estimation]\npopulation = 40\n")
    both = preset_config("paper", tmp_path / "f.toml")
    assert both.estimation.optimizer == "ga" and both.estimation.population == 40
    assert preset_config(None) == Config()
    with pytest.raises(ConfigError, match="--preset must be one of paper"):
        preset_config("papr")


def test_eea_config_prints_the_preset(capsys):
    assert main(["config", "--preset", "paper"]) == 0
    paper = from_dict(tomllib.loads(capsys.readouterr().out))
    assert paper == preset_config("paper")
    _, replicate_paper = resolve("paper", None)
    assert replicate_paper == paper  # eea replicate --preset paper runs the same


def test_a_file_from_before_eea_06_keeps_the_papers_ga():
    keyframe = {"start": "keyframe"}  # recorded start poses came with eea 0.7
    keyframe |= {"drive": "closed_loop", "guide": "fitness"}  # replay and the guide with 0.8
    walks = {"robot": {"fall_height": 0.0, "max_tilt": 180.0}}  # a fall counted as a walk
    plain = {"exploration": {"ensemble": 1, "ensemble_source": "noise"}, **walks}
    assert legacy_defaults("0.2.0") == {**plain, "estimation": {"optimizer": "ga", **keyframe}}
    assert legacy_defaults("0.5.0") == {**plain, "estimation": {"optimizer": "ga", **keyframe}}
    assert legacy_defaults("0.6.0") == {**plain, "estimation": keyframe}
    replay = {"estimation": {"drive": "closed_loop", "guide": "fitness"}}
    assert legacy_defaults("0.7.0") == {**replay, **walks}
    assert legacy_defaults("0.8.0") == walks == legacy_defaults("0.19.0")
    assert legacy_defaults("0.20.0") == {} and legacy_defaults(None) == {}
    # the trust rule's own defaults: off before 0.14 (test_retired.py reads the others)
    assert from_dict(with_legacy({}, "0.13.0")).exploration.trust_misfit == 0.0
    old = {"estimation": {"population": 100}}  # written by eea 0.2: no optimizer field
    assert from_dict(with_legacy(old, "0.2.0")).estimation.optimizer == "ga"
    named = {"estimation": {"optimizer": "multistart"}}  # a field it names stays
    assert from_dict(with_legacy(named, "0.5.0")).estimation.optimizer == "multistart"
    assert _same_config(old, preset_config("paper"), "0.2.0")  # resumes as it was made


def test_a_run_recorded_by_an_older_eea_is_read_with_its_defaults(tmp_path):
    from eea.runs.runner import run_config

    (tmp_path / "config.toml").write_text("[run]\npasses = 3\n")
    (tmp_path / "run.json").write_text(json.dumps({"format": 1, "eea": "0.2.0"}))
    assert run_config(tmp_path).estimation.optimizer == "ga"
    (tmp_path / "run.json").write_text(json.dumps({"format": 1, "eea": "0.6.0"}))
    assert run_config(tmp_path).estimation.optimizer == Config().estimation.optimizer
    (tmp_path / "run.json").write_text(json.dumps({"format": 1, "eea": "0.11.0"}))
    assert run_config(tmp_path).exploration.trust_misfit == 0.0  # before the rule: never
    (tmp_path / "run.json").write_text(json.dumps({"format": 1, "eea": "0.14.0"}))
    with pytest.raises(RetiredError, match="trust_check = 'last'"):  # the last walk decided
        run_config(tmp_path)
    (tmp_path / "run.json").write_text(json.dumps({"format": 1, "eea": "0.18.0"}))
    assert run_config(tmp_path).exploration.trust_misfit == Config().exploration.trust_misfit > 0
    assert preset_config("paper").exploration.trust_misfit == 0.0
