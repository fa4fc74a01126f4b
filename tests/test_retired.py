"""Retired settings: refused in a file, read as today's in a run that used what eea keeps."""

from __future__ import annotations

import hashlib
import json

import pytest

from eea.cli import main
from eea.config import RetiredError, from_dict, to_dict, with_legacy
from eea.config.retired import LAST_WITH, RETIRED, RETIRED_IN
from eea.config.schema import Config
from tests.helpers import refused_config, tiny_run

TINY = (
    "[run]\npasses = 2\nseed = 4\nthreads = 1\n[exploration]\npopulation = 8\ngenerations = 2\n"
    "steps = 40\nensemble = 2\n[estimation]\npopulation = 8\ngenerations = 2\n"
)
EEA_018 = {  # what eea 0.18.1's config.toml held of the retired keys, at its defaults
    "exploration": {
        "trust_tolerance": 0.001,
        "trust_check": "fit",
        "trusted_start": "random",
        "aggregate_weight": 1.0,
        "trial_choice": "best",
        "disagreement_models": 5,
    },
    "estimation": {"trial_fit": "profile"},
}


@pytest.mark.parametrize("retired", RETIRED, ids=lambda r: r.key)
def test_a_retired_key_in_a_file_is_refused_in_one_line_naming_it(tmp_path, capsys, retired):
    err = refused_config(tmp_path, capsys, f"[{retired.section}]\n{retired.key} = 1\n")
    assert f"[{retired.section}] {retired.key} was retired in eea {RETIRED_IN}" in err
    assert f"eea {LAST_WITH} still has it" in err


@pytest.mark.parametrize(
    ("section", "key", "value"),
    [
        ("estimation", "optimizer", "cmaes"),
        ("estimation", "optimizer", "ga_carry"),
        ("estimation", "optimizer", "alternating"),
        ("exploration", "aggregate", "mean_minus_std"),
    ],
)
def test_a_retired_choice_names_what_is_left(tmp_path, capsys, section, key, value):
    err = refused_config(tmp_path, capsys, f'[{section}]\n{key} = "{value}"\n')
    assert "must be one of" in err and f"got '{value}'; '{value}' was retired" in err


def test_the_defaults_of_eea_018_are_todays():
    recorded = to_dict(Config())
    for section, values in EEA_018.items():
        recorded[section].update(values)
    assert from_dict(with_legacy(recorded, "0.18.1")) == Config()


def test_what_a_recording_changed_nothing_with_is_read_as_today():
    # any trust rule over one simulator explores in it alone either way; a rule that was off
    one = to_dict(Config())
    one["exploration"].update(ensemble=1, trust_check="last", trust_tolerance=0.001)
    assert from_dict(with_legacy(one, "0.17.0")).exploration.trust_misfit == 1e-8
    off = {"exploration": {"trust_check": "replay", "trust_tolerance": 0.0, "ensemble": 4}}
    assert from_dict(with_legacy(off, "0.16.0")).exploration.trust_misfit == 0.0
    before = {"exploration": {"ensemble": 4}}  # eea 0.13: no trust rule at all
    assert from_dict(with_legacy(before, "0.13.0")).exploration.trust_misfit == 0.0


@pytest.mark.parametrize(
    ("section", "values", "named"),
    [
        ("exploration", {"trust_check": "last", "trust_tolerance": 0.001}, "trust_check = 'last'"),
        ("exploration", {"trust_tolerance": 0.001}, "trust_check = 'last'"),  # eea 0.15
        ("exploration", {"trial_choice": "disagreement"}, "trial_choice = 'disagreement'"),
        ("exploration", {"trusted_start": "champion"}, "trusted_start = 'champion'"),
        ("estimation", {"trial_fit": "alternate"}, "trial_fit = 'alternate'"),
        ("estimation", {"optimizer": "cmaes"}, "optimizer = 'cmaes'"),
    ],
)
def test_a_recording_with_a_retired_setting_is_refused_naming_the_eea_that_has_it(
    section, values, named
):
    version = "0.15.0" if values == {"trust_tolerance": 0.001} else "0.18.1"
    raw = {"exploration": {"ensemble": 4}, section: values}
    with pytest.raises(RetiredError) as refused:
        with_legacy(raw, version, "run 'r'")
    message = str(refused.value)
    assert message.startswith(f"run 'r' was made with [{section}] {named}, which eea 0.19.0")
    assert message.endswith(f"eea {LAST_WITH} resumes and reports it")


def _with_retired_columns(text: str) -> str:
    """passes.csv as eea 0.18.1 wrote it: trial_rank and replay_miss where it had them."""
    rows = [line.split(",") for line in text.splitlines()]
    rank, miss = rows[0].index("predicted_sd") + 1, rows[0].index("repeat_fitness") + 2
    for row, (a, b) in zip(rows, [("trial_rank", "replay_miss")] + [("0", "nan")] * len(rows)):
        row.insert(rank, a)
        row.insert(miss, b)
    return "".join(",".join(row) + "\n" for row in rows)


def _as_eea_018(out, **exploration) -> None:
    """Rewrite a finished run's config.toml and run.json as eea 0.18.1 wrote them."""
    text = (out / "config.toml").read_text()
    retired = {**EEA_018["exploration"], **exploration}
    lines = "".join(f"{k} = {json.dumps(v)}\n" for k, v in retired.items())
    text = text.replace("[exploration]\n", "[exploration]\n" + lines, 1)
    text = text.replace("[estimation]\n", '[estimation]\ntrial_fit = "profile"\n', 1)
    (out / "config.toml").write_text(text.replace("trust_misfit = 1e-08\n", ""))
    meta = json.loads((out / "run.json").read_text())
    (out / "run.json").write_text(json.dumps({**meta, "eea": "0.18.1"}))
    (out / "passes.csv").write_text(_with_retired_columns((out / "passes.csv").read_text()))
    doc = json.loads((out / "checkpoint.json").read_text())  # which checkpointed that file
    doc["files"]["passes.csv"] = hashlib.sha256((out / "passes.csv").read_bytes()).hexdigest()
    doc["eea"] = "0.18.1"
    doc.pop("checksum")
    doc["checksum"] = hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()
    (out / "checkpoint.json").write_text(json.dumps(doc, indent=1))


def test_a_run_of_eea_018_resumes_as_one_of_today(tmp_path, capsys):
    old = tiny_run(tmp_path, TINY, "old")
    longer = tiny_run(tmp_path, TINY.replace("passes = 2", "passes = 3"), "new")
    _as_eea_018(old)
    assert main(["resume", str(old), "--passes", "3", "--quiet"]) == 0
    # the columns it began with, and the passes of today's run
    expected = _with_retired_columns((longer / "passes.csv").read_text())
    assert (old / "passes.csv").read_text() == expected


def test_a_run_with_a_retired_setting_is_refused_and_nothing_is_written(tmp_path, capsys):
    old = tiny_run(tmp_path, TINY, "old")
    _as_eea_018(old, trust_check="last")
    before = {p.name: p.read_bytes() for p in old.rglob("*") if p.is_file()}
    assert main(["resume", str(old), "--passes", "3", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "trust_check = 'last'" in err and f"eea {LAST_WITH} resumes" in err
    assert {p.name: p.read_bytes() for p in old.rglob("*") if p.is_file()} == before
