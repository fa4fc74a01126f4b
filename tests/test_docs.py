"""The documentation: a short README whose quick start CI runs, generated references that
agree with the code, and a site that builds with warnings as errors."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pytest

from eea.cli.parser import build_parser
from eea.cli.reference import arguments, commands_markdown, subcommands
from eea.config import Config, to_dict
from eea.config.reference import attribute_docs, reference_markdown, reference_rows
from eea.config.schema import _SECTIONS

ROOT = Path(__file__).resolve().parents[1]


def _quick_start() -> list[str]:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    block = section.split("```bash\n", 1)[1].split("```", 1)[0]
    return [line for line in block.splitlines() if line.strip()]


def test_the_readme_is_short_and_its_quick_start_is_what_ci_runs():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 250
    first_screen = "\n".join(readme.splitlines()[:40])
    assert "![" in first_screen and "## Quick start" in first_screen  # a picture, the lines
    main_job, tests = _quick_start()  # exactly two lines
    assert "pip install -e ." in main_job and "eea run" in main_job
    ci = [ln for ln in (ROOT / ".ci" / "run").read_text().splitlines() if ln.startswith("python")]
    assert ci == [tests]
    assert not re.search(r"\beea 0\.\d", readme)  # no sentence needs a version to be true


def test_the_configuration_reference_lists_every_key_the_schema_accepts_and_no_other():
    rows = reference_rows()
    assert [(r.section, r.key) for r in rows] == [
        (section, key) for section, values in to_dict(Config()).items() for key in values
    ]
    assert all(r.meaning and r.allowed and r.kind for r in rows)  # each one documented
    page = reference_markdown()
    documented = set(re.findall(r"^\| `(\w+)` \|", page, flags=re.M))
    assert documented == {r.key for r in rows}
    for section, cls in _SECTIONS.items():  # no docstring entry for a key that is not there
        assert set(attribute_docs(cls)) <= {r.key for r in rows if r.section == section}


def test_the_reference_says_what_the_schema_allows():
    rows = {(r.section, r.key): r for r in reference_rows()}
    assert rows[("run", "passes")].allowed == "[1, 9999]"
    assert rows[("exploration", "cvar_fraction")].allowed == "(0, 1]"
    assert rows[("estimation", "optimizer")].allowed == "`ga`, `multistart`, `multistart_sparse`"
    assert rows[("exploration", "ensemble")].paper == "1"  # what --preset paper sets
    assert rows[("exploration", "trust_misfit")].default == "1e-08"


def test_the_command_reference_names_every_command_and_argument_of_the_parser():
    parser, page = build_parser(), commands_markdown()
    commands = subcommands(parser)
    assert set(commands) >= {"run", "resume", "replicate", "report", "export", "config"}
    for name, (summary, sub) in commands.items():
        assert summary and f"## `eea {name}`" in page
        section = page.split(f"## `eea {name}`", 1)[1].split("\n## ", 1)[0]
        for action in arguments(sub):
            assert action.help, f"eea {name} {action.dest} has no help"
            names = action.option_strings or [action.metavar or action.dest]
            assert all(f"`{n}`" in section for n in names), (name, names)
    assert isinstance(parser, argparse.ArgumentParser)


def test_the_site_builds_with_warnings_as_errors(tmp_path, monkeypatch):
    mkdocs = pytest.importorskip("mkdocs.commands.build")
    from mkdocs.config import load_config

    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("NO_MKDOCS_2_WARNING", "1")
    config = load_config(str(ROOT / "mkdocs.yml"), site_dir=str(tmp_path / "site"), strict=True)
    mkdocs.build(config)  # raises on any warning: a broken link, a missing page or anchor
    configuration = (tmp_path / "site" / "reference" / "configuration" / "index.html").read_text()
    assert "trust_misfit" in configuration and "eea:configuration-reference" not in configuration
    assert "eea resume" in (tmp_path / "site" / "reference" / "commands" / "index.html").read_text()
