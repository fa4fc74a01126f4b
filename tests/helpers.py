"""Helpers shared by the tests."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path


def eea(
    *args: str, env: dict | None = None, stdin: str | None = None, timeout: float | None = None
) -> subprocess.CompletedProcess:
    """Run the ``eea`` command in a real subprocess (``python -m eea``).

    No time limit by default: no test may depend on how busy the machine is.
    """
    return subprocess.run(
        [sys.executable, "-m", "eea", *args],
        capture_output=True,
        text=True,
        input=stdin,
        timeout=timeout,
        env={**os.environ, **(env or {})},
    )


def killed_run(point: str, *args: str) -> None:
    """``eea run ARGS`` killed by SIGKILL at fault-injection point ``point``."""
    import signal

    done = eea("run", *args, "--quiet", env={"EEA_FAULT": point})
    assert done.returncode == -signal.SIGKILL, done.stderr


def tiny_run(root, config_text: str, name: str = "run"):
    """A finished run in ``root/name`` made in-process from a configuration's text."""
    from eea.cli import main

    (root / f"{name}.toml").write_text(config_text)
    out = root / name
    assert main(["run", "--out", str(out), "--config", str(root / f"{name}.toml"), "--quiet"]) == 0
    return out


def target_run(root, config_text: str, target: dict, name: str = "target") -> tuple:
    """A finished run in ``root/r`` of a configuration's text against a target table
    (``[target]``'s keys: parameters, model, ...), made in-process.

    Returns:
        (the run directory, the ``--config`` and ``--target`` arguments it was made with).
    """
    from eea.cli import main
    from eea.runs.targets import parse_target

    spec = parse_target({"target": target}, name)
    (root / "t.toml").write_text(spec.to_toml())
    (root / "c.toml").write_text(config_text)
    out = root / "r"
    args = ["--config", str(root / "c.toml"), "--target", str(root / "t.toml")]
    assert main(["run", "--out", str(out), *args, "--quiet"]) == 0
    return out, args


def resumes_bit_for_bit(
    root, config_text: str, finished, cuts=("written:1", "written:2"), args=None
) -> None:
    """``eea run`` of a configuration's text (or of ``args``, the run's own arguments),
    killed at each fault point of ``cuts`` and resumed, writes the passes.csv of the
    ``finished`` run byte for byte."""
    from eea.cli import main

    if args is None:
        config = root / "resumed.toml"
        config.write_text(config_text)
        args = ["--config", str(config)]
    for cut in cuts:
        half = root / cut.replace(":", "_")
        killed_run(cut, "--out", str(half), *args)
        assert main(["resume", str(half), "--quiet"]) == 0
        assert (half / "passes.csv").read_bytes() == (finished / "passes.csv").read_bytes()


def after_one_trial(problem, engine, target, estimate) -> list:
    """The cycle's (record, state) pairs after one random trial on ``target``, the next
    estimation seeded with ``estimate`` (p,) (the search keeps a seed that fits exactly)."""
    import numpy as np

    from eea.cycle.algorithm import run_cycle
    from eea.cycle.state import CycleState

    weights = problem.robot.shape.weights
    first = target.trial(np.random.default_rng(0).uniform(-1, 1, weights), 60)
    start = CycleState(passes_done=1, recordings=(first,), best_estimate=estimate)
    return list(run_cycle(problem, engine, target, start=start))


DAMAGE_MASSES = {"masses": [5.5] + [1.2] * 8, "lags": [1, 0, 2, 0, 0, 1, 0, 0]}
"""The quadruped target whose trials the diagnosis tests break mid-run."""


def damaged_trials(
    event: dict, n: int = 2, steps: int = 120, config=None, truth: dict | None = None
) -> tuple:
    """The quadruped's problem, the truth of `DAMAGE_MASSES` (p,), its 2 trials before
    ``event`` (after trial 2) and ``n`` after it, of random controllers, ``steps`` long.

    ``config`` (default: eea's) and ``truth`` (the target's table, default
    `DAMAGE_MASSES`) replace the quadruped's unknowns and its truth."""
    import numpy as np

    from eea.config import Config
    from eea.cycle.problem import Problem
    from eea.rollout import make_engine
    from eea.runs.targets import SimulatedTarget, parse_target

    problem = Problem.build(config or Config())
    table = {**(DAMAGE_MASSES if truth is None else truth), "events": [{**event, "after_trial": 2}]}
    spec = parse_target({"target": table}, "t")
    target = SimulatedTarget(problem.robot, spec, make_engine("auto", 1))
    rng = np.random.default_rng(5)
    weights = problem.robot.shape.weights
    trials = [target.trial(rng.uniform(-1, 1, weights), steps) for _ in range(2 + n)]
    return problem, spec.truth(problem.robot, problem.space), trials[:2], trials[2:]


def refused_config(root, capsys, config_text: str) -> str:
    """``eea config`` on a configuration's text: refused, in one line; that line."""
    from eea.cli import main

    (root / "refused.toml").write_text(config_text)
    assert main(["config", "--config", str(root / "refused.toml")]) != 0
    err = capsys.readouterr().err.strip()
    assert err and "\n" not in err and "Traceback" not in err
    return err


def one_hypothesis(evaluate, space, budget: int, keep: int, rng, start=None) -> tuple:
    """The multistart search's moves (`eea.search.alternating.alternate`) on one hypothesis
    over a whole budget, from ``start`` (n,) or the middle of every range: eea 0.4-0.5's
    estimator, retired in 0.19, which the multistart search is measured against.

    Returns:
        (genomes, fitness, evaluations, unstable): the best ``keep`` genomes evaluated.
    """
    import numpy as np

    from eea.search.alternating import FIRST_STEP_SIZE, STEP_SIZE, PassSearch, alternate, snap
    from eea.search.ga import rank

    x = np.zeros(space.n_genes) if start is None else np.clip(np.asarray(start, float), -1, 1)
    seeds = rng.integers(0, 2**31 - 1, size=2)
    run = PassSearch(evaluate, snap(space, x), budget)
    alternate(run, space, FIRST_STEP_SIZE if start is None else STEP_SIZE, tuple(map(int, seeds)))
    genomes, fitness = np.concatenate(run.genomes), np.concatenate(run.fitness)
    order = rank(fitness)[:keep]
    return genomes[order], fitness[order], run.spent, run.unstable


def parameters_toml(tables: list[dict]) -> str:
    """``[[estimation.parameters]]`` tables of a configuration's text, one per dict."""
    import json

    return "".join(
        "[[estimation.parameters]]\n" + "".join(f"{k} = {json.dumps(v)}\n" for k, v in t.items())
        for t in tables
    )


def toy_space(masses: int = 3, lags: int = 2, max_lag: float = 20.0):
    """An estimation space of ``masses`` masses (0-3 kg added, ``b0``...) and ``lags``
    lags (0-``max_lag`` steps, ``s0``...) on no robot: for searches on made-up fitnesses."""
    import numpy as np

    from eea.robot.parameters import Parameter
    from eea.robot.simparams import EstimationSpace

    params = tuple(Parameter("body_mass", f"b{i}", 0.0, 3.0, str(i)) for i in range(masses))
    params += tuple(Parameter("sensor_lag", f"s{i}", 0.0, max_lag, str(i)) for i in range(lags))
    fields = tuple(p.field for p in params[:masses])
    return EstimationSpace(params, tuple(f"s{i}" for i in range(lags)), np.zeros(masses), fields)


def experiment(script: str):
    """examples/experiments/SCRIPT.py as a module (the experiments are scripts, not a package)."""
    path = Path(__file__).resolve().parents[1] / "examples" / "experiments" / f"{script}.py"
    spec = importlib.util.spec_from_file_location(f"{script}_experiment", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
