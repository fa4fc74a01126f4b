"""The target-trial ledger: every trial is on disk before the algorithm uses it.

``DIR/trials/trial_NNN.npz`` holds trial N: the controller sent (``controller``, (weights,)),
the steps asked for (``steps``), the delivered sensors received (``sensors``,
(steps, 8)) and, where the target measured them, the centre-of-mass path (``com``,
(steps + 1, 3)) and the start pose (``start``, (nq,)), and the step at which it fell
(``fell``; absent: it did not, or a run begun before falls were recorded). A resumed run
reuses the trials
already in the ledger instead of repeating them: on a real robot, a trial is a person's
time and wear on hardware.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from eea.cycle.metrics import FORWARD_X
from eea.cycle.trial import Recording, Target
from eea.errors import EeaError
from eea.runs.store import atomic_write


class LedgerError(EeaError):
    """The ledger is damaged or does not match the run."""


class Ledger:
    """The trials of one run directory.

    Args:
        out: the run directory.
        forward: (axis, sign) the recordings' distances are measured along.
    """

    def __init__(self, out: Path, forward: tuple[int, float] = FORWARD_X) -> None:
        self.dir = out / "trials"
        self.forward = forward

    def path(self, index: int) -> Path:
        """Where trial ``index`` (from 1) lives."""
        return self.dir / f"trial_{index:03d}.npz"

    def count(self) -> int:
        """How many trials, numbered 1, 2, ... without a gap, the ledger holds."""
        n = 0
        while self.path(n + 1).exists():
            n += 1
        return n

    def write(self, index: int, recording: Recording, steps: int) -> None:
        """Store trial ``index`` atomically."""
        self.dir.mkdir(exist_ok=True)
        arrays = {
            "controller": recording.controller,
            "steps": np.array(steps),
            "sensors": recording.sensors,
        }
        if recording.com is not None:
            arrays["com"] = recording.com
        if recording.start is not None:
            arrays["start"] = recording.start
        if recording.fell >= 0:
            arrays["fell"] = np.array(recording.fell)
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        atomic_write(self.path(index), buf.getvalue())

    def read(self, index: int) -> tuple[Recording, int]:
        """Trial ``index`` and the steps it was asked for.

        Raises:
            LedgerError: if the file is unreadable or malformed.
        """
        path = self.path(index)
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
        except (OSError, ValueError) as err:
            raise LedgerError(f"target trial {path} cannot be read: {err}") from None
        try:
            steps = int(arrays["steps"])
            controller, sensors = arrays["controller"], arrays["sensors"]
            com, start = arrays.get("com"), arrays.get("start")
            fell = int(arrays["fell"]) if "fell" in arrays else -1
        except KeyError as err:
            raise LedgerError(f"target trial {path} lacks {err}") from None
        ok = controller.ndim == 1 and sensors.ndim == 2 and sensors.shape[0] == steps
        if not ok or (com is not None and com.shape != (steps + 1, 3)):
            raise LedgerError(f"target trial {path} has arrays of the wrong shape")
        if start is not None and (start.ndim != 1 or not np.isfinite(start).all()):
            raise LedgerError(f"target trial {path} has a start pose that is not a finite vector")
        if not -1 <= fell <= steps:
            raise LedgerError(f"target trial {path} fell at step {fell}, outside the trial")
        return Recording(controller, sensors, com, self.forward, start, fell), steps


class LedgeredTarget:
    """A target whose every trial goes through the ledger.

    Trial N is read from the ledger if it is there (it must be the same controller and
    steps: anything else means the run directory does not belong to this run), else it
    is run on ``inner`` and written to the ledger before it is returned.

    Args:
        inner: the real target, or None where every trial must come from the ledger.
        ledger: the run's ledger.
        used: trials already consumed by the passes being resumed.
    """

    def __init__(self, inner: Target | None, ledger: Ledger, used: int = 0) -> None:
        self.inner = inner
        self.ledger = ledger
        self.trials = used

    def recordings(self) -> list[Recording]:
        """The trials consumed so far, from the ledger."""
        return [self.ledger.read(i)[0] for i in range(1, self.trials + 1)]

    def trial(self, controller: np.ndarray, steps: int) -> Recording:
        """Trial number ``trials + 1``: from the ledger, or run and recorded."""
        index = self.trials + 1
        controller = np.asarray(controller, dtype=np.float64)
        if self.ledger.path(index).exists():
            recording, recorded_steps = self.ledger.read(index)
            if recorded_steps != steps or not np.array_equal(recording.controller, controller):
                raise LedgerError(
                    f"target trial {index} in the ledger was made with another controller; "
                    "this run directory does not match its configuration"
                )
        else:
            if self.inner is None:
                raise LedgerError(f"target trial {index} is not in the ledger")
            self.inner.trials = index - 1  # its trial number (a noisy target's draw)
            recording = self.inner.trial(controller, steps)
            self.ledger.write(index, recording, steps)
        self.trials = index
        return recording
