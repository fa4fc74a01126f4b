"""A run's controller as a file a robot program can load (``eea export --controller``).

The file (JSON, schema `SCHEMA`) holds one controller of a run, by default the champion:
the controller that walked farthest on the target so far (passes.csv's ``best_pass``).
It carries everything a program on the robot needs to run it without eea:

* ``controller``: the weights, ``activation`` (tanh) and the genome ``layout`` (blocks
  ``W_in``, ``w_b1``, ``W_rec``, ``W_out``, ``w_b2``: ``weights[start:stop]`` reshaped row
  by row to ``shape``), as in the target program's trial request;
* ``inputs``: per network input in order, the sensor it reads and how its raw value
  becomes the input (``touch``: 1 where positive, else 0; ``jointpos``: (q - offset) /
  scale; ``scaled``: value x scale; every input then clipped to [-1, 1]);
* ``outputs``: per motor neuron in order, the actuator it drives and the command
  ``centre + m x half_range`` its value m in [-1, 1] becomes;
* where it came from: the run, the pass, its target distance and the robot's sensors'
  lags the simulator it was evolved in assumed (a real robot has its own: apply none).

Per control step: read the inputs (touch as MuJoCo computed it in the previous step, at
step 0 from the start state), run the network, send the commands, step.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from eea.errors import RunDirError
from eea.robot.wiring import IN_JOINTPOS, IN_TOUCH
from eea.runs.pinned import run_problem
from eea.runs.runner import read_run
from eea.runs.store import finished_pass, load_pass, read_passes

SCHEMA = "eea.controller/1"
"""The schema name of a controller file."""


def champion_pass(out: Path) -> int:
    """The pass whose controller walked farthest on the target (the last pass without one).

    Raises:
        RunDirError: for a run without a finished pass.
    """
    rows = read_passes(out)
    if not rows:
        raise RunDirError(f"{str(out)!r} has no finished pass yet")
    best, best_pass = -math.inf, 0
    for row in rows:
        d = row["target_distance"]
        if math.isfinite(d) and (best_pass == 0 or d > best):
            best, best_pass = d, int(row["pass"])
    return best_pass or int(rows[-1]["pass"])


def controller_document(out: Path, pass_index: int | None = None) -> tuple[dict[str, Any], int]:
    """The controller file of one pass of a run (default: the champion's).

    Returns:
        ``(document, pass)``: the JSON-ready document and the pass it holds.

    Raises:
        RunDirError: if the run has no such pass.
    """
    config, meta, _ = read_run(out)
    p = finished_pass(out, pass_index if pass_index is not None else champion_pass(out))
    arrays = load_pass(out, p)
    robot = run_problem(out, config, meta).robot
    w, shape, model = robot.wiring, robot.shape, robot.model
    names = {IN_TOUCH: "touch", IN_JOINTPOS: "jointpos"}
    row = read_passes(out)[p - 1]
    doc = {
        "schema": SCHEMA,
        "run": str(out.resolve()),
        "pass": p,
        "target": meta["target"],
        "target_distance": row["target_distance"],
        "sim_distance": row["sim_distance"],
        "controller": {
            "weights": [float(v) for v in np.asarray(arrays["controller"]).ravel()],
            "activation": "tanh",
            "layout": [
                {"name": name, "shape": list(dims), "start": a, "stop": b}
                for name, (a, b, dims) in shape.offsets().items()
            ],
        },
        "inputs": [
            {
                "sensor": w.sensor_names[int(s)],
                "kind": names.get(int(k), "scaled"),
                "offset": float(o),
                "scale": float(c),
            }
            for k, s, o, c in zip(w.in_kind, w.in_sensor, w.in_offset, w.in_scale)
        ],
        "outputs": [
            {"actuator": a, "centre": float(c), "half_range": float(h)}
            for a, c, h in zip(w.actuator_names, w.act_centre, w.act_half)
        ],
        "timestep": float(model.opt.timestep) * robot.spec.substeps,
        "simulator_lags": dict(
            zip(w.sensor_names, (int(v) for v in np.asarray(arrays["simulator_lags"])))
        ),
    }
    return doc, p


def controller_json(out: Path, pass_index: int | None = None) -> tuple[str, int]:
    """`controller_document` as JSON text."""
    doc, p = controller_document(out, pass_index)
    return json.dumps(doc, indent=1) + "\n", p


def load_controller(path: Path) -> dict[str, Any]:
    """Read a controller file back (its ``controller.weights`` as an array)."""
    doc = json.loads(Path(path).read_text())
    if doc.get("schema") != SCHEMA:
        raise ValueError(f"{path} is not an eea controller file ({SCHEMA})")
    doc["controller"]["weights"] = np.array(doc["controller"]["weights"], dtype=np.float64)
    return doc
