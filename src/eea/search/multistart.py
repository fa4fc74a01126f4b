"""Estimation that gets out of wrong basins (``[estimation] optimizer = "multistart"``).

Why (docs/results/measurements §6): the alternating search (`eea.search.alternating`)
refines one estimate, carried from pass to pass. On targets nobody tuned it for it can
settle in a wrong basin (two bodies' masses traded, every lag right, fitness 0.97 where
the truth scores 1) and never leave it: each pass starts where the last one ended, with a
local step size. This search carries several distinct hypotheses instead and starts a
fresh one every pass, so that a basin found late still gets refined and wins once the
recordings favour it.

A pass, with the budget B of the paper's GA (1550 evaluations):

1. **candidates**: the `HYPOTHESES` distinct estimates carried from the last pass (pass
   1: the middle of every range), and one **restart**: the continuous genes drawn
   uniformly from the prior (the pass's generator), the whole-numbered ones (lags) those
   of the best carried hypothesis. Each is evaluated on the pass's recordings.
2. **refinement**: each candidate gets the alternating search's moves (`alternate`: a
   sweep of every lag, CMA-ES on the continuous genes, a sweep, CMA-ES), with a share of
   B: the best candidate `LEAD_SHARE`, the restart `RESTART_SHARE` (a wide step,
   `RESTART_STEP`), the other carried ones the rest, equally; a share too small for a full
   sweep sweeps a window around each lag.
3. **hypotheses** for the next pass: the candidates' results, best first, without those
   that another, better one makes redundant (`same_basin`), at most `HYPOTHESES`.

The pass spends exactly B. Its "final population" (carried in the run's pass file, so a
resumed run is bit-identical) holds the hypotheses first, best first, then the best other
genomes evaluated: the estimate is its first row, the next pass's hypotheses its first
distinct rows. Works for every parameter kind: lags are swept, everything else is moved
by CMA-ES in gene space.

``optimizer = "multistart_sparse"`` adds a fifth candidate for truths that are mostly the
model (`eea.search.sparse`, `SPARSE_SHARE` of B) and lets every CMA-ES reach the bounds.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from eea.robot.simparams import EstimationSpace
from eea.search.alternating import FIRST_STEP_SIZE, STEP_SIZE, PassSearch, alternate, snap
from eea.search.base import Evaluate, GuidedEvaluate
from eea.search.ga import rank
from eea.search.sparse import forward_select, sparse_start

BUDGET_FACTOR = 1.5
"""Evaluations per pass, as a multiple of the paper GA's (1550): 2325 at the defaults."""
STAGES = 4
"""Progress stages a pass reports: the candidates scored, the lead's moves, the others',
the restart's (fewer candidates merge stages); the sparse search reports one more, its
sparse candidate's."""
HYPOTHESES = 3
"""Distinct estimates carried from pass to pass."""
LEAD_SHARE = 0.5
"""Share of the pass's budget for refining the best candidate."""
RESTART_SHARE = 0.3
"""Share for the restart (the rest goes to the other carried hypotheses, or the lead)."""
SPARSE_SHARE = 0.2
"""Share of the sparse search's candidate (`eea.search.sparse`: the model as it is, its
genes freed one at a time), taken from the other shares in proportion. It spends half
first; the other half goes to the lead unless the candidate then fits at least as well as
the best carried hypothesis did when scored (a truth that is not mostly the model costs
it a tenth of the pass)."""
RESTART_STEP = 0.5
"""CMA-ES's initial step size from a restart (gene units; each range is 2 wide)."""
RESTART_POPULATION = 40
"""CMA-ES's genomes per generation from a restart: a large population sees the landscape's
global shape rather than the nearest basin."""
BASIN = 0.1
"""Two estimates are one hypothesis where their lags agree and no continuous gene differs
by more than this (gene units: 5% of each range)."""
MIN_STEP = 0.01
"""The smallest initial step size of a carried hypothesis's CMA-ES (gene units)."""
STEP_FACTOR = 3.0
"""A carried hypothesis's step size: this many times the typical distance from it of the
last pass's best genomes in its basin (what that pass's search had narrowed down to)."""


def same_basin(space: EstimationSpace, a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two genomes (n,) are one hypothesis: same lags, continuous genes close."""
    va, vb = space.decode(a)[0], space.decode(b)[0]
    lag = space.is_lag
    if not np.array_equal(va[lag], vb[lag]):
        return False
    return bool(np.all(np.abs(a[~lag] - b[~lag]) <= BASIN))


def hypotheses(space: EstimationSpace, genomes: np.ndarray, m: int = HYPOTHESES) -> np.ndarray:
    """The first ``m`` rows of ``genomes`` (best first) that are distinct hypotheses.

    Returns:
        (<= m, n) genomes in their order.
    """
    kept: list[np.ndarray] = []
    for g in np.atleast_2d(genomes):
        if not any(same_basin(space, g, k) for k in kept):
            kept.append(g)
            if len(kept) == m:
                break
    return np.array(kept)


def local_step(space: EstimationSpace, hypothesis: np.ndarray, carried: np.ndarray) -> float:
    """CMA-ES's initial step size around a carried hypothesis (gene units).

    The last pass's best genomes in the hypothesis's basin show how far its search had
    narrowed down: `STEP_FACTOR` times their median RMS distance from it per continuous
    gene, between `MIN_STEP` and the alternating search's `STEP_SIZE`. Without
    neighbours: `STEP_SIZE`.
    """
    cont = ~space.is_lag
    near = [
        g for g in carried if not np.array_equal(g, hypothesis) and same_basin(space, g, hypothesis)
    ]
    if not near or not cont.any():
        return STEP_SIZE
    d = [float(np.sqrt(np.mean((g[cont] - hypothesis[cont]) ** 2))) for g in near]
    return float(np.clip(STEP_FACTOR * np.median(d), MIN_STEP, STEP_SIZE))


def _shares(budget: int, n_carried: int, spent: int, sparse: bool = False) -> list[int]:
    """Evaluations each candidate may spend after its first.

    In order: the lead, each other carried hypothesis, the restart and, with ``sparse``,
    the sparse candidate.
    """
    left = budget - spent
    others = n_carried - 1
    model = int(left * SPARSE_SHARE) if sparse else 0
    scale = 1.0 - SPARSE_SHARE if sparse else 1.0  # x * 1.0 == x: the plain shares exactly
    restart = int(left * RESTART_SHARE * scale)
    other = int(left * (1.0 - LEAD_SHARE - RESTART_SHARE) * scale) // others if others else 0
    lead = left - restart - model - other * others
    return [lead] + [other] * others + [restart] + ([model] if sparse else [])


def multistart_search(
    evaluate: Evaluate | GuidedEvaluate,
    space: EstimationSpace,
    budget: int,
    keep: int,
    rng: np.random.Generator,
    carried: np.ndarray | None = None,
    report: Callable[[int, float], None] = lambda g, f: None,
    sparse: bool = False,
) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Maximise ``evaluate`` from several carried hypotheses and a fresh restart.

    With ``sparse`` (``[estimation] optimizer = "multistart_sparse"``) a fifth candidate
    starts from the model as it is and frees its genes one at a time
    (`eea.search.sparse`), and every CMA-ES reaches the bounds of [-1, 1] (clipped, not
    redrawn: `eea.search.alternating.PassSearch`).

    Args:
        evaluate: (k, n) genomes -> ((k,) fitness, (k,) unstable flags), higher is better,
            and optionally (k,) a guide for CMA-ES (`eea.search.alternating.PassSearch`).
        space: the parameters; whole-numbered ones (lags) are swept on their grid.
        budget: evaluations this pass may spend (at least the number of candidates).
        keep: how many genomes to return at least (the hypotheses come first).
        rng: the pass's generator (the restart point and every CMA-ES seed).
        carried: (m, n) the last pass's final population (hypotheses first), or None in
            pass 1 (the middle of every range).
        report: called with (stage, best fitness): 1 once the candidates are scored, 2-4
            after the lead, the other carried hypotheses and the restart are refined (5
            after the sparse candidate).
        sparse: whether to add the sparse candidate and reach the bounds.

    Returns:
        ``(genomes, fitness, evaluations, unstable)``: the hypotheses then the best other
        genomes evaluated, (keep', n), the estimate first; their fitness; evaluations
        spent (exactly ``budget`` where it allows the moves) and how many were unstable.
    """
    n = space.n_genes
    first = carried is None or len(carried) == 0
    pool = np.zeros((0, n)) if first else snap(space, np.clip(np.asarray(carried, float), -1, 1))
    starts = np.zeros((1, n)) if first else hypotheses(space, pool)
    restart = starts[0].copy()
    cont = ~space.is_lag
    restart[cont] = rng.uniform(-1.0, 1.0, int(cont.sum()))
    seeds = rng.integers(0, 2**31 - 1, size=(HYPOTHESES + 1, 2))
    candidates = [*starts, restart]
    sparse = sparse and bool(cont.any()) and budget >= len(candidates) + 1
    runs = [PassSearch(evaluate, x, budget, reach_bounds=sparse) for x in candidates]
    order = sorted(range(len(starts)), key=lambda i: -runs[i].fx)  # lead first
    if sparse:  # the model as it is, with the lags of the best carried hypothesis
        model = sparse_start(space, pool, starts[order[0]])
        runs.append(PassSearch(evaluate, model, budget, reach_bounds=True))
        sparse_seed = int(rng.integers(0, 2**31 - 1))
    best = max(r.fx for r in runs)
    report(1, best)
    shares = _shares(budget, len(starts), len(runs), sparse)
    steps = [FIRST_STEP_SIZE if first else local_step(space, s, pool) for s in starts]
    if sparse:  # first, so that what it does not need goes to the lead
        run, share = runs[-1], shares.pop()
        run.budget = run.spent + share // 2
        forward_select(run, space, sparse_seed)
        if run.fx >= max(runs[i].fx for i in range(len(starts))):
            run.budget += share - share // 2
            forward_select(run, space, sparse_seed + 1)  # goes on from where it is
        else:
            shares[0] += share - share // 2
        best = max(best, run.fx)
        report(2, best)
    for stage, (i, share) in enumerate(zip([*order, len(starts)], shares), start=2 + sparse):
        run = runs[i]
        run.budget = run.spent + share
        if i == len(starts):  # the restart
            alternate(run, space, RESTART_STEP, tuple(seeds[i]), population=RESTART_POPULATION)
        else:
            alternate(run, space, steps[i], tuple(seeds[i]))
        best = max(best, run.fx)
        report(min(stage, STAGES + sparse), best)
    heads: list[PassSearch] = []
    for r in sorted(runs, key=lambda r: -r.fx):  # stable: ties keep the candidates' order
        if len(heads) < HYPOTHESES and not any(same_basin(space, r.x, h.x) for h in heads):
            heads.append(r)
    all_g = np.concatenate([g for r in runs for g in r.genomes])
    all_f = np.concatenate([f for r in runs for f in r.fitness])
    rest = rank(all_f)[: max(keep, HYPOTHESES)]
    genomes = np.concatenate([np.array([h.x for h in heads]), all_g[rest]])
    fitness = np.concatenate([np.array([h.fx for h in heads]), all_f[rest]])
    spent = sum(r.spent for r in runs)
    unstable = sum(r.unstable for r in runs)
    return genomes[: max(keep, len(heads))], fitness[: max(keep, len(heads))], spent, unstable
