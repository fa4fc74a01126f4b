"""Robust exploration: score each controller over an ensemble of simulators (docs/spec.md §12).

A controller evolved in one simulator exploits that simulator's exact physics (a walk
through contacts is chaotic, and the GA keeps the one controller out of 1550 that the
simulator favours most). Scoring it over K simulators around the current estimate, and
aggregating the K distances with a risk-averse rule, favours gaits whose distance is a
property of the controller.

Members of the ensemble (member 0 is always the current estimate itself):

* ``noise``: the estimate with Gaussian mass noise (``mass_sd`` kg on every estimated
  body mass; other kinds of parameter are not perturbed) and integer lag jitter (uniform
  in ``-lag_jitter .. lag_jitter`` steps on every sensor),
  drawn afresh for every generation, so the GA cannot fit fixed samples;
* ``estimation``: the K best distinct genomes of the last estimation's final population
  (fewer distinct genomes than K are cycled); before the first estimation, copies of the
  default simulator;
* ``both``: those genomes, each with fresh noise as for ``noise``;
* ``uncertainty``: what the estimation knows, for every parameter kind. Before the first
  estimation the members are drawn uniformly from the estimation prior (domain
  randomisation); afterwards each parameter is drawn N(estimate, its spread), the spread
  the pass's estimation measured (`eea.cycle.uncertainty`, floored at ``[exploration]
  ensemble_spread_floor`` of the parameter's range, `SPREAD_FLOOR` by default), clipped
  to its range, lags rounded: wide while few trials leave the parameters loose, tight
  once they pin them. Drawn afresh for every generation.

Noisy masses are clipped to the estimation's range (default + [0, max increase]) and
lags to each sensor's [0, max lag] (0 for a sensor whose lag is not estimated): the
ensemble never leaves what the estimation thinks possible.

Aggregates of a controller's K distances d_1..d_K (with d_1 the estimate's own):

* ``mean``: the mean;
* ``cvar``: the mean of the worst ceil(f * K) distances, f = ``cvar_fraction``.

Each is computed as d_1 + (statistic of d - d_1), so that K identical distances give
exactly d_1: K copies of one simulator without noise score bit for bit as plain
exploration does.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from eea.config.sections import AGGREGATES, ExplorationSettings
from eea.robot.simparams import EstimationSpace, SimParams

SPREAD_FLOOR = ExplorationSettings.ensemble_spread_floor
"""The default smallest SD of an ``uncertainty`` member's parameter, as a share of its
range (``[exploration] ensemble_spread_floor``: a spread of 0 says "locally pinned", not
"certain")."""


def aggregate(distances: np.ndarray, how: str = "mean", fraction: float = 0.5) -> np.ndarray:
    """One score per controller from its distances over the ensemble.

    Args:
        distances: (n, K) forward distances (m), member 0 the estimate's own.
        how: ``mean`` or ``cvar``.
        fraction: f of ``cvar`` (share of the worst members averaged), in (0, 1].

    Returns:
        (n,) scores; exactly ``distances[:, 0]`` where a row's values are all equal.
    """
    d = np.asarray(distances, dtype=np.float64)
    if d.ndim != 2 or d.shape[1] < 1:
        raise ValueError(f"distances must be (n, K) with K >= 1, got {d.shape}")
    first = d[:, :1]
    rel = d - first  # exactly 0 where every member agrees
    if how == "mean":
        return first[:, 0] + rel.mean(axis=1)
    if how == "cvar":
        worst = max(1, math.ceil(fraction * d.shape[1] - 1e-12))
        return first[:, 0] + np.sort(rel, axis=1)[:, :worst].mean(axis=1)
    raise ValueError(f"aggregate must be one of {', '.join(AGGREGATES)}, got {how!r}")


@dataclass(frozen=True)
class EnsembleSpec:
    """How the ensemble is made (the ``[exploration]`` ensemble fields).

    Attributes:
        size: K, simulators per controller evaluation (1: the paper's plain exploration).
        source: ``noise``, ``estimation`` or ``both``.
        mass_sd: SD of the Gaussian mass noise (kg).
        lag_jitter: largest lag jitter (steps).
        mass_columns: (b,) the field columns that are body masses (noised).
        low_masses: (b,) smallest mass a member may have in each of them (kg).
        high_masses: (b,) largest mass a member may have (kg).
        max_lag: (s,) largest lag a member may have, per sensor (steps).
        spread_floor: smallest SD of an ``uncertainty`` member's parameter (share of its
            range).
    """

    size: int
    source: str
    mass_sd: float
    lag_jitter: int
    mass_columns: np.ndarray
    low_masses: np.ndarray
    high_masses: np.ndarray
    max_lag: np.ndarray
    spread_floor: float = SPREAD_FLOOR

    @property
    def noisy(self) -> bool:
        """Whether members are redrawn for every generation."""
        return self.source != "estimation" and (self.mass_sd > 0 or self.lag_jitter > 0)


def ensemble_spec(exp: ExplorationSettings, space: EstimationSpace) -> EnsembleSpec:
    """The exploration ensemble ``[exploration]`` describes, around the estimation's space.

    Args:
        exp: the ``[exploration]`` section.
        space: the estimation's unknowns (the ensemble draws masses in their ranges).
    """
    fields = ~space.is_lag
    kinds = np.array([p.kind for p in space.parameters])[fields]
    mass = np.flatnonzero(kinds == "body_mass")
    low = space.low[fields][mass] if len(mass) else np.zeros(0)
    high = space.high[fields][mass] if len(mass) else np.zeros(0)
    base = space.field_defaults[mass]
    max_lag = np.zeros(len(space.sensors), dtype=np.int64)
    for p in space.parameters:
        if p.integer:
            max_lag[space.sensors.index(p.name)] = int(p.high)
    return EnsembleSpec(
        size=exp.ensemble,
        source=exp.ensemble_source,
        mass_sd=exp.ensemble_mass_sd,
        lag_jitter=exp.ensemble_lag_jitter,
        mass_columns=mass,
        low_masses=base + low,
        high_masses=base + high,
        max_lag=max_lag,
        spread_floor=exp.ensemble_spread_floor,
    )


def centres(spec: EnsembleSpec, estimate: SimParams, candidates: SimParams | None) -> SimParams:
    """The K simulators the members are drawn around, member 0 the estimate.

    Args:
        spec: the ensemble.
        estimate: the current estimate, batch 1.
        candidates: the last estimation's best distinct simulators, best first (batch m,
            the first equal to the estimate), or None before the first estimation.

    Returns:
        K simulators.
    """
    if spec.source == "noise" or candidates is None or len(candidates) == 0:
        return estimate.tile(spec.size)
    index = np.arange(spec.size) % len(candidates)
    values, lags = candidates.values[index].copy(), candidates.lags[index].copy()
    values[0], lags[0] = estimate.values[0], estimate.lags[0]
    return SimParams(values, lags, estimate.fields)


def perturb(spec: EnsembleSpec, around: SimParams, rng: np.random.Generator) -> SimParams:
    """Fresh noisy members around ``around``; member 0 stays as it is.

    Args:
        spec: the ensemble (its noise and bounds).
        around: K simulators.
        rng: the noise's generator (draws (K, b) normals, then (K, s) integers).

    Returns:
        K simulators.
    """
    cols = spec.mass_columns
    masses = around.values[:, cols]
    masses = masses + spec.mass_sd * rng.standard_normal(masses.shape)
    masses = np.clip(masses, spec.low_masses, spec.high_masses)
    jitter = rng.integers(-spec.lag_jitter, spec.lag_jitter + 1, around.lags.shape)
    lags = np.clip(around.lags + jitter, 0, spec.max_lag)
    values = around.values.copy()
    values[1:, cols] = masses[1:]
    lags[0] = around.lags[0]
    return SimParams(values, lags, around.fields)


def uncertainty_members(
    space: EstimationSpace,
    size: int,
    estimate: SimParams,
    values: np.ndarray | None,
    spreads: np.ndarray | None,
    rng: np.random.Generator,
    floor: float = SPREAD_FLOOR,
) -> SimParams:
    """K members from what the estimation knows; member 0 is ``estimate`` itself.

    Args:
        space: the estimation's unknowns.
        size: K.
        estimate: the current estimate (or the default simulator), batch 1.
        values: (p,) its decoded parameter values, or None before the first estimation.
        spreads: (p,) each parameter's spread (NaN or None: unknown).
        rng: the generator ((K - 1, p) uniforms before the first estimation, normals after).
        floor: smallest SD of a parameter, as a share of its range (0: a spread of 0 leaves
            the parameter at the estimate's value in every member).

    Returns:
        K simulators.
    """
    n = size - 1
    if values is None or spreads is None:
        others = space.simulators(rng.uniform(-1.0, 1.0, (n, space.n_genes)))
    else:
        span = space.high - space.low
        sd = np.fmax(np.nan_to_num(np.asarray(spreads, float), nan=np.inf), floor * span)
        sd = np.where(np.isfinite(sd), sd, span)  # unknown: as wide as the range
        drawn = np.clip(
            values + sd * rng.standard_normal((n, space.n_genes)), space.low, space.high
        )
        drawn[:, space.is_lag] = np.round(drawn[:, space.is_lag])
        others = space.simulators_of(drawn)
    return SimParams(
        np.vstack([estimate.values, others.values]),
        np.vstack([estimate.lags, others.lags]),
        estimate.fields,
    )


def member_source(
    spec: EnsembleSpec,
    estimate: SimParams,
    candidates: SimParams | None,
    rng: np.random.Generator,
    knowledge: tuple[EstimationSpace, np.ndarray | None, np.ndarray | None] | None = None,
) -> Callable[[], SimParams]:
    """A function that gives the K members for the next generation.

    Args:
        spec: the ensemble.
        estimate: the current estimate, batch 1.
        candidates: see `centres`.
        rng: the noise's generator (used only where the members are noisy).
        knowledge: for the ``uncertainty`` source: the space, the estimate's decoded
            values (p,) and spreads (p,) (both None before the first estimation).

    Returns:
        A function of no arguments returning K simulators; for a noisy ensemble each
        call draws fresh members, otherwise it returns the same members every time.
    """
    if spec.source == "uncertainty":
        if knowledge is None:
            raise ValueError("the uncertainty ensemble needs the estimation's space and spreads")
        space, values, spreads = knowledge
        return lambda: uncertainty_members(
            space, spec.size, estimate, values, spreads, rng, spec.spread_floor
        )
    around = centres(spec, estimate, candidates)
    if not spec.noisy:
        return lambda: around
    return lambda: perturb(spec, around, rng)
