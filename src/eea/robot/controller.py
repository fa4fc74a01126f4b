"""The partially recurrent network of the paper (SPEC §4), batched over controllers.

The genome layout is defined here and nowhere else; its sizes come from the robot
(`Shape`: inputs = the wired sensor channels, outputs = the driven actuators, hidden =
``[controller] hidden``). A genome holds ``Shape.weights`` values in [-1, 1], as five
consecutive blocks, each matrix flattened row by row (C order); for the paper's
quadruped (8 inputs, 3 hidden, 8 motors) that is 68 genes:

=========  =======  ========  ===============================================
block      shape    genes     meaning (the quadruped's gene numbers)
=========  =======  ========  ===============================================
``W_in``   (H, I)   0-23      input j -> hidden neuron i, ``W_in[i, j]``
``w_b1``   (H,)     24-26     bias neuron B1 (value 1) -> hidden neuron i
``W_rec``  (H, H)   27-35     hidden neuron j at t-1 -> hidden neuron i at t
``W_out``  (O, H)   36-59     hidden neuron j -> motor neuron i
``w_b2``   (O,)     60-67     bias neuron B2 (value 1) -> motor neuron i
=========  =======  ========  ===============================================

One step::

    h_t = tanh(W_in x_t + w_b1 + W_rec h_{t-1}),   h_{-1} = 0
    m_t = tanh(W_out h_t + w_b2)

where ``x_t`` are the delivered inputs (T1-T4, A1-A4 for the quadruped) and ``m_t`` in
[-1, 1] the motor neurons, each mapped onto its actuator's control range
(`eea.robot.wiring`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

BLOCKS = ("W_in", "w_b1", "W_rec", "W_out", "w_b2")
"""The genome's blocks, in order."""


@dataclass(frozen=True)
class Shape:
    """A network's sizes.

    Attributes:
        inputs: I, sensor channels.
        hidden: H, recurrent hidden neurons.
        outputs: O, motor neurons.
    """

    inputs: int = 8
    hidden: int = 3
    outputs: int = 8

    @property
    def layout(self) -> tuple[tuple[str, tuple[int, ...]], ...]:
        """The genome's blocks in order, each with its shape (the single source of it)."""
        i, h, o = self.inputs, self.hidden, self.outputs
        return (
            ("W_in", (h, i)),
            ("w_b1", (h,)),
            ("W_rec", (h, h)),
            ("W_out", (o, h)),
            ("w_b2", (o,)),
        )

    @property
    def weights(self) -> int:
        """Genes of one genome."""
        return sum(int(np.prod(shape)) for _, shape in self.layout)

    def offsets(self) -> dict[str, tuple[int, int, tuple[int, ...]]]:
        """Each block's gene range and shape: ``{name: (start, stop, shape)}``."""
        offsets: dict[str, tuple[int, int, tuple[int, ...]]] = {}
        start = 0
        for name, shape in self.layout:
            stop = start + int(np.prod(shape))
            offsets[name] = (start, stop, shape)
            start = stop
        return offsets


PAPER = Shape()
"""The paper's network: 8 sensors, 3 hidden neurons, 8 motors (68 weights)."""
assert PAPER.weights == 68


class Weights(NamedTuple):
    """A batch of networks' weights, unpacked from genomes of shape (batch, weights).

    Attributes:
        W_in: (batch, H, I).
        w_b1: (batch, H).
        W_rec: (batch, H, H).
        W_out: (batch, O, H).
        w_b2: (batch, O).
    """

    W_in: np.ndarray
    w_b1: np.ndarray
    W_rec: np.ndarray
    W_out: np.ndarray
    w_b2: np.ndarray


def unpack(genomes: np.ndarray, shape: Shape = PAPER) -> Weights:
    """Split genomes into the network's weight blocks.

    Args:
        genomes: (batch, shape.weights) or (shape.weights,) weights.
        shape: the network's sizes.

    Returns:
        The blocks, each with a leading batch axis.
    """
    g = np.atleast_2d(np.asarray(genomes, dtype=np.float64))
    if g.shape[1] != shape.weights:
        raise ValueError(f"controller genomes must have {shape.weights} genes, got {g.shape[1]}")
    blocks = [
        np.ascontiguousarray(g[:, a:b].reshape(g.shape[0], *dims))
        for a, b, dims in shape.offsets().values()
    ]
    return Weights(*blocks)


def _dot(w: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Per-row ``w @ v``: (batch, i, j) x (batch, j) -> (batch, i).

    Summed over j in order 0, 1, ..., the order of the compiled engine, so both round alike.
    """
    acc = w[:, :, 0] * v[:, 0:1]
    for j in range(1, w.shape[2]):
        acc = acc + w[:, :, j] * v[:, j : j + 1]
    return acc


def network_step(
    w: Weights, x: np.ndarray, h: np.ndarray, out: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Advance every network by one step.

    Args:
        w: the batch's weights.
        x: (batch, I) delivered inputs.
        h: (batch, H) hidden state of the previous step (zeros at t = 0).
        out: optional (batch, O) array to receive the motor neurons.

    Returns:
        ``(h_t, m_t)``: the new hidden state (batch, H) and motor neurons (batch, O).
    """
    # h_t = tanh(W_in x_t + w_b1 + W_rec h_{t-1})
    h_new = np.tanh((_dot(w.W_in, x) + w.w_b1) + _dot(w.W_rec, h))
    # m_t = tanh(W_out h_t + w_b2)
    m = np.tanh(_dot(w.W_out, h_new) + w.w_b2, out=out)
    return h_new, m
