"""The eea command: outputs, the run directory, determinism, refusals without tracebacks."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import mujoco
import numpy as np
import pytest

from eea.cli import main
from eea.config import Config, from_dict
from eea.cycle.problem import Problem
from eea.runs.store import PASS_ARRAYS, PASS_COLUMNS, load_pass, read_passes
from tests.helpers import eea

TINY = """
[run]
passes = 2
seed = 3
threads = 1
[exploration]
population = 8
generations = 2
steps = 60
[estimation]
population = 8
generations = 2
"""


@pytest.fixture
def tiny_file(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


def test_config_prints_the_complete_defaults(capsys):
    assert main(["config"]) == 0
    assert from_dict(tomllib.loads(capsys.readouterr().out)) == Config()


def test_model_prints_loadable_mjcf(capsys):
    assert main(["model"]) == 0
    model = mujoco.MjModel.from_xml_string(capsys.readouterr().out)
    assert model.nu == 8 and model.nbody == 10 and model.nkey == 1


def test_run_writes_every_file(tmp_path, tiny_file):
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--config", str(tiny_file), "--quiet"]) == 0
    names = {p.name for p in out.iterdir()}
    assert names == {
        "config.toml",
        "truth.toml",
        "passes.csv",
        "pass_001.npz",
        "pass_002.npz",
        "run.json",
        "robot.xml",
        "checkpoint.json",
        "trials",
    }
    assert {p.name for p in (out / "trials").iterdir()} == {"trial_001.npz", "trial_002.npz"}
    meta = json.loads((out / "run.json").read_text())
    assert meta["physics"] == {"timestep": 0.01, "substeps": 1, "control_step": 0.01}
    rows = read_passes(out)
    assert len(rows) == 2 and tuple(rows[0]) == PASS_COLUMNS
    assert [r["target_trials"] for r in rows] == [1, 2]
    assert rows[0]["exploration_evaluations"] == 8 + 4
    # the default multistart search: at most 1.5 times the GA's 8 + 4 evaluations (so
    # small a budget leaves some moves out), each running every trial so far
    assert 12 <= rows[1]["estimation_evaluations"] <= 18
    assert rows[1]["estimation_rollouts"] == rows[1]["estimation_evaluations"] * 2
    arrays = load_pass(out, 2)
    assert set(arrays) == set(PASS_ARRAYS) - {"trial_values", "simulator_fields"}  # optional
    assert arrays["controller"].shape == (68,) and arrays["estimate"].shape == (17,)
    assert arrays["target_sensors"].shape == (60, 8) and arrays["target_com"].shape == (61, 3)
    assert arrays["sim_com"].shape == (61, 3)
    for i, row in enumerate(rows, start=1):
        a = load_pass(out, i)
        assert row["sim_distance"] == a["sim_com"][-1, 0] - a["sim_com"][0, 0]
        assert row["target_distance"] == a["target_com"][-1, 0] - a["target_com"][0, 0]
        np.testing.assert_array_equal(a["lags"], [row[f"lag_{j}"] for j in range(1, 9)])
    # pass 2 explored in the simulator estimated by pass 1
    first = load_pass(out, 1)
    np.testing.assert_array_equal(arrays["simulator_lags"], first["lags"])
    np.testing.assert_allclose(
        arrays["simulator_masses"], first["mass_increases"] + np.array([5.0] + [1.0] * 8), rtol=0
    )
    truth = tomllib.loads((out / "truth.toml").read_text())["target"]
    assert truth["lags"] == [15, 7, 19, 4, 10, 5, 18, 16]
    resolved = from_dict(tomllib.loads((out / "config.toml").read_text()))
    assert resolved.exploration.population == 8 and resolved.run.seed == 3


def _run_arrays(out):
    rows = (out / "passes.csv").read_bytes()
    arrays = {i: load_pass(out, i) for i in (1, 2)}
    return rows, arrays


def test_same_seed_same_results_whatever_the_threads(tmp_path, tiny_file):
    outs = [tmp_path / name for name in ("a", "b", "c")]
    for out, threads in zip(outs, ("1", "1", "2")):
        args = ["run", "--out", str(out), "--config", str(tiny_file), "--threads", threads]
        assert main([*args, "--quiet"]) == 0
    rows_a, arrays_a = _run_arrays(outs[0])
    for out in outs[1:]:
        rows, arrays = _run_arrays(out)
        assert rows == rows_a
        for i in arrays:
            for k in arrays[i]:
                np.testing.assert_array_equal(arrays[i][k], arrays_a[i][k])
    other = tmp_path / "d"
    assert (
        main(["run", "--out", str(other), "--config", str(tiny_file), "--seed", "4", "--quiet"])
        == 0
    )
    assert (other / "passes.csv").read_bytes() != rows_a


def test_sim_distance_is_the_explorations_fitness(robot, engine, tiny_config):
    from eea.cycle.algorithm import run_cycle
    from eea.runs.targets import SimulatedTarget, load_target

    config = tiny_config(exploration={"ensemble": 1})  # the paper's: one simulator
    target = SimulatedTarget(robot, load_target("paper"), engine)
    for record, _ in run_cycle(Problem.build(config, robot), engine, target):
        assert record.sim_distance == record.exploration.fitness  # deterministic, batch-free
        assert record.target_trials == record.index


def test_progress_lines_unless_quiet(tmp_path, tiny_file, capsys):
    main(["run", "--out", str(tmp_path / "a"), "--config", str(tiny_file)])
    err = capsys.readouterr().err
    assert "pass   1/2" in err and "pass   2/2" in err and "lags T1=" in err
    main(["run", "--out", str(tmp_path / "b"), "--config", str(tiny_file), "--quiet"])
    assert capsys.readouterr().err == ""


def test_run_refuses_a_directory_that_holds_a_run(tmp_path, tiny_file):
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--config", str(tiny_file), "--quiet"]) == 0
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    result = eea("run", "--out", str(out), "--config", str(tiny_file))
    assert result.returncode == 2
    assert "already holds a run" in result.stderr and "eea resume" in result.stderr
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before  # untouched


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--target", "nowhere"], "neither a built-in target"),
        (["--passes", "0"], "[run] passes must be in [1,"),
        (["--config", "/nonexistent/c.toml"], "cannot read config file"),
    ],
)
def test_bad_input_is_one_line_without_traceback(tmp_path, args, message):
    result = eea("run", "--out", str(tmp_path / "x"), *args)
    assert result.returncode == 2
    assert message in result.stderr
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()  # nothing created for a refused run


def test_bad_config_file_and_unusable_out(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[ga]\nmutation_rate = 2\n")
    result = eea("run", "--out", str(tmp_path / "x"), "--config", str(bad))
    assert result.returncode == 2 and "[ga] mutation_rate must be in [0, 1]" in result.stderr
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    result = eea("run", "--out", str(blocker / "run"))
    assert result.returncode == 2 and "cannot be created" in result.stderr
    assert "Traceback" not in result.stderr
    result = eea("run", "--out", str(blocker))
    assert result.returncode == 2 and "is not a directory" in result.stderr


def test_bench_measures_against_the_ceiling(robot, engine):
    from eea.study.bench import format_rows, measure

    (row,) = measure(robot, [engine], "estimation", batch=20, steps=20, threads=1, repeats=1)
    assert row.engine_steps_per_s > 0 and row.ceiling_steps_per_s > 0
    assert f"| {engine.name} | estimation | 1 | 20 x 20 |" in format_rows([row])


@pytest.mark.parametrize("case", ["exploration", "ensemble", "estimation"])
def test_the_ceiling_replays_the_same_physics(robot, engine, case):
    """mujoco.rollout, open loop, with the engine's motor commands retraces its COM path."""
    import mujoco
    from mujoco import rollout as mj_rollout

    from eea.robot.quadruped import ANGLE_SCALE
    from eea.robot.simparams import apply_to_model
    from eea.study.bench import ENSEMBLE_K, _initial_state, workload

    batch, steps = 2 * ENSEMBLE_K, 60
    params, controllers = workload(robot, case, batch)
    if case == "ensemble":  # genome-major: each controller in the same K simulators
        assert np.array_equal(controllers[0], controllers[ENSEMBLE_K - 1])
        assert np.array_equal(params.masses[:ENSEMBLE_K], params.masses[ENSEMBLE_K:])
    closed = engine.rollout(robot, params, controllers, steps)
    models = [apply_to_model(robot, m) for m in params.masses]
    state0 = np.tile(_initial_state(robot.model), (batch, 1))
    state, _ = mj_rollout.rollout(
        models, mujoco.MjData(robot.model), state0, closed.motors * ANGLE_SCALE
    )
    nq = robot.model.nq
    for b in (0, batch - 1):
        model, data = models[b], mujoco.MjData(models[b])
        for t in (steps // 2, steps - 1):
            data.qpos[:] = state[b, t, 1 : 1 + nq]  # state = (time, qpos, qvel, ...)
            mujoco.mj_kinematics(model, data)
            mass = model.body_mass[robot.body_ids]
            com = (mass[:, None] * data.xipos[robot.body_ids]).sum(0) / mass.sum()
            np.testing.assert_allclose(com, closed.com[b, t + 1], atol=1e-9)


def test_bench_refuses_bad_threads():
    result = eea("bench", "--threads", "two")
    assert result.returncode == 2 and "--threads" in result.stderr


def test_the_api_example_runs():
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "examples/api.py"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 3 and lines[0].startswith("pass 1: sim ")


@pytest.mark.slow
def test_the_readmes_first_run_shows_the_gap_closing(tmp_path):
    # The quick start's command (examples/quick.toml, its own seed) for its first 2 passes
    # of 5 (the same passes: each pass's generators come from the seed and the pass), so
    # that the suite stays short: the gap the README shows has closed by then. Pass 2 has
    # every lag exact, the masses within 0.3 kg and the target walking >= 0.7 of the
    # simulation, and the run ends with the summary that says so.
    out = tmp_path / "demo"
    quick = str(Path(__file__).resolve().parents[1] / "examples" / "quick.toml")
    done = eea("run", "--config", quick, "--target", "paper", "--out", str(out), "--passes", "2")
    assert done.returncode == 0, done.stderr
    last = read_passes(out)[-1]
    truth = [1.5, 1.4, 1.0, 2.0, 1.7, 0.9, 1.8, 1.7, 1.4], [15, 7, 19, 4, 10, 5, 18, 16]
    assert [int(last[f"lag_{j}"]) for j in range(1, 9)] == truth[1]
    error = sum(abs(last[f"mass_increase_{b}"] - t) for b, t in enumerate(truth[0], 1)) / 9
    assert error <= 0.3
    assert last["target_distance"] >= 0.7 * last["sim_distance"] > 0
    assert "lags 8 of 8 exact" in done.stderr and "champion: pass" in done.stderr
