"""A target that is any program: one process per trial, JSON in, JSON out.

``--target-cmd "COMMAND"`` runs COMMAND (split like a shell would, but without a shell)
once per trial, writes one request to its standard input, closes it, and reads one
recording from its standard output. Its standard error is kept for error messages.

Request (schema ``eea.trial/1``)::

    {"schema": "eea.trial/1", "trial": 1, "steps": 1000,
     "sensors": ["T1", "T2", "T3", "T4", "A1", "A2", "A3", "A4"],
     "motors": ["hip_front", ..., "knee_right"],
     "controller": {"weights": [68 numbers], "activation": "tanh",
                    "layout": [{"name": "W_in", "shape": [3, 8], "start": 0, "stop": 24},
                               ...]}}

Recording (schema ``eea.recording/1``)::

    {"schema": "eea.recording/1",
     "sensors": [[8 numbers] x steps],          # delivered values, sensor order as asked
     "com": [[x, y, z] x (steps + 1)]}          # optional: centre-of-mass path (m)

Touch sensors must lie in [0, 1] and angle sensors in [-1, 1]. `eea target` is such a
program for the simulated targets.
"""

from __future__ import annotations

import json
import shlex
import shutil
import subprocess
from typing import Any

import numpy as np

from eea.controller import LAYOUT, N_WEIGHTS, layout_offsets
from eea.errors import EeaError
from eea.robot import MOTOR_NAMES, N_SENSORS, N_TOUCH, SENSOR_NAMES
from eea.target import Recording

REQUEST_SCHEMA = "eea.trial/1"
RECORDING_SCHEMA = "eea.recording/1"


class TrialError(EeaError):
    """A target trial failed: the program timed out, crashed or answered badly."""


def make_request(controller: np.ndarray, steps: int, trial: int) -> dict[str, Any]:
    """The JSON request for one trial of a (68,) controller."""
    return {
        "schema": REQUEST_SCHEMA,
        "trial": trial,
        "steps": steps,
        "sensors": list(SENSOR_NAMES),
        "motors": list(MOTOR_NAMES),
        "controller": {
            "weights": [float(w) for w in np.asarray(controller).ravel()],
            "activation": "tanh",
            "layout": [
                {"name": name, "shape": list(shape), "start": a, "stop": b}
                for (name, shape), (a, b, _) in zip(LAYOUT, layout_offsets().values())
            ],
        },
    }


def parse_request(doc: Any) -> tuple[np.ndarray, int]:
    """Validate a request; return the controller (68,) and the steps.

    Raises:
        TrialError: naming what is wrong.
    """
    if not isinstance(doc, dict) or doc.get("schema") != REQUEST_SCHEMA:
        raise TrialError(f"request must be a JSON object with schema {REQUEST_SCHEMA!r}")
    steps = doc.get("steps")
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise TrialError("request steps must be a positive whole number")
    weights = (
        doc.get("controller", {}).get("weights")
        if isinstance(doc.get("controller"), dict)
        else None
    )
    arr = _numbers(weights, (N_WEIGHTS,), "request controller.weights")
    if np.abs(arr).max() > 1.0:
        raise TrialError("request controller.weights must lie in [-1, 1]")
    return arr, steps


def _numbers(value: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise TrialError(f"{what} must be an array of numbers of shape {shape}") from None
    if arr.shape != shape:
        raise TrialError(f"{what} must have shape {list(shape)}, got {list(arr.shape)}")
    if not np.isfinite(arr).all():
        raise TrialError(f"{what} holds a NaN or infinite value")
    return arr


def parse_recording(doc: Any, controller: np.ndarray, steps: int) -> Recording:
    """Validate a recording for a trial of ``steps`` steps.

    Raises:
        TrialError: naming what is wrong.
    """
    if not isinstance(doc, dict) or doc.get("schema") != RECORDING_SCHEMA:
        raise TrialError(f"the recording must be a JSON object with schema {RECORDING_SCHEMA!r}")
    sensors = _numbers(doc.get("sensors"), (steps, N_SENSORS), "recording sensors")
    touch, angles = sensors[:, :N_TOUCH], sensors[:, N_TOUCH:]
    if touch.min() < 0 or touch.max() > 1:
        raise TrialError("recording sensors: touch values (T1-T4) must lie in [0, 1]")
    if angles.min() < -1 or angles.max() > 1:
        raise TrialError("recording sensors: angle values (A1-A4) must lie in [-1, 1]")
    com = None
    if doc.get("com") is not None:
        com = _numbers(doc["com"], (steps + 1, 3), "recording com")
    return Recording(np.asarray(controller, dtype=np.float64).copy(), sensors, com)


def recording_json(recording: Recording) -> dict[str, Any]:
    """A recording as the JSON document a target program prints."""
    doc: dict[str, Any] = {"schema": RECORDING_SCHEMA, "sensors": recording.sensors.tolist()}
    if recording.com is not None:
        doc["com"] = recording.com.tolist()
    return doc


def check_command(command: str) -> list[str]:
    """The argument vector of a target command line, checked before anything is written.

    Raises:
        EeaError: for an empty or unparsable command line, or a program that is neither
            on PATH nor an executable file.
    """
    try:
        argv = shlex.split(command)
    except ValueError as err:
        raise EeaError(f"--target-cmd {command!r} cannot be parsed: {err}") from None
    if not argv:
        raise EeaError("--target-cmd must name a program, got an empty command line")
    if shutil.which(argv[0]) is None:
        raise EeaError(
            f"--target-cmd: program {argv[0]!r} not found (neither on PATH nor an executable file)"
        )
    return argv


class CommandTarget:
    """A target run by an external program, one process per trial.

    Args:
        command: the command line.
        timeout: seconds a trial may take.
        retries: further attempts after a failed trial (0: stop at the first failure).
    """

    def __init__(self, command: str, timeout: float = 600.0, retries: int = 0) -> None:
        self.argv = check_command(command)
        self.command = command
        self.timeout = timeout
        self.retries = retries
        self.trials = 0

    def _attempt(self, request: bytes, controller: np.ndarray, steps: int) -> Recording:
        name = self.argv[0]
        try:
            done = subprocess.run(
                self.argv, input=request, capture_output=True, timeout=self.timeout, check=False
            )
        except FileNotFoundError:
            raise TrialError(f"target command {name!r} not found") from None
        except PermissionError:
            raise TrialError(f"target command {name!r} is not executable") from None
        except subprocess.TimeoutExpired:
            raise TrialError(f"target command timed out after {self.timeout:g} s") from None
        if done.returncode != 0:
            last = done.stderr.decode(errors="replace").strip().splitlines()[-1:] or [""]
            raise TrialError(f"target command exited with status {done.returncode}: {last[0]}")
        try:
            doc = json.loads(done.stdout)
        except (ValueError, UnicodeDecodeError) as err:
            raise TrialError(f"target command printed malformed JSON ({err})") from None
        return parse_recording(doc, controller, steps)

    def trial(self, controller: np.ndarray, steps: int) -> Recording:
        """Run one trial; retry up to ``retries`` times.

        Raises:
            TrialError: if every attempt failed (the message of the last one).
        """
        request = json.dumps(make_request(controller, steps, self.trials + 1)).encode()
        attempt = 0
        while True:
            try:
                recording = self._attempt(request, controller, steps)
                self.trials += 1
                return recording
            except TrialError as err:
                if attempt == self.retries:
                    tries = f" (after {attempt + 1} attempts)" if attempt else ""
                    raise TrialError(
                        f"target trial {self.trials + 1} failed{tries}: {err}"
                    ) from None
                attempt += 1
