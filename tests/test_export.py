"""eea export: the estimated simulator as MJCF that plain MuJoCo runs exactly as eea did."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from eea.cli import main
from eea.outputs.export import lags_of, run_controller
from eea.robot.quadruped import BODY_NAMES
from eea.rollout import load_error
from eea.runs.store import load_pass
from tests.helpers import tiny_run

TINY = (
    "[run]\npasses = 3\nseed = 4\nthreads = 1\n[exploration]\npopulation = 8\n"
    "generations = 2\nsteps = 150\n[estimation]\npopulation = 8\ngenerations = 2\n"
)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return tiny_run(tmp_path_factory.mktemp("export"), TINY)


@pytest.mark.parametrize("p", [1, 2])
def test_export_round_trip_retraces_the_runs_simulated_twin(run, tmp_path, p):
    path = tmp_path / "estimated.xml"
    assert main(["export", str(run), "--pass", str(p), "--out", str(path)]) == 0
    model = mujoco.MjModel.from_xml_path(str(path))
    estimate, following = load_pass(run, p), load_pass(run, p + 1)
    ids = [model.body(n).id for n in BODY_NAMES]
    np.testing.assert_array_equal(model.body_mass[ids], following["simulator_masses"])
    lags, substeps = lags_of(model)
    np.testing.assert_array_equal(lags, estimate["lags"])
    # pass p + 1 explored in pass p's estimate: its controller, stepped by plain MuJoCo in
    # the exported file, retraces the run's own twin bit for bit
    com = run_controller(model, following["controller"], lags, 150, substeps)
    if load_error():  # the NumPy engine's tanh is not libm's: equal to rounding only
        np.testing.assert_allclose(com, following["sim_com"], atol=1e-6)
    else:
        np.testing.assert_array_equal(com, following["sim_com"])
    text = path.read_text()
    assert f"after pass {p} of run" in text and "[estimation]" in text


def test_export_defaults_to_the_last_pass_and_refuses_bad_input(run, tmp_path, capsys):
    path = tmp_path / "last.xml"
    assert main(["export", str(run), "--out", str(path)]) == 0
    assert "pass 3's estimated simulator" in capsys.readouterr().err
    model = mujoco.MjModel.from_xml_path(str(path))
    np.testing.assert_array_equal(lags_of(model)[0], load_pass(run, 3)["lags"])
    for args, message in (
        (["--pass", "4", "--out", str(path)], "--pass must be in [1, 3]"),
        (["--out", str(tmp_path / "missing" / "x.xml")], "does not exist"),
        (["--out", str(tmp_path)], "is a directory"),
    ):
        assert main(["export", str(run), *args]) == 2
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1
