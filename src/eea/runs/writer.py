"""A pass as the run directory keeps it: its passes.csv row, its arrays, and the writer.

`RunWriter` stores each finished pass (its pass_NNN.npz first, then its passes.csv row,
each file replaced atomically: `eea.runs.store`); `pass_simulator` reads back the
simulator a pass explored in.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from eea.cycle.additions import text
from eea.cycle.record import PassRecord
from eea.errors import RunDirError
from eea.robot.parameters import Field
from eea.robot.simparams import EstimationSpace, SimParams
from eea.runs.store import (
    CHANGE_COLUMNS,
    HEDGE_COLUMNS,
    MISFIT_COLUMNS,
    PASS_COLUMNS,
    RETIRED_COLUMNS,
    atomic_write,
    format_value,
    write_pass_npz,
    write_passes_csv,
)


def pass_row(record: PassRecord) -> dict[str, object]:
    """One passes.csv row for a pass."""
    exp, est = record.exploration, record.estimation
    row: dict[str, object] = {
        **RETIRED_COLUMNS,
        "pass": record.index,
        "target_trials": record.target_trials,
        "sim_evaluations": exp.evaluations + est.evaluations,
        "exploration_evaluations": exp.evaluations,
        "estimation_evaluations": est.evaluations,
        "estimation_rollouts": est.rollouts,
        "sim_distance": record.sim_distance,
        "target_distance": record.target_distance,
        "target_fell": record.target_fell,
        "best_target_distance": record.best_target_distance,
        "best_pass": record.best_pass,
        "best_target_sd": record.best_target_sd,
        "best_target_trials": record.best_target_trials,
        "predicted_distance": record.predicted_distance,
        "predicted_sd": record.predicted_sd,
        "estimation_fitness": est.fitness,
        "repeat_fitness": record.repeat_fitness,
        "estimate_status": record.estimate_status,
        "unstable_exploration": exp.unstable,
        "unstable_estimation": est.unstable,
        "change_score": record.change_score,
        "change_detected": int(record.change_detected),
        "change_since": record.change_since,
        "champion_trial": record.champion_trial,
        "change_diagnosis": ""
        if record.change_diagnosis is None
        else record.change_diagnosis.text(),
        "misfit_searches": " ".join(f"{f:.9f}" for f in record.misfit_searches),
        "added": text(record.added),
        "explored_from": record.explored_from,
    }
    for name, value, integer in zip(record.names, record.parameters, record.integer):
        row[name] = int(value) if integer else float(value)
    row["spread_evaluations"] = record.spread_evaluations
    n = len(record.names)
    spreads = record.spreads if record.spreads is not None else np.full(n, np.nan)
    row.update({f"{name}_sd": float(v) for name, v in zip(record.names, spreads)})
    return row


def pass_arrays(record: PassRecord) -> dict[str, np.ndarray]:
    """The arrays of pass_NNN.npz for a pass."""
    arrays = {
        "controller": record.controller,
        "estimate": record.estimation.genome,
        "parameters": record.parameters,
        "mass_increases": record.increases,
        "lags": record.lags,
        "simulator_values": record.simulator.values[0],
        "simulator_masses": record.simulator.values[0, record.simulator.mass_columns()],
        "simulator_lags": record.simulator.lags[0],
        "target_sensors": record.recording.sensors,
        "sim_sensors": record.sim.sensors[0],
        "sim_com": record.sim.com[0],
        "top_estimates": record.top_estimates,
        "estimation_population": record.estimation.population,
    }
    if record.recording.com is not None:
        arrays["target_com"] = record.recording.com
    if record.estimation.trial_values is not None:
        arrays["trial_values"] = record.estimation.trial_values
    sim = record.simulator
    if sim.fields is not None and sim.values.shape[1] != int((~record.integer).sum()):
        arrays["simulator_fields"] = np.array([f"{f.kind}:{f.name}" for f in sim.fields])
    return {k: np.asarray(v) for k, v in arrays.items()}


def pass_simulator(arrays: dict[str, np.ndarray], space: EstimationSpace) -> SimParams:
    """The simulator a pass's controller was evolved in (batch 1), from the pass's arrays.

    Its field table is the estimation's (a run written before eea 0.3 stored the masses
    alone, with the robot's mass table), or the one the pass names in
    ``simulator_fields`` (a pass that explored in a diagnosed change no unknown expresses,
    `eea.cycle.diagnosis.damaged_exploration`).
    """
    if "simulator_fields" in arrays:
        named = tuple(Field(*str(f).split(":", 1)) for f in arrays["simulator_fields"])
        return SimParams(arrays["simulator_values"][None], arrays["simulator_lags"][None], named)
    if "simulator_values" in arrays:
        values, fields = arrays["simulator_values"], space.fields
    else:
        values, fields = arrays["simulator_masses"], None
    return SimParams(values[None], arrays["simulator_lags"][None], fields)


class RunWriter:
    """Writes a run's files as its passes finish.

    Args:
        out: a directory from `prepare_run_dir`.
        passes_done: passes already in its passes.csv (a resumed run keeps those rows
            exactly as written, and the columns it was started with: a run begun by an
            earlier eea, before some column existed, goes on without that column).
    """

    def __init__(
        self, out: Path, passes_done: int = 0, columns: tuple[str, ...] = PASS_COLUMNS
    ) -> None:
        self.out = out
        self.lines: list[list[str]] = []
        self.columns: tuple[str, ...] = columns
        if passes_done:
            with open(out / "passes.csv", newline="") as fh:
                rows = list(csv.reader(fh))
            optional = {*RETIRED_COLUMNS, *CHANGE_COLUMNS, *MISFIT_COLUMNS, *HEDGE_COLUMNS}
            known = bool(rows) and set(rows[0]) <= {*columns, *optional}
            if not known or len(rows) < passes_done + 1:
                raise RunDirError(f"{str(out / 'passes.csv')!r} does not match this eea")
            self.columns = tuple(rows[0])
            self.lines = rows[1 : passes_done + 1]

    def write_text(self, name: str, text: str) -> None:
        """Write one text file of the run (config.toml, truth.toml)."""
        atomic_write(self.out / name, text.encode())

    def begin(self) -> None:
        """Write an empty passes.csv (header only)."""
        write_passes_csv(self.out, [], self.columns)

    def add_pass(self, record: PassRecord) -> None:
        """Store one finished pass: its arrays first, then its passes.csv row."""
        write_pass_npz(self.out, record.index, pass_arrays(record))
        row = pass_row(record)
        self.lines = self.lines[: record.index - 1] + [[format_value(row[c]) for c in self.columns]]
        write_passes_csv(self.out, self.lines, self.columns)
