"""A run records the library versions its numbers depend on, and a resume under others says so."""

from __future__ import annotations

import json
from importlib import metadata

import mujoco
import numpy as np

from eea.cli import main
from eea.version import LIBRARIES, environment
from tests.helpers import tiny_run
from tests.test_extend import RUN


def test_run_json_records_the_python_and_library_versions(tmp_path):
    run = tiny_run(tmp_path, RUN.format(passes=1, extra=""))
    versions = json.loads((run / "run.json").read_text())["versions"]
    assert versions == environment() and set(versions) == {"python", *LIBRARIES}
    assert versions["numpy"] == np.__version__ == metadata.version("numpy")
    assert versions["mujoco"] == mujoco.__version__


def test_a_resume_under_another_numpy_says_so_and_a_run_without_versions_does_not(tmp_path, capsys):
    whole = tiny_run(tmp_path, RUN.format(passes=2, extra=""), "whole")
    short = tiny_run(tmp_path, RUN.format(passes=1, extra=""), "short")
    meta = json.loads((short / "run.json").read_text())
    meta["versions"]["numpy"] = "1.26.4"
    (short / "run.json").write_text(json.dumps(meta))
    capsys.readouterr()
    assert main(["resume", str(short), "--passes", "2", "--quiet"]) == 0
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "was started with numpy 1.26.4" in err
    assert f"(now {np.__version__})" in err and "mujoco" not in err
    # the same environment in fact: the passes are the uninterrupted run's
    assert (short / "passes.csv").read_bytes() == (whole / "passes.csv").read_bytes()
    del meta["versions"]  # a run made by an earlier eea records none: nothing to say
    (short / "run.json").write_text(json.dumps(meta))
    assert main(["resume", str(short), "--passes", "3", "--quiet"]) == 0
    assert capsys.readouterr().err == ""
