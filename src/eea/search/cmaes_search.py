"""CMA-ES for the estimation phase (``[estimation] optimizer = "cmaes"``, docs/spec.md §7).

The paper's GA restarts all but one genome at random every pass and its nudge does
nothing measurable, so its estimates stall; CMA-ES from a well-kept library (`cmaes`'s
CMA-ES with margin, which handles the integer lag genes on their grid) searches the same
genome space with the same evaluation budget, started from the previous pass's estimate.

* genes in [-1, 1]; mass genes (and every other continuous parameter) continuous, lag
  genes on the grid of their ``high - low + 1`` values (step 2 / (high - low)), so each
  candidate decodes to whole lags;
* population lambda = the GA's children per generation (50 at the defaults), generations
  = budget / lambda, rounded, budget = the GA's evaluations per pass (1550): 31 x 50;
* the mean starts at the previous estimate (the middle of the range in pass 1), the step
  size at 0.3 (0.5 in pass 1): a third of the gene range around a known estimate;
* the library's seed comes from the pass's generator, so runs are reproducible;
* the "final population" (for the next pass and for the best distinct estimates) is the
  best ``population`` genomes evaluated in the pass, best first.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from cmaes import CMAwM

from eea.robot.simparams import EstimationSpace
from eea.search.ga import GASettings, brood_sizes, evaluations_per_pass, rank

STEP_SIZE = 0.3
"""Initial step size around the previous estimate (gene units; the range is 2 wide)."""
FIRST_STEP_SIZE = 0.5
"""Initial step size in pass 1, from the middle of the range."""


def to_minimise(fitness: np.ndarray) -> list[float]:
    """What CMA-ES is told (it minimises): -fitness, a non-finite one just below the worst.

    Args:
        fitness: (k,) fitness, higher is better; -inf or NaN for unstable candidates.

    Returns:
        k finite values.
    """
    f = np.asarray(fitness, dtype=np.float64)
    finite = np.isfinite(f)
    worst = float(np.min(f[finite])) - 1.0 if finite.any() else -1.0
    return [-float(v) for v in np.where(finite, f, worst)]


def cmaes_budget(settings: GASettings, population: int, generations: int) -> tuple[int, int]:
    """CMA-ES's (population, generations) for the GA's evaluation budget per pass."""
    _, children, _ = brood_sizes(settings, population)
    lam = max(4, children)
    budget = evaluations_per_pass(population, generations, settings)
    return lam, max(1, round(budget / lam))


def cmaes_search(
    evaluate: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    space: EstimationSpace,
    lam: int,
    generations: int,
    keep: int,
    rng: np.random.Generator,
    start: np.ndarray | None = None,
    report: Callable[[int, float], None] = lambda g, f: None,
) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Maximise ``evaluate`` over genomes in [-1, 1] with CMA-ES (integer lag genes).

    Args:
        evaluate: (k, n) genomes -> ((k,) fitness, (k,) unstable flags); higher is better.
        space: the parameters; whole-numbered ones (lags) search the grid of their
            ``high - low + 1`` values.
        lam: genomes per generation.
        generations: generations.
        keep: how many of the best evaluated genomes to return.
        rng: the pass's generator (seeds the library).
        start: (n,) the mean to start from, or None for the middle of the range.
        report: called with (generation, best fitness) after each generation.

    Returns:
        ``(genomes, fitness, evaluations, unstable)``: the best ``keep`` genomes evaluated,
        (keep, n) best first, their fitness (keep,), evaluations spent and how many of them
        were unstable.
    """
    n = space.n_genes
    span = space.high - space.low
    steps = np.where(space.is_lag & (span > 0), 2.0 / np.where(span > 0, span, 1.0), 0.0)
    if start is None:
        mean, sigma = np.zeros(n), FIRST_STEP_SIZE
    else:
        mean, sigma = np.clip(np.asarray(start, dtype=np.float64), -1.0, 1.0), STEP_SIZE
    bounds = np.tile([-1.0, 1.0], (n, 1))
    seed = int(rng.integers(0, 2**31 - 1))
    optimizer = CMAwM(mean, sigma, bounds, steps, seed=seed, population_size=lam)
    genomes, fitness = [], []
    unstable = 0
    for generation in range(1, generations + 1):
        asked = [optimizer.ask() for _ in range(lam)]
        x_eval = np.array([a[0] for a in asked])
        f, bad = evaluate(np.clip(x_eval, -1.0, 1.0))
        f = np.where(bad | ~np.isfinite(f), -np.inf, f)
        unstable += int(bad.sum())
        optimizer.tell(list(zip([a[1] for a in asked], to_minimise(f))))
        genomes.append(x_eval)
        fitness.append(f)
        best = float(np.max(np.concatenate(fitness)))
        report(generation, best)
    all_g, all_f = np.concatenate(genomes), np.concatenate(fitness)
    order = rank(all_f)[:keep]
    return np.clip(all_g[order], -1.0, 1.0), all_f[order], len(all_f), unstable
