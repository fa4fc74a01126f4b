"""A run in its directory: start it, checkpoint every pass, resume it after any stop.

Files of a run directory beyond those of `eea.runs.store`: ``run.json`` (what ran it: eea
version, engine, target), ``checkpoint.json`` (`eea.runs.checkpoint`) and ``trials/``
(`eea.runs.ledger`). Each pass writes, in this order: its target trial (before the
estimation uses it), ``pass_NNN.npz``, ``passes.csv``, ``checkpoint.json``. A run killed
anywhere resumes at the first pass not checkpointed; what that pass recomputes is
deterministic, and its target trial comes from the ledger if it was made, so the finished
run is bit-identical to one never interrupted.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from eea.config import Config, config_toml, load_recorded, recorded_with
from eea.config.toml_io import read_toml
from eea.cycle.algorithm import run_cycle
from eea.cycle.problem import Problem
from eea.cycle.record import PassRecord, Progress
from eea.cycle.state import CycleState
from eea.cycle.trial import Target
from eea.errors import ConfigError, EeaError, RunDirError
from eea.robot.model import Robot
from eea.rollout import Engine
from eea.runs.checkpoint import read_checkpoint, resume_state, write_checkpoint
from eea.runs.events import stuck_sensors
from eea.runs.ledger import Ledger, LedgeredTarget
from eea.runs.lock import locked
from eea.runs.pinned import file_changed, pin_robot, run_robot
from eea.runs.store import (
    atomic_write,
    fault,
    pass_columns,
    prepare_run_dir,
    remove_partial_writes,
    trials_through,
)
from eea.runs.target_noise import draw_noise
from eea.runs.target_program import CommandTarget, check_command
from eea.runs.targets import SimulatedTarget, TargetSpec, check_in_prior, parse_target
from eea.runs.writer import RunWriter
from eea.version import __version__, environment

RUN_META = "run.json"


@dataclass(frozen=True)
class TargetChoice:
    """Which target a run uses: a simulated hidden robot, or a program.

    Attributes:
        spec: the simulated target's hidden values, or None.
        command: the target program's command line, or None.
    """

    spec: TargetSpec | None = None
    command: str | None = None

    def describe(self) -> dict[str, Any]:
        """What run.json records of it (never the hidden values)."""
        if self.command is not None:
            return {"kind": "command", "command": self.command}
        assert self.spec is not None
        return {"kind": "simulated", "source": self.spec.name}

    def make(self, problem: Problem, engine: Engine) -> Target:
        """The target object."""
        robot = problem.robot
        if self.command is not None:
            t = problem.config.trial
            return CommandTarget(
                self.command, t.timeout_s, t.retries, robot.shape, robot.wiring, robot.model.nq
            )
        assert self.spec is not None
        return SimulatedTarget(robot, self.spec, engine)


def checked_problem(
    config: Config, choice: TargetChoice | None = None, robot: Robot | None = None
) -> Problem:
    """The configuration resolved on its robot, with the target checked against it.

    Args:
        config: the configuration.
        choice: the target, checked against the robot where it is simulated.
        robot: the robot (None: the one the configuration describes).

    Raises:
        ConfigError: one line, for a robot, an unknown or a simulated target that does
            not fit (nothing has been written yet).
    """
    problem = Problem.build(config, robot)
    if choice is not None and choice.spec is not None:
        target = choice.spec.simulator(problem.robot)  # raises ConfigError naming the field
        check_in_prior(choice.spec, problem.robot, problem.space)
        choice.spec.robot_of(problem.robot)  # its undeclared changes, named in the model
        if choice.spec.events:  # and its events, every one as it happens
            last = max(e.after for e in choice.spec.events) + 1
            choice.spec.simulator(problem.robot, last)
            stuck_sensors(problem.robot, list(choice.spec.events), f"target {choice.spec.name!r}")
        if choice.spec.noise is not None:
            draw_noise(choice.spec.noise, problem.robot, target, 1, 1)  # the same for noise
    return problem


def physics(robot: Robot) -> dict[str, float | int]:
    """The physics a run uses, as run.json records it: timestep, substeps, control step."""
    timestep = float(robot.model.opt.timestep)
    substeps = robot.spec.substeps
    return {"timestep": timestep, "substeps": substeps, "control_step": timestep * substeps}


PassFn = Callable[[PassRecord], None]


def _faulty(progress: Callable[[Progress], None] | None) -> Callable[[Progress], None]:
    def report(p: Progress) -> None:
        if progress is not None:
            progress(p)
        fault(f"{p.phase}:{p.pass_index}:{p.generation}")

    return report


def _drive(
    out: Path,
    problem: Problem,
    engine: Engine,
    target: LedgeredTarget,
    writer: RunWriter,
    start: CycleState,
    progress: Callable[[Progress], None] | None,
    on_pass: PassFn | None,
) -> CycleState:
    state = start
    cycle = run_cycle(problem, engine, target, _faulty(progress), start)
    for record, state in cycle:
        writer.add_pass(record)
        write_checkpoint(out, state, engine.name)
        fault(f"written:{record.index}")
        if on_pass is not None:
            on_pass(record)
    return state


def start_run(
    out_arg: str,
    config: Config,
    choice: TargetChoice,
    engine: Engine,
    progress: Callable[[Progress], None] | None = None,
    on_pass: PassFn | None = None,
    on_start: Callable[[Problem], None] | None = None,
) -> Path:
    """Create a run directory and run the cycle in it.

    ``on_start`` is told the resolved problem before anything is written (its notes, its
    robot's start).

    Raises:
        RunDirError: if the directory cannot be used.
        LockedError: if another process writes into it.
        WriteError: if the machine fails a write (everything so far is kept).
        EeaError: if a target trial fails (everything so far is kept; resume later).
    """
    problem = checked_problem(config, choice)
    if on_start is not None:
        on_start(problem)
    out = prepare_run_dir(out_arg)
    with locked(out, "run directory"):
        prepare_run_dir(out_arg)  # another writer may have started it meanwhile
        _start(out, problem, config, choice, engine, progress, on_pass)
    return out


def _columns(problem: Problem) -> tuple[str, ...]:
    """passes.csv's columns for a run: its unknowns', and each check's where it is on."""
    config = problem.config
    change = config.trial.change_check != "off"
    misfit = config.estimation.misfit_check != "off"
    return pass_columns(problem.space.names, change, misfit, config.exploration.hedge != "off")


def _start(
    out: Path,
    problem: Problem,
    config: Config,
    choice: TargetChoice,
    engine: Engine,
    progress: Callable[[Progress], None] | None,
    on_pass: PassFn | None,
) -> None:
    writer = RunWriter(out, columns=_columns(problem))
    writer.write_text("config.toml", config_toml(config))
    if choice.spec is not None:
        writer.write_text("truth.toml", choice.spec.to_toml())
    meta = {"format": 1, "eea": __version__, "engine": engine.name, "target": choice.describe()}
    meta["versions"] = environment()
    meta["robot"] = pin_robot(out, problem.robot)
    meta["physics"] = physics(problem.robot)
    atomic_write(out / RUN_META, json.dumps(meta, indent=1).encode())
    writer.begin()
    write_checkpoint(out, CycleState(), engine.name)
    target = LedgeredTarget(choice.make(problem, engine), Ledger(out, problem.robot.forward))
    _drive(out, problem, engine, target, writer, CycleState(), progress, on_pass)


@dataclass(frozen=True)
class ResumeInfo:
    """What a resumed run found.

    Attributes:
        passes_done: passes already finished when it resumed.
        trials_in_ledger: target trials found in the ledger.
        cleaned: temporary files of interrupted writes that were removed.
        engine: the engine the run uses.
        config: the run's configuration.
        changed: each library (or Python) whose version differs from the one the run was
            started with: (recorded, now); empty for a run whose run.json records none.
        model_changed: whether the robot file the configuration names no longer builds the
            robot the run is pinned to (the run goes on with its copy, `eea.runs.pinned`).
    """

    passes_done: int
    trials_in_ledger: int
    cleaned: list[str]
    engine: str
    config: Config
    changed: dict[str, tuple[str, str]] = dataclasses.field(default_factory=dict)
    model_changed: bool = False


def read_run(out: Path) -> tuple[Config, dict[str, Any], dict[str, Any]]:
    """A run directory's configuration, run.json and verified checkpoint.

    Raises:
        RunDirError, CheckpointError: if the directory is not a resumable run.
    """
    if not out.is_dir():
        raise RunDirError(f"run directory {str(out)!r} does not exist")
    doc = read_checkpoint(out)
    try:
        meta = json.loads((out / RUN_META).read_text())
        if meta.get("format") != 1 or "target" not in meta or "engine" not in meta:
            raise ValueError("unknown format")
    except (OSError, ValueError) as err:
        raise RunDirError(f"{str(out / RUN_META)!r} is missing or damaged ({err})") from None
    return load_recorded(out / "config.toml", meta.get("eea")), meta, doc


def run_config(out: Path) -> Config:
    """A run's configuration as recorded, with the defaults of the eea that made it.

    For reading a run (a report, a replication, its sensitivity); `read_run` also verifies
    the checkpoint.
    """
    try:
        version = json.loads((out / RUN_META).read_text()).get("eea")
    except (OSError, ValueError, AttributeError):
        version = None
    return load_recorded(out / "config.toml", version)


def resume_run(
    out: Path,
    make_engine: Callable[[str, int], Engine],
    threads: int | None = None,
    engine_name: str | None = None,
    target_cmd: str | None = None,
    progress: Callable[[Progress], None] | None = None,
    on_pass: PassFn | None = None,
    on_resume: Callable[[ResumeInfo], None] | None = None,
    passes: int | None = None,
) -> CycleState:
    """Continue a stopped run where its checkpoint says it stands.

    Args:
        out: the run directory.
        make_engine: makes an engine from a name and a thread count.
        threads: overrides the run's thread count (results do not depend on it).
        engine_name: overrides the engine the run used (results then differ by rounding).
        target_cmd: overrides the target program's command line (same robot, new path).
        progress: called after every generation.
        on_pass: called after every pass written.
        on_resume: told what was found before the run goes on.
        passes: the run's passes from now on (None: as recorded): more extends a finished
            run, whose first passes stay as they are (every pass draws from its own
            generators, so the result is the run that had asked for this many from the
            start); config.toml is rewritten to say so.

    Raises:
        RunDirError, CheckpointError, LedgerError: for a directory that cannot be resumed.
        LockedError: if another process writes into it.
        WriteError: if the machine fails a write (everything so far is kept).
        EeaError: if a target trial fails.
    """
    if not out.is_dir():
        raise RunDirError(f"run directory {str(out)!r} does not exist")
    with locked(out, "run directory"):
        return _resume(
            out, make_engine, threads, engine_name, target_cmd, progress, on_pass, on_resume, passes
        )


def _extended(out: Path, config: Config, doc: dict[str, Any], passes: int) -> Config:
    """The run's configuration with ``passes`` passes, recorded in its config.toml.

    Raises:
        ConfigError: for fewer passes than are done, an early-stopped run, or a bad count.
    """
    if passes == config.run.passes:
        return config
    done = int(doc["passes_done"])
    if passes < done:
        raise ConfigError(f"--passes must be >= {done}, the passes this run has done; got {passes}")
    if doc.get("finished"):
        raise ConfigError(
            f"--passes: this run stopped early after pass {done} ([run] transfer_tolerance, "
            "stall_passes or misfit_stop), so it cannot be extended"
        )
    try:
        extended = config.replace("run", passes=passes)
    except ConfigError:
        raise ConfigError(f"--passes must be an integer in [1, 9999], got {passes!r}") from None
    text = recorded_with(out / "config.toml", "run", passes=passes)
    atomic_write(out / "config.toml", text.encode())
    return extended


def _resume(
    out: Path,
    make_engine: Callable[[str, int], Engine],
    threads: int | None,
    engine_name: str | None,
    target_cmd: str | None,
    progress: Callable[[Progress], None] | None,
    on_pass: PassFn | None,
    on_resume: Callable[[ResumeInfo], None] | None,
    passes: int | None = None,
) -> CycleState:
    config, meta, doc = read_run(out)
    if target_cmd is not None and meta["target"].get("kind") != "command":
        raise EeaError(
            "--target-cmd: this run's target is simulated (truth.toml), not a program; "
            "resume it without --target-cmd"
        )
    if target_cmd is not None:
        check_command(target_cmd)
    if passes is not None:
        config = _extended(out, config, doc, passes)
    cleaned = remove_partial_writes(out)
    if threads is not None:
        config = config.replace("run", threads=threads)
    name = engine_name or meta["engine"]
    engine = make_engine(name, config.run.threads)  # raises where that engine is unavailable
    described = meta["target"]
    if described.get("kind") == "simulated":
        spec = parse_target(
            read_toml(out / "truth.toml", "target"),
            str(out / "truth.toml"),
            config.estimation.max_lag,
        )
        choice = TargetChoice(spec=spec)
    else:
        choice = TargetChoice(command=target_cmd or described["command"])
    problem = checked_problem(config, choice, run_robot(out, config, meta))
    state = resume_state(out, doc)
    ledger = Ledger(out, problem.robot.forward)
    used = trials_through(out, state.passes_done)
    target = LedgeredTarget(choice.make(problem, engine), ledger, used=used)
    state = dataclasses.replace(state, recordings=tuple(target.recordings()))
    if on_resume is not None:
        now, recorded = environment(), meta.get("versions") or {}
        changed = {k: (v, now[k]) for k, v in recorded.items() if k in now and v != now[k]}
        moved = file_changed(out, config, meta)
        info = ResumeInfo(
            state.passes_done, ledger.count(), cleaned, engine.name, config, changed, moved
        )
        on_resume(info)
    writer = RunWriter(out, state.passes_done, _columns(problem))
    return _drive(out, problem, engine, target, writer, state, progress, on_pass)
