"""A hypothesis that most of the model is right: the multistart search's sparse candidate.

Why (docs/results/measurements §6, sparse targets): most of a real robot's model is right
(its masses, but for a payload; its lags, but for one sensor), so most of the truth lies at
the model's own values, which for a mass (0 kg added) or a lag (0 steps) is the end of its
range. There the estimation's fitness is a narrow peak: one gene a quarter of its range
off costs more than the other genes' whole errors, so a search that moves every gene at
once (CMA-ES from the middle of the ranges, or from a uniform restart) stays a few tenths
of a kilogram off on every body, at a fitness 0.97-0.99 where the truth scores 1, and
`estimate_status` calls it a misfit.

This candidate starts from the model as it is (`EstimationSpace.unchanged`), the lags of
the best carried hypothesis, or, from pass 2, from the best carried genome that is mostly
the model (`sparse_start`: as a rule where the last pass's candidate ended), and frees its
continuous genes one at a time (forward selection, `forward_select`):

1. the model's lags where they fit better than the carried ones; CMA-ES on the genes
   already freed, each of them put back at the model's value while that improves the
   estimate (backward elimination); lag sweeps (`eea.search.alternating.PassSearch.sweep`)
   while one moves a lag, at most `SWEEPS`;
2. a **stage**: for every continuous gene still at the model's value, each of `GRID`
   values across its range with every other gene held; the best by the search's guide
   (the continuous inputs' fit, `eea.cycle.scoring.guided_fitness`: the fitness itself
   is a narrow, stepped peak that a wrong mass standing in for the right one can top by
   a hair) frees its gene where it beats the guide of where the stage started; CMA-ES
   then moves the freed genes alone from there (`STAGE_EVALUATIONS`, step `STEP`), and
   the next stage starts from its best guide; where no gene beats it on `GRID` values,
   once more on `FINE_GRID`;
3. stages until none improves the candidate or its share of the pass is spent; one more
   lag sweep (lags moved while the masses were off); the rest of the share refines the
   freed genes (every continuous gene, where none was freed).

The misfit check's first restart (`sparse_search`) is this candidate alone, from the model
with its own lags, with a pass's whole budget, and its first stage tries **pairs** of genes
as well (`pair_trials`: `PAIR_GRID` values each, evaluations on top of the budget): with two
or three large differences a single gene moved from the model says little (a torso mass
alone fits best where two leg masses are the truth), and freeing one at a time frees the
wrong one (docs/results/measurements §10).

A gene never freed keeps the model's value exactly, so a truth that is mostly the model is
found as such; where the truth differs everywhere, the other candidates win.
"""

from __future__ import annotations

import numpy as np

from eea.robot.simparams import EstimationSpace
from eea.search.alternating import SWEEP_SHARE, PassSearch
from eea.search.base import Evaluate, GuidedEvaluate
from eea.search.ga import rank

GRID = 9
"""Values a stage tries for each gene still at the model's value (ends included)."""
FINE_GRID = 33
"""Values it tries where those find nothing (a small difference between two of them: a
mass of 0.1 kg where the coarse grid's steps are 0.375 kg), before it gives up."""
STAGE_EVALUATIONS = 60
"""CMA-ES evaluations on the freed genes after each stage."""
SWEEPS = 3
"""Lag sweeps at most, while one moves a lag (coupled lags need more than one)."""
STEP = 0.15
"""CMA-ES's initial step size on the freed genes (gene units; each range is 2 wide)."""
PAIR_GRID = 5
"""Values the pair stage tries for each gene of a pair (ends included), the model's own
value left out (a pair with one gene at it is a single gene, which the stage tries on
`GRID` values)."""


def pair_trials(space: EstimationSpace, here: np.ndarray) -> np.ndarray:
    """Every pair of continuous genes moved together from ``here``.

    Args:
        space: the parameters.
        here: (n,) the genome the pairs move from (its continuous genes at the model's).

    Returns:
        (k, n) for each pair (i < j) of continuous genes, each of its values on
        `PAIR_GRID` (less the model's) for i times each for j; k is
        pairs x values_i x values_j.
    """
    cont = np.flatnonzero(~space.is_lag)
    grid = np.linspace(-1.0, 1.0, PAIR_GRID)
    values = [grid[~np.isclose(grid, space.unchanged[j])] for j in cont]
    rows = []
    for a in range(len(cont)):
        for b in range(a + 1, len(cont)):
            va, vb = np.meshgrid(values[a], values[b], indexing="ij")
            block = np.repeat(here[None], va.size, axis=0)
            block[:, cont[a]], block[:, cont[b]] = va.ravel(), vb.ravel()
            rows.append(block)
    return np.concatenate(rows) if rows else np.empty((0, len(here)))


def sparse_start(space: EstimationSpace, pool: np.ndarray, lags: np.ndarray) -> np.ndarray:
    """Where the sparse candidate starts.

    The best carried genome that is mostly the model (at least half its continuous genes
    exactly at the model's values: as a rule the last pass's sparse candidate), or else
    the model itself with the whole-numbered genes of ``lags``.

    Args:
        space: the parameters.
        pool: (m, n) the last pass's final population, best first (may be empty).
        lags: (n,) a genome whose whole-numbered genes the model takes.

    Returns:
        (n,) the start.
    """
    cont, model = ~space.is_lag, space.unchanged
    if len(pool):
        held = (pool[:, cont] == model[cont]).sum(axis=1)
        mostly = np.flatnonzero(2 * held >= cont.sum())
        if len(mostly):
            return pool[mostly[0]].copy()
    return np.where(space.is_lag, lags, model)


def sparse_search(
    evaluate: Evaluate | GuidedEvaluate,
    space: EstimationSpace,
    budget: int,
    keep: int,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray, int, int]:
    """The sparse candidate alone, from the model as it is, with the whole ``budget``.

    The misfit check's restart for a truth that is mostly the model (`eea.cycle.misfit`):
    inside a multistart pass the candidate has `SPARSE_SHARE` of the budget, which three
    lag sweeps and one stage nearly spend (a second unknown is never freed); alone it
    frees one unknown after another until none pays, the first stage trying pairs too.

    Args:
        evaluate: (k, n) genomes -> fitness, unstable flags and optionally a guide.
        space: the parameters.
        budget: evaluations to spend (exactly, where it allows the moves), besides the
            pair stage's (`pair_trials`).
        keep: genomes to return at least.
        rng: the generator (its CMA-ES seeds).

    Returns:
        ``(genomes, fitness, evaluations, unstable)``: the best genomes evaluated, best
        first (the estimate first), (keep', n); their fitness; evaluations spent (the
        pair stage's included); how many were unstable.
    """
    pairs = len(pair_trials(space, space.unchanged))
    run = PassSearch(evaluate, space.unchanged.copy(), budget + pairs, reach_bounds=True)
    forward_select(run, space, int(rng.integers(0, 2**31 - 1)), pairs=pairs > 0)
    genomes, fitness = np.concatenate(run.genomes), np.concatenate(run.fitness)
    best = rank(fitness)[:keep]
    return genomes[best], fitness[best], run.spent, run.unstable


def forward_select(
    run: PassSearch, space: EstimationSpace, seed: int, pairs: bool = False
) -> list[int]:
    """Free the continuous genes of ``run``'s estimate one at a time, within its budget.

    The genes already off the model's values count as freed: they are refined first.

    Args:
        run: the candidate's search (`sparsest`).
        space: the parameters.
        seed: the seed of its CMA-ES runs (stage k uses ``seed + k``).
        pairs: where no gene is freed yet, the first stage tries every pair of genes too
            (`pair_trials`) and frees the two of the best guide where a pair has it.

    Returns:
        The freed genes, those it started with first.
    """
    cont = np.flatnonzero(~space.is_lag)
    model = space.unchanged
    cap = max(run.budget // SWEEP_SHARE, 1)
    lags = space.is_lag
    if lags.any() and (run.x[lags] != model[lags]).any() and run.left > 0:
        run.score(np.where(lags, model, run.x)[None])  # the model's lags too, if better
    freed = [int(j) for j in cont if run.x[j] != model[j]]
    if freed:
        run.cma(np.array(freed), STEP, min(STAGE_EVALUATIONS, run.left), seed)
        freed = _eliminate(run, model, freed)
    for _ in range(SWEEPS):
        if not run.sweep(space, min(cap, run.left)):
            break
    here, guide = run.x.copy(), run.gx  # the stages go on from the best guide
    grids = (GRID, FINE_GRID)
    level = 0  # the fine grid where the coarse one finds nothing
    while True:
        held = [int(j) for j in cont if j not in freed]
        n = grids[level]
        if not held or run.left < len(held) * n:
            break
        trial = np.repeat(here[None], len(held) * n, axis=0)
        values = np.linspace(-1.0, 1.0, n)
        for k, j in enumerate(held):
            trial[k * n : (k + 1) * n, j] = values
        if pairs and not freed:  # pairs too, once
            pairs = False
            both = pair_trials(space, here)
            if run.left >= len(trial) + len(both):
                trial = np.concatenate([trial, both])
        since = len(run.guides)
        guides = run.score(trial)
        best = int(np.argmax(guides))
        if not guides[best] > guide:
            if level + 1 == len(grids):
                break
            level += 1
            continue
        level = 0
        if best < len(held) * n:
            freed.append(held[best // n])
        else:
            freed += [int(j) for j in cont if trial[best, j] != here[j]]
        run.cma(
            np.array(freed),
            STEP,
            min(STAGE_EVALUATIONS, run.left),
            seed + len(freed),
            start=trial[best],
        )
        here, guide = run.best_guided(since)
    if run.left > 0 and run.sweep(space, min(cap, run.left)):  # lags moved while masses were off
        here = run.x.copy()
    genes = np.array(freed) if freed else cont  # the rest refines the freed genes
    if run.left > 0 and len(genes):
        run.cma(genes, STEP, run.left, seed, use_rest=True, start=here)
    if run.left > 0:  # too few for a CMA-ES generation: around the estimate
        near = np.repeat(run.x[None], run.left, axis=0)
        noise = np.random.default_rng(seed).normal(0.0, STEP, (run.left, len(genes)))
        near[:, genes] = np.clip(near[:, genes] + noise, -1.0, 1.0)
        run.score(near)
    return freed


def _eliminate(run: PassSearch, model: np.ndarray, freed: list[int]) -> list[int]:
    """Put freed genes back at the model's values while that improves the estimate.

    Each round scores the estimate with each freed gene in turn at the model's value and
    keeps the best if it beats the estimate.

    Returns:
        The genes still freed, in their order.
    """
    while freed and run.left >= len(freed):
        trial = np.repeat(run.x[None], len(freed), axis=0)
        trial[np.arange(len(freed)), freed] = model[freed]
        before = run.x.copy()
        run.score(trial)
        back = [j for j in freed if run.x[j] != before[j]]
        if not back:
            break
        freed = [j for j in freed if j not in back]
    return freed
