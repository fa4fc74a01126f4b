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
     "com": [[x, y, z] x (steps + 1)],          # optional: centre-of-mass path (m)
     "start": [nq numbers],                     # optional: the measured start pose
     "fell": 412}                               # optional: the step at which it fell

``start`` is the pose the robot started the trial from, as the positions (``qpos``) of
the robot's MuJoCo model (a free joint: x, y, z, then a unit quaternion w, x, y, z); the
estimation then starts every candidate simulator of that trial from it (docs/spec.md
§14). Without it, trials are taken to start from the model's start keyframe. ``fell`` is
the control step at which the robot fell and the trial was stopped (its own fall
detection: eea cannot see a real robot's orientation); its sensors and ``com`` then cover
the steps asked for, what follows the fall held or zero. A fall is never a walk: its
controller is never the champion.

That is the quadruped's request; for any other robot ``sensors`` and ``motors`` name its
wired sensors and actuators, and the layout has its sizes (`eea.robot.controller.Shape`); the
recording has one value per network input (a 3-axis sensor gives 3). Touch inputs must
lie in [0, 1], every other input in [-1, 1]. `eea target` is such a program for the
simulated targets.
"""

from __future__ import annotations

import json
import shlex
import shutil
import subprocess
from typing import Any

import numpy as np

from eea.cycle.trial import Recording
from eea.errors import EeaError
from eea.robot.controller import PAPER, Shape
from eea.robot.quadruped import MOTOR_NAMES, SENSOR_NAMES
from eea.robot.wiring import IN_TOUCH, Wiring

REQUEST_SCHEMA = "eea.trial/1"
RECORDING_SCHEMA = "eea.recording/1"


class TrialError(EeaError):
    """A target trial failed: the program timed out, crashed or answered badly."""


def make_request(
    controller: np.ndarray,
    steps: int,
    trial: int,
    shape: Shape = PAPER,
    sensors: tuple[str, ...] = SENSOR_NAMES,
    motors: tuple[str, ...] = MOTOR_NAMES,
) -> dict[str, Any]:
    """The JSON request for one trial of a (weights,) controller of a robot's network."""
    return {
        "schema": REQUEST_SCHEMA,
        "trial": trial,
        "steps": steps,
        "sensors": list(sensors),
        "motors": list(motors),
        "controller": {
            "weights": [float(w) for w in np.asarray(controller).ravel()],
            "activation": "tanh",
            "layout": [
                {"name": name, "shape": list(dims), "start": a, "stop": b}
                for name, (a, b, dims) in shape.offsets().items()
            ],
        },
    }


def parse_request(doc: Any, shape: Shape = PAPER) -> tuple[np.ndarray, int]:
    """Validate a request; return the controller (weights,) and the steps.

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
    arr = _numbers(weights, (shape.weights,), "request controller.weights")
    if np.abs(arr).max() > 1.0:
        raise TrialError("request controller.weights must lie in [-1, 1]")
    return arr, steps


def request_trial(doc: Any) -> int:
    """A valid request's trial number (1 where a request leaves it out).

    Raises:
        TrialError: for a trial that is not a whole number from 1.
    """
    trial = doc.get("trial", 1) if isinstance(doc, dict) else 1
    if isinstance(trial, bool) or not isinstance(trial, int) or trial < 1:
        raise TrialError(f"request trial must be a whole number from 1, got {trial!r}")
    return trial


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


def parse_recording(
    doc: Any,
    controller: np.ndarray,
    steps: int,
    wiring: Wiring | None = None,
    nq: int | None = None,
) -> Recording:
    """Validate a recording for a trial of ``steps`` steps.

    Args:
        doc: the parsed JSON.
        controller: the controller that was run.
        steps: the steps asked for.
        wiring: the robot's inputs (None: the quadruped's, 4 touch then 4 angles).
        nq: the robot model's position count, the length of a ``start`` pose (None: a
            recording may not carry one).

    Raises:
        TrialError: naming what is wrong.
    """
    if not isinstance(doc, dict) or doc.get("schema") != RECORDING_SCHEMA:
        raise TrialError(f"the recording must be a JSON object with schema {RECORDING_SCHEMA!r}")
    if wiring is None:
        touch_mask, names = np.arange(8) < 4, list(SENSOR_NAMES)
    else:
        touch_mask = wiring.in_kind == IN_TOUCH
        names = [wiring.sensor_names[s] for s in wiring.in_sensor]
    sensors = _numbers(doc.get("sensors"), (steps, len(touch_mask)), "recording sensors")
    touch, others = sensors[:, touch_mask], sensors[:, ~touch_mask]
    which = [n for n, t in zip(names, touch_mask) if t]
    if touch.size and (touch.min() < 0 or touch.max() > 1):
        raise TrialError(f"recording sensors: touch values ({', '.join(which)}) must lie in [0, 1]")
    if others.size and (others.min() < -1 or others.max() > 1):
        rest = sorted({n for n, t in zip(names, touch_mask) if not t}, key=names.index)
        raise TrialError(f"recording sensors: values of {', '.join(rest)} must lie in [-1, 1]")
    com = None
    if doc.get("com") is not None:
        com = _numbers(doc["com"], (steps + 1, 3), "recording com")
    start = None
    if doc.get("start") is not None:
        if nq is None:
            raise TrialError("recording start: this target's recordings cannot carry a start pose")
        start = _numbers(doc["start"], (nq,), "recording start")
    fell = doc.get("fell", -1)
    if fell is None:
        fell = -1
    if isinstance(fell, bool) or not isinstance(fell, int) or not -1 <= fell <= steps:
        raise TrialError(
            f"recording fell must be a whole number in [0, {steps}] (the step of the fall) "
            f"or absent, got {fell!r}"
        )
    forward = (0, 1.0) if wiring is None else (wiring.axis, wiring.sign)
    controller = np.asarray(controller, dtype=np.float64).copy()
    return Recording(controller, sensors, com, forward, start, fell)


def recording_json(recording: Recording) -> dict[str, Any]:
    """A recording as the JSON document a target program prints."""
    doc: dict[str, Any] = {"schema": RECORDING_SCHEMA, "sensors": recording.sensors.tolist()}
    if recording.com is not None:
        doc["com"] = recording.com.tolist()
    if recording.start is not None:
        doc["start"] = recording.start.tolist()
    if recording.fell >= 0:
        doc["fell"] = recording.fell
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
        shape: the controllers' network sizes.
        wiring: the robot's inputs and outputs (None: the quadruped's).
        nq: the robot model's position count (a recording's ``start`` pose).
    """

    def __init__(
        self,
        command: str,
        timeout: float = 600.0,
        retries: int = 0,
        shape: Shape = PAPER,
        wiring: Wiring | None = None,
        nq: int | None = None,
    ) -> None:
        self.argv = check_command(command)
        self.command = command
        self.timeout = timeout
        self.retries = retries
        self.shape = shape
        self.wiring = wiring
        self.nq = nq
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
        return parse_recording(doc, controller, steps, self.wiring, self.nq)

    def trial(self, controller: np.ndarray, steps: int) -> Recording:
        """Run one trial; retry up to ``retries`` times.

        Raises:
            TrialError: if every attempt failed (the message of the last one).
        """
        names = (
            (SENSOR_NAMES, MOTOR_NAMES)
            if self.wiring is None
            else (self.wiring.sensor_names, self.wiring.actuator_names)
        )
        request = make_request(controller, steps, self.trials + 1, self.shape, *names)
        request = json.dumps(request).encode()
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
