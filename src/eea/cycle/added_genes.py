"""Additions the estimation refines: from the pass after it is added, an addition is a gene.

Why (docs/spec.md §17, the Ant's named target in §10): an addition found after a misfit
(`eea.cycle.additions`) has the value its grids found, 0.9004 of the back hip's gear where
the truth is 0.9. Held there, the declared unknowns fit the trials to 7e-6, never the 1e-8
that trusts an estimate, and exploration never leaves the ensemble. Every kind of the
library is a field the engines write (`eea.cycle.additions.gene`: a servo's kp or a
motor's gear as ``actuator_gain``, a kv, armature, dry friction and the contacts' time
constant as themselves), so after each pass's estimation (the additions held) a second
search, from its result, refines the additions as genes on top of the declared unknowns
(`refined`), and the pass keeps what fits better (passes.csv ``added``, to its last bit).
Searching the genes from the first pass on would start them from an estimate fitted
without the addition: on the weak-servo test that search fitted 0.944 where the held one
fits 0.999. An addition no write can be (`gene` is None) stays a model edit, refitted
after each confirmed misfit.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from eea.cycle.additions import as_change, augmented, gene
from eea.cycle.estimation import estimate
from eea.cycle.problem import Problem
from eea.cycle.trial import Recording
from eea.robot.parameters import Parameter
from eea.robot.reality import Change
from eea.robot.simparams import make_space
from eea.rollout import Engine
from eea.search.base import SearchResult


@dataclass(frozen=True)
class Widened:
    """The estimation's problem with the additions it refines as genes.

    Attributes:
        problem: the run's problem with the other additions written into its model and
            its space widened by one ``actuator_gain`` gene per refined addition, after
            the p declared ones.
        declared: p, the declared unknowns.
        genes: the index in ``added`` of each gene's addition, in gene order.
        added: the additions so far.
        base: (k,) each gene's value in the model (a factor of 1).
    """

    problem: Problem
    declared: int
    genes: tuple[int, ...]
    added: tuple[Change, ...]
    base: np.ndarray

    def wide(self, genomes: np.ndarray | None) -> np.ndarray | None:
        """Genomes (p,) or (n, p) of the declared space with the additions' genes appended.

        Returns:
            (p + k,) or (n, p + k); None for None.
        """
        if genomes is None:
            return None
        g = np.asarray(genomes, np.float64)
        rows = np.atleast_2d(g)
        factors = np.array([self.added[i].value[0] for i in self.genes]) / self.base
        full = np.zeros((1, self.problem.space.n_genes))
        full[0, self.declared :] = factors
        tail = self.problem.space.encode(full)[:, self.declared :]
        out = np.hstack([rows, np.repeat(tail, len(rows), axis=0)])
        return out[0] if g.ndim == 1 else out

    def narrow(self, found: SearchResult) -> tuple[SearchResult, tuple[Change, ...]]:
        """The estimation in the declared space, and the additions with the values it found.

        Each value is the model's times the factor the engines wrote, the same product to
        the bit, so the model with the additions written in (`augmented`) is the
        simulator the search scored.
        """
        p = self.declared
        factors = self.problem.space.decode(found.genome[None])[0][p:]
        added = list(self.added)
        for j, i in enumerate(self.genes):
            c = added[i]
            added[i] = as_change(c.kind, c.name, float(self.base[j] * factors[j]))
        narrowed = dataclasses.replace(
            found,
            genome=found.genome[:p].copy(),
            population=np.atleast_2d(found.population)[:, :p].copy(),
        )
        return narrowed, tuple(added)


def widened(problem: Problem, added: tuple[Change, ...]) -> Widened | None:
    """The estimation's problem with the refinable additions as genes (None: there are none).

    None also where the run declares trial parameters (their space is the declared one's).
    An addition stays a model edit where a declared unknown or another addition writes
    its field (the edits then apply in their order, the later one winning, as before).

    Args:
        problem: the run's problem, without additions.
        added: the additions so far.
    """
    if not added or problem.trials is not None:
        return None
    model = problem.robot.model
    declared = problem.space.parameters
    found = [(i, gene(model, change)) for i, change in enumerate(added)]
    candidates = [(i, q) for i, q in found if q is not None]
    genes: list[tuple[int, Parameter]] = []
    for i, q in candidates:
        others = [p for j, p in candidates if j != i]
        if not any(_same_field(q, d) for d in (*declared, *others)):
            genes.append((i, q))  # two additions on one field stay edits, in their order
    if not genes:
        return None
    chosen = {i for i, _ in genes}
    edits = tuple(c for i, c in enumerate(added) if i not in chosen)
    base_problem = augmented(problem, edits)
    robot = base_problem.robot
    space = make_space(robot, (*declared, *(q for _, q in genes)))
    base = []  # a factor's model value; 1 for the absolute kinds
    for i, q in genes:
        c = added[i]
        if q.kind != "actuator_gain":
            base.append(1.0)
            continue
        a = 0 if c.name == "*" else robot.model.actuator(c.name).id
        column = robot.model.actuator_gainprm if c.kind == "servo_kp" else robot.model.actuator_gear
        base.append(float(column[a, 0]))
    return Widened(
        dataclasses.replace(base_problem, space=space),
        len(declared),
        tuple(i for i, _ in genes),
        added,
        np.array(base),
    )


def _same_field(q: Parameter, declared: Parameter) -> bool:
    """Whether a declared unknown writes the field of an addition's gene."""
    return q.kind == declared.kind and (q.name == declared.name or "*" in (q.name, declared.name))


def refined(
    problem: Problem,
    engine: Engine,
    trials: list[Recording],
    estimated: SearchResult,
    added: tuple[Change, ...],
    rng: np.random.Generator,
    report: Callable[[int, float], None] = lambda g, f: None,
) -> tuple[SearchResult, tuple[Change, ...]]:
    """The pass's estimate and additions, the refinable additions searched as genes.

    Where some addition is refinable (`widened`), the estimation's search runs again in
    the widened space from the pass's estimate and its final population, each with the
    additions' values appended; its result replaces the pass's where it fits better
    (evaluations and rollouts of both searches counted).

    Args:
        problem: the run's problem, without additions.
        engine: the rollout engine.
        trials: the trials the pass's estimation fitted.
        estimated: that estimation, in the model with ``added`` written in.
        added: the additions so far.
        rng: the second search's generator.
        report: called with (generation, best fitness) as the search goes.

    Returns:
        (the estimation in the declared space, the additions with their values).
    """
    wide = widened(problem, added)
    if wide is None:
        return estimated, added
    found = estimate(
        wide.problem,
        engine,
        trials,
        rng,
        wide.wide(estimated.genome),
        report,
        wide.wide(np.atleast_2d(estimated.population)),
    )
    found = dataclasses.replace(
        found,
        evaluations=found.evaluations + estimated.evaluations,
        rollouts=found.rollouts + estimated.rollouts,
        unstable=found.unstable + estimated.unstable,
    )
    if not found.fitness > estimated.fitness:
        return dataclasses.replace(
            estimated,
            evaluations=found.evaluations,
            rollouts=found.rollouts,
            unstable=found.unstable,
        ), added
    return wide.narrow(found)
