"""The partially recurrent network of the paper (SPEC §4), batched over controllers.

The genome layout is defined here and nowhere else. A genome holds 68 weights in [-1, 1],
as five consecutive blocks, each matrix flattened row by row (C order):

=========  =======  ========  ===============================================
block      shape    genes     meaning
=========  =======  ========  ===============================================
``W_in``   (3, 8)   0-23      sensor j -> hidden neuron i, ``W_in[i, j]``
``w_b1``   (3,)     24-26     bias neuron B1 (value 1) -> hidden neuron i
``W_rec``  (3, 3)   27-35     hidden neuron j at t-1 -> hidden neuron i at t
``W_out``  (8, 3)   36-59     hidden neuron j -> motor neuron i
``w_b2``   (8,)     60-67     bias neuron B2 (value 1) -> motor neuron i
=========  =======  ========  ===============================================

One step::

    h_t = tanh(W_in x_t + w_b1 + W_rec h_{t-1}),   h_{-1} = 0
    m_t = tanh(W_out h_t + w_b2)

where ``x_t`` are the 8 delivered sensor values (T1-T4, A1-A4) and ``m_t`` in [-1, 1] are
the motor neurons M1-M8; motor i's desired angle is ``m_t[i] * pi/4``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

N_INPUTS = 8
N_HIDDEN = 3
N_OUTPUTS = 8

LAYOUT: tuple[tuple[str, tuple[int, ...]], ...] = (
    ("W_in", (N_HIDDEN, N_INPUTS)),
    ("w_b1", (N_HIDDEN,)),
    ("W_rec", (N_HIDDEN, N_HIDDEN)),
    ("W_out", (N_OUTPUTS, N_HIDDEN)),
    ("w_b2", (N_OUTPUTS,)),
)
"""The genome's blocks in order, each with its shape (the single source of the layout)."""

N_WEIGHTS = sum(int(np.prod(shape)) for _, shape in LAYOUT)
assert N_WEIGHTS == 68


class Weights(NamedTuple):
    """A batch of networks' weights, unpacked from genomes of shape (batch, 68).

    Attributes:
        W_in: (batch, 3, 8).
        w_b1: (batch, 3).
        W_rec: (batch, 3, 3).
        W_out: (batch, 8, 3).
        w_b2: (batch, 8).
    """

    W_in: np.ndarray
    w_b1: np.ndarray
    W_rec: np.ndarray
    W_out: np.ndarray
    w_b2: np.ndarray


def layout_offsets() -> dict[str, tuple[int, int, tuple[int, ...]]]:
    """Each block's gene range and shape: ``{name: (start, stop, shape)}``."""
    offsets: dict[str, tuple[int, int, tuple[int, ...]]] = {}
    start = 0
    for name, shape in LAYOUT:
        stop = start + int(np.prod(shape))
        offsets[name] = (start, stop, shape)
        start = stop
    return offsets


def unpack(genomes: np.ndarray) -> Weights:
    """Split genomes into the network's weight blocks.

    Args:
        genomes: (batch, 68) or (68,) weights.

    Returns:
        The blocks, each with a leading batch axis.
    """
    g = np.atleast_2d(np.asarray(genomes, dtype=np.float64))
    if g.shape[1] != N_WEIGHTS:
        raise ValueError(f"controller genomes must have {N_WEIGHTS} genes, got {g.shape[1]}")
    blocks = [
        np.ascontiguousarray(g[:, a:b].reshape(g.shape[0], *shape))
        for a, b, shape in layout_offsets().values()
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
        x: (batch, 8) delivered sensor values.
        h: (batch, 3) hidden state of the previous step (zeros at t = 0).
        out: optional (batch, 8) array to receive the motor neurons.

    Returns:
        ``(h_t, m_t)``: the new hidden state (batch, 3) and motor neurons (batch, 8).
    """
    # h_t = tanh(W_in x_t + w_b1 + W_rec h_{t-1})
    h_new = np.tanh((_dot(w.W_in, x) + w.w_b1) + _dot(w.W_rec, h))
    # m_t = tanh(W_out h_t + w_b2)
    m = np.tanh(_dot(w.W_out, h_new) + w.w_b2, out=out)
    return h_new, m
