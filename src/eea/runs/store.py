"""The run directory: what a run writes, each file replaced atomically.

Layout of ``DIR``:

* ``config.toml``: the fully resolved configuration;
* ``truth.toml``: a simulated target's hidden values (for later scoring only);
* ``passes.csv``: one row per finished pass (`PASS_COLUMNS`);
* ``pass_NNN.npz``: that pass's arrays (`PASS_ARRAYS`), no pickled objects.

Every file is written to a temporary name in the same directory, flushed to disk and then
renamed over its final name, so a reader never sees half a file; the directory is then
flushed too, so that the rename itself survives a power cut.
"""

from __future__ import annotations

import csv
import io
import os
import signal
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from eea.errors import RunDirError, WriteError
from eea.robot.simparams import LAG_NAMES, MASS_NAMES


def pass_columns(
    names: tuple[str, ...], change: bool = False, misfit: bool = False, hedge: bool = False
) -> tuple[str, ...]:
    """Columns of passes.csv for estimated parameters with these names (gene order).

    With ``change`` (``[trial] change_check`` on) the change check's columns follow the
    status (`CHANGE_COLUMNS`), with ``misfit`` (``[estimation] misfit_check`` on) the
    misfit check's (`MISFIT_COLUMNS`), with ``hedge`` (``[exploration] hedge`` on) the
    hedge's (`HEDGE_COLUMNS`); a run without a check has none of its columns.
    """
    head = (
        *_HEAD,
        *(CHANGE_COLUMNS if change else ()),
        *(MISFIT_COLUMNS if misfit else ()),
        *(HEDGE_COLUMNS if hedge else ()),
    )
    return (*head, *names, "spread_evaluations", *(f"{n}_sd" for n in names))


CHANGE_COLUMNS = (
    "change_score",
    "change_detected",
    "change_since",
    "champion_trial",
    "change_diagnosis",
)
"""passes.csv's columns of ``[trial] change_check`` (`eea.cycle.change`): the retest's
score (NaN: no retest), 1 where it found a change, the first trial the estimation fitted
after the pass, the champion's latest trial (0: none), and what broke
(`eea.cycle.diagnosis`; empty before any change)."""

MISFIT_COLUMNS = ("misfit_searches", "added")
"""passes.csv's columns of ``[estimation] misfit_check`` (`eea.cycle.misfit`): the best
fitness of each search, the pass's own first, then the restarts', separated by spaces
(empty where the pass was not checked); the differences nobody declared that the
simulator has from the next pass on (``find_missing``, `eea.cycle.additions.text`)."""

HEDGE_COLUMNS = ("explored_from",)
"""passes.csv's column of ``[exploration] hedge`` (`eea.cycle.hedge`): where the pass's
controller was explored (``estimate``, ``randomised`` or ``model``)."""

_HEAD: tuple[str, ...] = (
    "pass",
    "target_trials",
    "sim_evaluations",
    "exploration_evaluations",
    "estimation_evaluations",
    "estimation_rollouts",
    "sim_distance",
    "target_distance",
    "target_fell",
    "best_target_distance",
    "best_pass",
    "best_target_sd",
    "best_target_trials",
    "predicted_distance",
    "predicted_sd",
    "estimation_fitness",
    "repeat_fitness",
    "estimate_status",
    "unstable_exploration",
    "unstable_estimation",
)
PASS_COLUMNS: tuple[str, ...] = pass_columns((*MASS_NAMES, *LAG_NAMES))
"""Columns of passes.csv (the paper's unknowns; other robots or declared unknowns have
their parameters' columns, `pass_columns`). ``sim_evaluations`` counts the genomes
evaluated in simulation during the pass (both phases); the estimate columns hold the
decoded best estimate after the pass. ``predicted_distance`` and ``predicted_sd`` are the
exploration ensemble's mean and SD of C_i's distance (``sim_distance`` and 0 without an
ensemble); ``NAME_sd`` the spread of each estimated parameter (`eea.cycle.uncertainty`),
``spread_evaluations`` the candidates its profile cost."""

RETIRED_COLUMNS: dict[str, object] = {"trial_rank": 0, "replay_miss": float("nan")}
"""Columns of runs made by eea 0.18 and earlier whose settings are retired
(`eea.config.retired`): a resumed run keeps its columns and writes these values, which
are what every run that can still be resumed had in them."""

PASS_ARRAYS: dict[str, str] = {
    "controller": "(weights,) genome of C_i, the pass's controller (68 for the quadruped)",
    "estimate": "(p,) genome of the best estimate after the pass (17 for the paper)",
    "parameters": "(p,) its decoded parameters, in passes.csv's column order",
    "mass_increases": "(b,) its decoded mass increases (kg), the body-mass parameters alone",
    "lags": "(l,) its decoded lags (steps), the lag parameters alone",
    "simulator_values": "(q,) field values of the simulator C_i was evolved in",
    "simulator_masses": "(b,) the body masses among them (kg)",
    "simulator_lags": "(s,) lags of that simulator, one per wired sensor",
    "target_sensors": "(steps, inputs) delivered sensors of the target trial",
    "target_com": "(steps + 1, 3) centre of mass on the target (absent if not measured)",
    "sim_sensors": "(steps, inputs) delivered sensors of C_i in its simulator",
    "sim_com": "(steps + 1, 3) centre of mass of C_i in its simulator",
    "top_estimates": "(m, p) the estimation's best distinct genomes, best first",
    "estimation_population": "(pop, p) the estimation's final population, best first",
    "simulator_fields": "(q,) KIND:NAME of each simulator field, where the pass explored in"
    " a diagnosed change no unknown expresses (absent otherwise)",
    "trial_values": "(c, t) each trial's fitted [[estimation.trial_parameters]] values, in"
    " their units, trial 1 first (absent without them)",
}
"""Arrays of pass_NNN.npz."""

TEXT_COLUMNS = frozenset(
    {"estimate_status", "change_diagnosis", "misfit_searches", "added", "explored_from"}
)
"""passes.csv columns that hold words, not numbers."""

RUN_MARKERS = ("config.toml", "passes.csv", "checkpoint.json", "run.json")


FAULT_ENV = "EEA_FAULT"
"""Fault injection for the crash tests: when this environment variable equals a point's
name, the process kills itself with SIGKILL there (see `fault`)."""
FAULT_ONCE_ENV = "EEA_FAULT_ONCE"


def fault(point: str) -> None:
    """SIGKILL this process if ``$EEA_FAULT`` names ``point`` (a no-op otherwise).

    Points: ``exploration:P:G`` and ``estimation:P:G`` (after generation G of pass P),
    ``checkpoint:P`` (pass P's files written, its checkpoint not yet), ``written:P``
    (after pass P is checkpointed) and ``write:NAME`` (in the middle of writing file NAME:
    the temporary file is complete, the rename has not happened).
    With ``$EEA_FAULT_ONCE`` naming a file, the fault fires only while that file does not
    exist, and creates it first: the first process to get there dies, a retry goes on.
    """
    if os.environ.get(FAULT_ENV) != point:
        return
    once = os.environ.get(FAULT_ONCE_ENV)
    if once:
        try:
            Path(once).touch(exist_ok=False)
        except FileExistsError:
            return
    os.kill(os.getpid(), signal.SIGKILL)


def atomic_write(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that the file is either old or new, never partial.

    Raises:
        WriteError: one line naming the file, where the machine fails the write (disk
            full, read-only file system, permission denied, an I/O error); the old file,
            if any, is left as it was.
    """
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as err:
        raise _write_error(path, err) from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        fault(f"write:{path.name}")
        os.replace(tmp, path)
    except OSError as err:
        Path(tmp).unlink(missing_ok=True)
        raise _write_error(path, err) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    fsync_dir(path.parent)


def _write_error(path: Path, err: OSError) -> WriteError:
    why = err.strerror or str(err)
    return WriteError(f"cannot write {str(path)!r}: {why} (errno {err.errno})")


def fsync_dir(path: Path) -> None:
    """Flush a directory's entries to disk, so that a rename in it survives a power cut."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory handles
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - file systems that cannot sync a directory
        pass
    finally:
        os.close(fd)


def prepare_run_dir(path: str | Path) -> Path:
    """Create (with its parents) or accept an existing run directory that holds no run.

    Raises:
        RunDirError: if it cannot be created, is not a writable directory, or already
            holds a run.
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise RunDirError(f"--out {str(out)!r} exists and is not a directory")
    if not out.exists():
        try:
            out.mkdir(parents=True)
        except OSError as err:
            raise RunDirError(f"--out {str(out)!r} cannot be created: {err.strerror}") from None
    if any((out / m).exists() for m in RUN_MARKERS):
        raise RunDirError(
            f"--out {str(out)!r} already holds a run; choose a new directory "
            "(or continue it with eea resume)"
        )
    if not os.access(out, os.W_OK | os.X_OK):
        raise RunDirError(f"--out {str(out)!r} is not writable")
    return out


def format_value(value: object) -> str:
    """A passes.csv cell: a float at full precision (repr), anything else as str."""
    return repr(value) if isinstance(value, float) else str(value)


def write_passes_csv(
    out: Path, lines: list[list[str]], columns: tuple[str, ...] = PASS_COLUMNS
) -> None:
    """Replace passes.csv with these formatted rows under these columns."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    writer.writerows(lines)
    atomic_write(out / "passes.csv", buf.getvalue().encode())


def write_pass_npz(out: Path, index: int, arrays: dict[str, np.ndarray]) -> None:
    """Write pass_NNN.npz."""
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    atomic_write(out / f"pass_{index:03d}.npz", buf.getvalue())


def read_passes(out: str | Path) -> list[dict[str, Any]]:
    """The rows of a run's passes.csv, numbers parsed (``estimate_status`` stays a word)."""
    with open(Path(out) / "passes.csv", newline="") as fh:
        return [
            {k: v if k in TEXT_COLUMNS else float(v) for k, v in row.items()}
            for row in csv.DictReader(fh)
        ]


def trials_through(out: str | Path, index: int) -> int:
    """The target trials a run had spent when pass ``index`` ended (0 for pass 0).

    One per pass, unless ``[trial] retests`` tried a controller again (passes.csv
    ``target_trials``).
    """
    if index <= 0:
        return 0
    return int(read_passes(out)[index - 1]["target_trials"])


def finished_pass(out: str | Path, index: int | None) -> int:
    """A finished pass of a run: ``index`` checked, or the last one for None.

    Raises:
        RunDirError: if the run has not finished that pass.
    """
    done = len(read_passes(out))
    p = done if index is None else index
    if not 1 <= p <= done:
        raise RunDirError(f"--pass must be in [1, {done}] (the run's finished passes), got {p}")
    return p


def load_pass(out: str | Path, index: int) -> dict[str, np.ndarray]:
    """The arrays of one pass (never unpickles)."""
    with np.load(Path(out) / f"pass_{index:03d}.npz", allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


def remove_partial_writes(out: Path) -> list[str]:
    """Delete temporary files that a killed write left behind; return their names."""
    names = []
    for tmp in out.rglob(".*.tmp"):
        names.append(tmp.name)
        tmp.unlink()
    return names
