"""Checkpoints: after every pass, what a stopped run needs to go on, written atomically.

``DIR/checkpoint.json`` names the format, the eea version and engine that made the run,
the passes done, the estimation stall state, and the SHA-256 of every file the passes
wrote (``passes.csv`` and each ``pass_NNN.npz``). The last pass's best estimate is read
back from its ``pass_NNN.npz``, the target trials from the ledger; the random generators
are derived from the seed and the pass number, so they need no state. The whole document
carries its own checksum: a damaged, truncated or foreign checkpoint is refused, never
half-read.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from eea.cycle.additions import parse
from eea.cycle.champion import champion
from eea.cycle.diagnosis import new_change
from eea.cycle.metrics import miss
from eea.cycle.state import CycleState
from eea.errors import EeaError
from eea.runs.store import atomic_write, fault, load_pass, read_passes
from eea.version import __version__

FORMAT = 1
NAME = "checkpoint.json"


class CheckpointError(EeaError):
    """A checkpoint is missing, damaged or from an incompatible version."""


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _checksum(doc: dict[str, Any]) -> str:
    return _digest(json.dumps(doc, sort_keys=True, allow_nan=False).encode())


def pass_files(passes_done: int) -> list[str]:
    """The files a run has written after ``passes_done`` passes."""
    return ["passes.csv", *(f"pass_{i:03d}.npz" for i in range(1, passes_done + 1))]


def write_checkpoint(out: Path, state: CycleState, engine: str) -> None:
    """Record that the run stands at ``state`` (after its files were written)."""
    doc: dict[str, Any] = {
        "format": FORMAT,
        "eea": __version__,
        "engine": engine,
        "passes_done": state.passes_done,
        "best_fitness": None if math.isinf(state.best_fitness) else state.best_fitness,
        "stalled": state.stalled,
        "finished": state.finished,
        "files": {
            name: _digest((out / name).read_bytes()) for name in pass_files(state.passes_done)
        },
    }
    doc["checksum"] = _checksum(doc)
    fault(f"checkpoint:{state.passes_done}")
    atomic_write(out / NAME, json.dumps(doc, indent=1, allow_nan=False).encode())


def _rows_digest(file: Path, doc: dict[str, Any]) -> str:
    """The digest of passes.csv's header and the checkpointed passes' rows alone.

    A run stopped between writing a pass's row and its checkpoint has one row more than
    the checkpoint recorded; that row's pass is recomputed, bit for bit, on resume.
    """
    lines = file.read_bytes().split(b"\n")
    keep = int(doc.get("passes_done", 0)) + 1
    return _digest(b"\n".join(lines[:keep]) + b"\n")


def read_checkpoint(out: Path) -> dict[str, Any]:
    """The checkpoint of a run directory, verified.

    Raises:
        CheckpointError: if it is missing, unreadable, damaged, from another format, or
            if a file it lists no longer has the content it recorded.
    """
    path = out / NAME
    where = f"checkpoint {str(path)!r}"
    try:
        doc = json.loads(path.read_bytes())
    except FileNotFoundError:
        if (out / "config.toml").exists() and not (out / "trials").exists():
            raise CheckpointError(
                f"the run in {str(out)!r} was stopped before its first checkpoint, before any "
                "target trial: delete the directory and start it again"
            ) from None
        raise CheckpointError(f"{where} does not exist: is this a run directory?") from None
    except (OSError, ValueError) as err:
        raise CheckpointError(f"{where} is damaged ({err}); it cannot be resumed") from None
    if not isinstance(doc, dict) or "checksum" not in doc:
        raise CheckpointError(f"{where} is damaged (no checksum); it cannot be resumed")
    stored = doc.pop("checksum")
    if doc.get("format") != FORMAT:
        raise CheckpointError(
            f"{where} has format {doc.get('format')!r} (eea {doc.get('eea')!r}); this eea "
            f"{__version__} reads format {FORMAT} only"
        )
    try:
        valid = stored == _checksum(doc)
    except (TypeError, ValueError):
        valid = False
    if not valid:
        raise CheckpointError(f"{where} is damaged (checksum mismatch); it cannot be resumed")
    for name, digest in doc["files"].items():
        file = out / name
        if file.exists() and name == "passes.csv" and _rows_digest(file, doc) == digest:
            continue  # a pass finished after the checkpoint: resume recomputes it
        if not file.exists() or _digest(file.read_bytes()) != digest:
            raise CheckpointError(
                f"{str(file)!r} differs from what {where} recorded; the run is damaged"
            )
    return doc


def resume_state(out: Path, doc: dict[str, Any]) -> CycleState:
    """The cycle state a verified checkpoint describes (recordings left empty)."""
    done = int(doc["passes_done"])
    best = top = population = arrays = None
    if done > 0:
        arrays = load_pass(out, done)
        best = np.asarray(arrays["estimate"])
        top = np.asarray(arrays.get("top_estimates", best[None]))
        population = arrays.get("estimation_population")
    fitness = doc["best_fitness"]
    far, far_pass, far_sd, far_trials = math.nan, 0, math.nan, 0
    rows = read_passes(out)[:done]
    if rows and "best_target_trials" in rows[-1]:  # the champion, as the last pass left it
        last = rows[-1]
        far, far_pass = last["best_target_distance"], int(last["best_pass"])
        far_sd, far_trials = last["best_target_sd"], int(last["best_target_trials"])
    else:  # a run begun before eea 0.6: single trials, the champion from every row
        for row in rows:
            far, far_pass = champion(far, far_pass, row["target_distance"], int(row["pass"]))
        far_sd, far_trials = (0.0, 1) if far_pass else (math.nan, 0)
    if far_pass:  # the last pass's file is read already where the champion is its controller
        arrays = arrays if far_pass == done else load_pass(out, far_pass)
    return CycleState(
        champion=np.asarray(arrays["controller"]) if far_pass else None,
        passes_done=done,
        best_estimate=best,
        top_estimates=top,
        estimation_population=population,
        best_fitness=-math.inf if fitness is None else float(fitness),
        stalled=int(doc["stalled"]),
        finished=bool(doc["finished"]),
        best_target_distance=far,
        best_pass=far_pass,
        best_target_sd=far_sd,
        best_target_trials=far_trials,
        spreads=row_spreads(rows[-1]) if rows else None,
        last_gap=miss(rows[-1]["target_distance"], rows[-1]["sim_distance"]) if rows else math.inf,
        last_fitness=float(rows[-1]["estimation_fitness"]) if rows else -math.inf,
        **_repeat(rows),
        **change_state(out, rows),
        misfits=trailing_misfits(rows),
        added=parse(rows[-1].get("added")) if rows else (),
        sources=tuple((str(r.get("explored_from") or "estimate"), _walked(r)) for r in rows),
    )


def _walked(row: dict[str, Any]) -> float:
    """A row's first trial as a walk (`Recording.walked`): NaN where it fell."""
    fell = row.get("target_fell")
    return math.nan if fell is not None and int(fell) >= 0 else float(row["target_distance"])


def trailing_misfits(rows: list[dict[str, Any]]) -> int:
    """How many of the last rows in a row say ``misfit`` (`CycleState.misfits`)."""
    n = 0
    for row in reversed(rows):
        if row.get("estimate_status") != "misfit":
            break
        n += 1
    return n


def change_state(out: Path, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The change check's state (`eea.cycle.change`) as these rows leave it (none: {}).

    The `CycleState` fields of ``[trial] change_check``; the estimate from before the
    latest change is the decoded estimate of the pass before the one that found it (a
    change found again keeps the first: `eea.cycle.diagnosis.new_change`).

    Args:
        out: the run directory (its pass_NNN.npz).
        rows: its passes.csv rows, pass 1 first (a prefix of them: the state after the last).
    """
    if not rows or "change_score" not in rows[-1]:
        return {}
    at, found, before, skipped, scores = 0, 0, None, set(), []
    for row in rows:  # the retest is each pass's last trial
        if row["change_detected"]:
            found = int(row["target_trials"])
        if new_change(bool(row["change_detected"]), int(row["change_since"]), at):
            at = int(row["target_trials"])
            before = np.asarray(load_pass(out, int(row["pass"]) - 1)["parameters"], np.float64)
        if math.isfinite(row["change_score"]) and not row["change_detected"]:
            skipped.add(int(row["target_trials"]))
            scores.append(row["change_score"])
    return {
        "since": int(rows[-1]["change_since"]),
        "skipped": frozenset(skipped),
        "champion_trial": int(rows[-1]["champion_trial"]),
        "change_noise": max(scores) if scores else math.nan,
        "change_at": at,
        "found_at": found,
        "before_change": before,
    }


def _repeat(rows: list[dict[str, Any]]) -> dict[str, float | int]:
    """The sum (in pass order, as the cycle adds them) and count of the rows' repeat fitness."""
    values = [r["repeat_fitness"] for r in rows if math.isfinite(r.get("repeat_fitness", math.nan))]
    return {"repeat_sum": sum(values, 0.0), "repeat_passes": len(values)}


def row_spreads(row: dict[str, Any]) -> np.ndarray | None:
    """The estimate's spreads in a passes.csv row (gene order), or None without them."""
    keys = list(row)
    if "spread_evaluations" not in keys:
        return None
    names = keys[keys.index("spread_evaluations") + 1 :]  # NAME_sd, in gene order
    return np.array([row[k] for k in names], dtype=np.float64) if names else None
