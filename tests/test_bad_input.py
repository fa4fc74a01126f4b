"""Every bad input gets one line naming the field and what is allowed, exit 2, no traceback.

Run as a module, this file prints the table of bad inputs of docs/reference/commands.md
from real runs:
``python -m tests.test_bad_input``.
"""

from __future__ import annotations

import math
import tempfile
import tomllib
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eea.config import config_toml, from_dict
from eea.errors import ConfigError
from eea.runs.targets import parse_target
from tests.helpers import eea

GOOD_TARGET = (
    "masses = [6.5, 2.4, 2.0, 3.0, 2.7, 1.9, 2.8, 2.7, 2.4]\nlags = [1, 2, 3, 4, 5, 6, 7, 8]"
)

# (what is wrong, config file text or None, target file text or None, extra args, message)
CASES: list[tuple[str, str | None, str | None, list[str], str]] = [
    ("unknown key", "[run]\npases = 3\n", None, [], "config [run] has an unknown key 'pases'"),
    ("unknown section", "[runs]\npasses = 3\n", None, [], "unknown section [runs]"),
    (
        "retired key",
        '[exploration]\ntrust_check = "last"\n',
        None,
        [],
        "config [exploration] trust_check was retired in eea 0.19.0",
    ),
    ("wrong type", '[run]\npasses = "3"\n', None, [], "[run] passes must be a whole number"),
    (
        "value out of range",
        "[ga]\nmutation_rate = 1.5\n",
        None,
        [],
        "[ga] mutation_rate must be in [0, 1], got 1.5",
    ),
    ("non-finite value", "[robot]\nkp = nan\n", None, [], "[robot] kp must be a finite number"),
    (
        "negative mass",
        "[robot]\ntorso_mass = -5.0\n",
        None,
        [],
        "[robot] torso_mass must be in (0, 10000]",
    ),
    ("even window", "[estimation]\nwindow = 4\n", None, [], "[estimation] window must be odd"),
    (
        "oversized window",
        "[estimation]\nwindow = 25\n",
        None,
        [],
        "window must be at most header (20)",
    ),
    (
        "header longer than the rollout",
        "[exploration]\nsteps = 10\n",
        None,
        [],
        "header must be at most [exploration] steps (10)",
    ),
    (
        "population too small for the GA",
        "[estimation]\npopulation = 3\n",
        None,
        [],
        "[estimation] population: population 3 is too small",
    ),
    ("malformed TOML", "[run\npasses = 3\n", None, [], "is not valid TOML"),
    (
        "unreadable config file",
        None,
        None,
        ["--config", "/nonexistent/c.toml"],
        "cannot read config file '/nonexistent/c.toml'",
    ),
    (
        "target: negative mass",
        None,
        GOOD_TARGET.replace("6.5", "-6.5"),
        [],
        "masses[0] must be a finite number in (0, 10000] kg, got -6.5",
    ),
    (
        "target: infinite mass",
        None,
        GOOD_TARGET.replace("6.5", "inf"),
        [],
        "masses[0] must be a finite number",
    ),
    (
        "target: lag out of range",
        None,
        GOOD_TARGET.replace("8]", "21]"),
        [],
        "lags[7] must be a whole number in [0, 20], got 21",
    ),
    (
        "target: wrong number of lags",
        None,
        GOOD_TARGET.replace(", 8]", "]"),
        [],
        "lags must be a list of 8 whole numbers",
    ),
    ("target: missing field", None, GOOD_TARGET.split("\n")[1], [], "is missing [target] masses"),
    ("target: unknown key", None, GOOD_TARGET + "\nfriction = 1.0", [], "unknown key 'friction'"),
    (
        "unknown target name",
        None,
        None,
        ["--target", "papr"],
        "--target 'papr' is neither a built-in target (paper) nor an existing file",
    ),
    (
        "out of range on the command line",
        None,
        None,
        ["--seed", "-1"],
        "config [run] seed must be in [0, 9223372036854775807], got -1",
    ),
    (
        "unusable output directory",
        None,
        None,
        ["--out", "/proc/version/run"],
        "--out '/proc/version/run' cannot be created",
    ),
    (
        "missing output directory",
        None,
        None,
        ["--out", None],
        "the following arguments are required: --out",
    ),
    (
        "not a whole number on the command line",
        None,
        None,
        ["--passes", "two"],
        "argument --passes: invalid int value: 'two'",
    ),
]


def run_case(tmp: Path, config: str | None, target: str | None, extra: list[str]):
    args = ["run"]
    if "--out" in extra:
        i = extra.index("--out")
        if extra[i + 1] is not None:
            args += ["--out", extra[i + 1]]
        extra = extra[:i] + extra[i + 2 :]
    else:
        args += ["--out", str(tmp / "run")]
    if config is not None:
        (tmp / "bad.toml").write_text(config)
        args += ["--config", str(tmp / "bad.toml")]
    if target is not None:
        (tmp / "target.toml").write_text("[target]\n" + target + "\n")
        args += ["--target", str(tmp / "target.toml")]
    return eea(*args, *extra)


@pytest.mark.parametrize(
    ("what", "config", "target", "extra", "message"), CASES, ids=[c[0] for c in CASES]
)
def test_bad_input(tmp_path, what, config, target, extra, message):
    result = run_case(tmp_path, config, target, extra)
    assert result.returncode == 2
    assert message in result.stderr
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert lines[-1].startswith("eea: error:") or lines[-1].startswith("eea run: error:")
    assert not (tmp_path / "run").exists()  # a refused run writes nothing


def test_bad_inputs_to_resume_and_bench(tmp_path):
    for args, message in [
        (["resume", str(tmp_path)], "does not exist: is this a run directory?"),
        (["resume", str(tmp_path / "none")], "run directory"),
        (["bench", "--threads", "two"], "--threads must be a comma-separated list"),
    ]:
        result = eea(*args)
        assert result.returncode == 2 and message in result.stderr, result.stderr
        assert "Traceback" not in result.stderr


values = st.one_of(
    st.none(),
    st.integers(0, 200),
    st.floats(0.0, 1.0),
    st.sampled_from(["auto", "numpy", "noise", "both", "mean", "cvar"]),
    st.booleans(),
    st.integers(-(10**20), 10**20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.lists(st.floats(allow_nan=True), max_size=10),
    st.lists(st.integers(-50, 50), max_size=10),
)
keys = st.sampled_from(
    [
        "passes",
        "seed",
        "population",
        "window",
        "header",
        "nudge",
        "kp",
        "torso_half_size",
        "masses",
        "lags",
        "bogus",
        "steps",
        "engine",
    ]
)


def _section_keys(name: str) -> st.SearchStrategy[str]:
    """Keys of one section: mostly its own fields, sometimes a stranger."""
    from dataclasses import fields

    from eea.config.schema import _SECTIONS

    own = [f.name for f in fields(_SECTIONS[name])]
    return st.one_of(st.sampled_from(own), st.sampled_from(own), st.just("bogus"))


SECTION_NAMES = ["run", "exploration", "estimation", "ga", "robot", "trial", "baselines"]
documents = st.fixed_dictionaries(
    {},
    optional={
        **{n: st.dictionaries(_section_keys(n), values, max_size=4) for n in SECTION_NAMES},
        "other": st.dictionaries(keys, values, max_size=2),
    },
)


@given(documents)
@settings(max_examples=300, deadline=None)
def test_config_parser_accepts_or_refuses_cleanly(raw):
    try:
        config = from_dict(raw)
    except ConfigError as err:
        assert "\n" not in str(err) and str(err).startswith("config")
    else:
        assert config.estimation.window % 2 == 1
        again = from_dict(tomllib.loads(config_toml(config)))  # what eea config prints
        assert again == config


@given(st.dictionaries(st.sampled_from(["masses", "lags", "other"]), values, max_size=3))
@settings(max_examples=300, deadline=None)
def test_target_parser_accepts_or_refuses_cleanly(table):
    try:
        spec = parse_target({"target": table}, "t.toml")
    except ConfigError as err:
        assert "\n" not in str(err)
    else:
        assert all(math.isfinite(m) and m > 0 for m in spec.masses)
        assert all(0 <= lag <= 20 for lag in spec.lags)


if __name__ == "__main__":  # print the docs' table from real runs
    print("| bad input | message |\n|---|---|")
    for what, config, target, extra, _ in CASES:
        with tempfile.TemporaryDirectory() as tmp:
            line = run_case(Path(tmp), config, target, extra).stderr.strip().splitlines()[-1]
        line = line.replace(tmp, "DIR").replace("|", "\\|")
        print(f"| {what} | `{line}` |")
