"""The benchmark of random hidden targets: drawn from the prior, scored against the truth."""

from __future__ import annotations

import numpy as np

from eea.config import Config
from eea.cycle.problem import Problem
from eea.rollout import make_engine
from eea.runs.targets import SimulatedTarget
from eea.study.random_targets import draw_targets, summary, target_from_values, trapped


def test_targets_are_drawn_from_the_prior_reproducibly(robot):
    problem = Problem.build(Config(), robot)
    space = problem.space
    ten = draw_targets(problem, 10, seed=4)
    assert [t.name for t in ten[:2]] == ["random_4_000", "random_4_001"]
    truths = np.array([t.truth(robot, space) for t in ten])
    assert (truths >= space.low).all() and (truths <= space.high).all()
    assert np.array_equal(truths[:, space.is_lag], np.rint(truths[:, space.is_lag]))
    assert len({tuple(t) for t in truths}) == 10  # ten different robots
    again = draw_targets(problem, 3, seed=4)  # target k does not depend on how many
    assert np.array_equal(np.array([t.truth(robot, space) for t in again]), truths[:3])
    assert not np.array_equal(draw_targets(problem, 1, seed=5)[0].truth(robot, space), truths[0])


def test_a_target_made_from_values_has_them_as_its_truth_and_fits_exactly(robot):
    problem = Problem.build(Config(), robot)
    space = problem.space
    values = space.decode(np.linspace(-0.9, 0.9, space.n_genes))[0]
    spec = target_from_values(problem, values, "t")
    assert np.allclose(spec.truth(robot, space), values, rtol=0, atol=1e-12)
    engine = make_engine("auto", 1)
    recording = SimulatedTarget(robot, spec, engine).trial(np.full(68, 0.3), 20)
    from eea.cycle.scoring import estimation_fitness

    fit, _ = estimation_fitness(problem, engine, [recording])(space.encode(values))
    assert fit[0] == 1.0  # the truth reproduces its own trial exactly


def _run(errors, fitness, truth_fitness=1.0, lags_exact=True):
    return {
        "passes": [
            {
                "pass": i + 1,
                "fitness": f,
                "truth_fitness": truth_fitness,
                "mean_mass_error": e,
                "lags_exact": lags_exact,
                "max_relative_error": e / 3.0,
            }
            for i, (e, f) in enumerate(zip(errors, fitness))
        ],
        "seconds": 2.0 * len(errors),
    }


def test_the_summary_counts_what_the_goals_ask_for():
    good = _run([0.5, 0.1, 0.04, 0.02, 0.01, 0.01], [0.99, 0.999, 1, 1, 1, 1])
    trap = _run([0.9, 0.8, 0.8, 0.7, 0.7, 0.7], [0.98, 0.98, 0.98, 0.98, 0.97, 0.97])
    assert trapped(trap["passes"][4]) and not trapped(good["passes"][4])
    s = summary([good, trap, good], trials=(3, 5), trap_from=5)
    assert s["runs"] == 3
    assert s["3"]["median"] == 0.04 and s["3"]["worst"] == 0.8
    assert s["5"]["median"] == 0.01 and np.isclose(s["5"]["p90"], 0.01 + 0.8 * (0.7 - 0.01))
    assert s["5"]["close"] == 2 / 3  # within 5% of the 3-kg range: 0.15 kg
    assert s["3"]["within"] == 2 / 3 and s["5"]["within"] == 2 / 3  # 0.04 kg counts, 0.8 not
    assert s["trapped_runs"] == 1 / 3 and s["trapped_passes"] == 2 / 6
    assert s["seconds_per_pass"] == 2.0


def test_a_replay_variant_is_scored_by_its_own_and_the_closed_loop_fitness(tmp_path):
    from eea.study.random_targets import chain_scores
    from tests.helpers import tiny_run

    run = tiny_run(
        tmp_path,
        "[run]\npasses = 2\nseed = 3\nthreads = 1\n[exploration]\npopulation = 12\n"
        "generations = 2\nsteps = 60\n[estimation]\npopulation = 12\ngenerations = 3\n",
    )
    engine = make_engine("auto", 1)
    closed = chain_scores(run, engine, "multistart+closed_loop", 2)
    replay = chain_scores(run, engine, "multistart+replay", 2)
    assert replay["optimizer"] == "multistart+replay"
    assert all("closed_loop_fitness" not in p for p in closed["passes"])
    for p in replay["passes"]:
        assert p["truth_fitness"] == 1.0 and p["closed_loop_truth_fitness"] == 1.0
        assert p["closed_loop_fitness"] <= 1.0
    assert replay["passes"][0]["fitness"] != closed["passes"][0]["fitness"]  # another search


def test_trapped_by_the_closed_loop_fitness_where_the_search_replayed():
    row = {"fitness": 1.0, "truth_fitness": 1.0, "lags_exact": True}
    assert not trapped(row, closed_loop=True)  # a closed-loop search: its own fitness
    row |= {"closed_loop_fitness": 0.99, "closed_loop_truth_fitness": 1.0}
    assert not trapped(row) and trapped(row, closed_loop=True)
    s = summary([{"passes": [row] * 6, "seconds": 1.0}], trials=(3,))
    assert s["trapped_runs"] == 0.0 and s["trapped_runs_closed_loop"] == 1.0


def test_sparse_targets_change_one_to_three_unknowns_and_keep_the_rest_as_the_model_has_them():
    from eea.config import Config
    from eea.study.random_targets import draw_sparse_targets

    problem = Problem.build(Config())
    targets = draw_sparse_targets(problem, 12, 2026)
    assert targets[3] == draw_sparse_targets(problem, 4, 2026)[3]  # target k: the same
    counts = []
    for t in targets:
        truth = t.truth(problem.robot, problem.space)
        changed = np.flatnonzero(truth != 0)  # the quadruped's defaults: 0 kg added, lag 0
        counts.append(len(changed))
        assert all(problem.space.low[i] <= truth[i] <= problem.space.high[i] for i in changed)
    assert max(counts) <= 3 and len(set(counts)) >= 2  # (a drawn lag may be 0: not changed)
    assert t.name.startswith("sparse_2026_")
