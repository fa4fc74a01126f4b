"""The alternating moves of the estimation's multistart search (`eea.search.multistart`).

Why (docs/spec.md §7, measured in docs/results/measurements §5): the lags change the
closed loop, so a search that moves lags and masses together (the GA, CMA-ES with its
integer margin) keeps jumping between basins and never refines the masses, while the
masses alone, with the lags right, form a landscape CMA-ES climbs to the truth in about
two thousand evaluations. So each pass alternates two moves on one estimate ``x``:

* **sweep**: for every whole-numbered gene (a lag), in gene order, every value of its grid
  with the other genes at ``x``, in one batch; ``x`` takes the best if it beats ``x``
  (the paper's 8 lags of 0..20 steps: 168 evaluations a sweep). A sweep may spend at most
  a quarter of the budget; where the full grids cost more, each gene tries the values
  within a window around its current value that fits;
* **CMA-ES** (the `cmaes` library's CMA) over the continuous genes only, the whole-numbered
  ones held at ``x``'s values: mean ``x``, step size 0.3 gene units (0.5 in pass 1, from
  the middle of every range), population 20; ``x`` takes every better genome it finds.
  Its genomes stay inside [-1, 1] by the `cmaes` library's bounds (it redraws a genome
  until it lies inside), or, with ``reach_bounds`` (`PassSearch`, the sparse multistart
  search), by clipping: a genome drawn outside is evaluated on the bound and told to
  CMA-ES there, so a best that lies on a bound (a mass the model has right, 0 kg added)
  is reached exactly, where redrawing never reaches it and pushes the mean away from it.

One hypothesis's share of a pass (`alternate`): evaluate ``x`` on the pass's recordings,
sweep, CMA-ES on half of what is left, sweep, CMA-ES on the rest (the same one going on,
or a fresh one from ``x`` where the sweep moved it; its last, partial generation drawn but
not told): exactly its budget. On one estimate alone these moves stay in a wrong basin
where the multistart search's restarts leave it (docs/spec.md §7).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from cmaes import CMA

from eea.robot.simparams import EstimationSpace
from eea.search.base import Evaluate, GuidedEvaluate

STEP_SIZE = 0.3
"""CMA-ES's initial step size around an estimate (gene units; each range is 2 wide)."""
FIRST_STEP_SIZE = 0.5
"""Its step size in pass 1, from the middle of every range."""
LAMBDA = 20
"""CMA-ES's genomes per generation."""
SWEEP_SHARE = 4
"""A sweep spends at most 1 / SWEEP_SHARE of the pass's budget."""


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


def snap(space: EstimationSpace, genomes: np.ndarray) -> np.ndarray:
    """Whole-numbered genes moved onto their grid (the genes their decoded value has).

    Args:
        space: the parameters.
        genomes: (k, n) or (n,) genes in [-1, 1].

    Returns:
        Genes of the same shape, continuous genes unchanged.
    """
    g = np.array(genomes, dtype=np.float64)
    whole = space.is_lag & (space.high > space.low)
    on_grid = space.encode(space.decode(g))  # decode rounds the lags: the one rounding rule
    g[..., whole] = on_grid.reshape(g.shape)[..., whole]
    return g


def sweep_grids(space: EstimationSpace, x: np.ndarray, budget: int) -> list[tuple[int, np.ndarray]]:
    """The values each whole-numbered gene tries in a sweep around ``x``.

    Args:
        space: the parameters.
        x: (n,) the current estimate (whole-numbered genes on their grid).
        budget: the most evaluations the sweep may spend.

    Returns:
        (gene index, (v,) genes to try) per whole-numbered gene with a range, in gene order;
        empty where even one neighbour each does not fit.
    """
    span = (space.high - space.low).astype(np.int64)
    genes = [j for j in np.flatnonzero(space.is_lag) if span[j] > 0]
    if not genes:
        return []
    if sum(int(span[j]) + 1 for j in genes) <= budget:
        width = int(span.max())
    else:
        width = (budget // len(genes) - 1) // 2
        if width < 1:
            return []
    grids = []
    for j in genes:
        now = int(np.rint((x[j] + 1.0) / 2.0 * span[j]))
        values = np.arange(max(0, now - width), min(int(span[j]), now + width) + 1)
        grids.append((int(j), values / span[j] * 2.0 - 1.0))
    return grids


class PassSearch:
    """One pass's bookkeeping: the estimate, the budget, everything evaluated.

    ``evaluate`` returns the fitness and the unstable flags, and may return a guide too
    (`GuidedEvaluate`): CMA-ES then ranks genomes by the guide, while the estimate ``x``
    is always the genome of best fitness. With ``reach_bounds`` CMA-ES's genomes are
    clipped onto [-1, 1] instead of redrawn inside it (see the module's notes).
    """

    def __init__(
        self,
        evaluate: Evaluate | GuidedEvaluate,
        x: np.ndarray,
        budget: int,
        reach_bounds: bool = False,
    ) -> None:
        self.evaluate = evaluate
        self.reach_bounds = reach_bounds
        self.budget = budget
        self.spent = 0
        self.unstable = 0
        self.genomes: list[np.ndarray] = []
        self.fitness: list[np.ndarray] = []
        self.guides: list[np.ndarray] = []
        self.x = x.copy()
        self.fx = -np.inf
        self.gx = -np.inf
        self.optimizer: CMA | None = None
        self.held = x.copy()
        self.score(x[None])

    def score(self, genomes: np.ndarray) -> np.ndarray:
        """Evaluate (k, n) genomes; ``x`` takes the best if better.

        Returns:
            (k,) what CMA-ES ranks them by: the guide where ``evaluate`` gives one, else
            the fitness; -inf for unstable ones.
        """
        out = self.evaluate(genomes)
        f, bad = out[0], np.asarray(out[1], dtype=bool)
        f = np.where(bad | ~np.isfinite(f), -np.inf, np.asarray(f, dtype=np.float64))
        g = f if len(out) < 3 else np.where(np.isfinite(f), np.asarray(out[2], float), -np.inf)
        self.spent += len(genomes)
        self.unstable += int(bad.sum())
        self.genomes.append(genomes)
        self.fitness.append(f)
        self.guides.append(g)
        i = int(np.argmax(f))
        if f[i] > self.fx:
            self.x, self.fx, self.gx = genomes[i].copy(), float(f[i]), float(g[i])
        return g

    def best_guided(self, since: int) -> tuple[np.ndarray, float]:
        """The genome of best guide among the batches scored from batch ``since`` on.

        Returns:
            ((n,) the genome, its guide); the first of equals.
        """
        g = np.concatenate(self.guides[since:])
        i = int(np.argmax(g))
        return np.concatenate(self.genomes[since:])[i].copy(), float(g[i])

    @property
    def left(self) -> int:
        """Evaluations the pass may still spend."""
        return self.budget - self.spent

    def sweep(self, space: EstimationSpace, cap: int) -> bool:
        """One sweep of every whole-numbered gene; whether ``x`` moved."""
        before = self.x.copy()
        for j, values in sweep_grids(space, self.x, min(cap, self.left)):
            trial = np.tile(self.x, (len(values), 1))
            trial[:, j] = values
            self.score(trial)
        return not np.array_equal(before, self.x)

    def cma(
        self,
        cont: np.ndarray,
        step: float,
        evaluations: int,
        seed: int,
        fresh: bool = True,
        use_rest: bool = False,
        population: int = LAMBDA,
        start: np.ndarray | None = None,
    ) -> None:
        """CMA-ES over the genes ``cont``, the others held at ``x``, for ``evaluations``.

        A fresh CMA-ES starts from ``x`` (or ``start``, (n,), its other genes held too)
        with ``step``; otherwise the last one goes on (its held genes have not moved).
        Whole generations; with ``use_rest`` the remainder is drawn from the final search
        distribution and evaluated too (not told), so that the pass spends its budget.
        """
        new = fresh or self.optimizer is None
        lam = min(population, evaluations)
        if len(cont) == 0 or (new and lam < 4):
            return
        if new:
            self.held = (self.x if start is None else start).copy()
            bounds = None if self.reach_bounds else np.tile([-1.0, 1.0], (len(cont), 1))
            self.optimizer = CMA(
                mean=self.held[cont], sigma=step, bounds=bounds, seed=seed, population_size=lam
            )
        lam = self.optimizer.population_size
        generations, rest = divmod(evaluations, lam)
        for g in range(generations + (1 if use_rest and rest else 0)):
            size = lam if g < generations else rest
            z = np.array([self.optimizer.ask() for _ in range(size)])  # (size, c)
            inside = np.clip(z, -1.0, 1.0)
            trial = np.tile(self.held, (size, 1))
            trial[:, cont] = inside
            f = self.score(trial)
            if size == lam:  # with reach_bounds, told where they were evaluated
                told = inside if self.reach_bounds else z
                self.optimizer.tell(list(zip(told, to_minimise(f))))


def alternate(
    run: PassSearch,
    space: EstimationSpace,
    step: float,
    seeds: tuple[int, int],
    report: Callable[[int, float], None] = lambda g, f: None,
    population: int = LAMBDA,
) -> None:
    """Sweep, CMA-ES on half of what is left, sweep, CMA-ES on the rest of ``run``'s budget.

    Args:
        run: the search so far (its estimate already evaluated).
        space: the parameters.
        step: CMA-ES's initial step size (gene units).
        seeds: the two CMA-ES runs' seeds.
        report: called with (stage, best fitness) after stages 2-5.
        population: CMA-ES's genomes per generation.
    """
    cont = np.flatnonzero(~space.is_lag)
    cap = run.budget // SWEEP_SHARE
    run.sweep(space, cap)
    report(2, run.fx)
    sweep_reserve = sum(len(v) for _, v in sweep_grids(space, run.x, cap))
    run.cma(cont, step, (run.left - sweep_reserve) // 2, seeds[0], population=population)
    report(3, run.fx)
    moved = run.sweep(space, cap)
    report(4, run.fx)
    run.cma(cont, step, run.left, seeds[1], fresh=moved, use_rest=True, population=population)
    if len(cont) == 0:
        while run.left > 0 and run.sweep(space, run.left):
            pass
    report(5, run.fx)
