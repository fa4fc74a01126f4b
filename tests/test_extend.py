"""Extending a finished run and its baselines: more passes and more controllers later give
what asking for them from the start gives, bit for bit; what cannot be extended is refused."""

from __future__ import annotations

from eea.cli import main
from eea.config import from_dict
from eea.cycle.problem import Problem
from eea.rollout import make_engine
from eea.runs.targets import SimulatedTarget, load_target
from eea.study.baselines import baselines_complete, run_baselines
from eea.study.noisy_targets import with_noise
from eea.study.one_run import ensure_baselines
from eea.study.random_targets import draw_targets, record_run
from tests.helpers import eea, tiny_run
from tests.test_equal_trials import TINY as EQUAL

RUN = (
    "[run]\npasses = {passes}\nseed = 6\nthreads = 1\n{extra}\n[exploration]\npopulation = 8\n"
    "generations = 2\nsteps = 60\n[estimation]\npopulation = 8\ngenerations = 2\n"
)


def _files(run) -> dict[str, bytes]:
    return {
        p.relative_to(run).as_posix(): p.read_bytes()
        for p in sorted(run.rglob("*"))
        if p.is_file() and p.name not in (".eea.lock", "checkpoint.json")
    }


def test_a_finished_run_extended_is_the_run_that_asked_for_more(tmp_path):
    whole = tiny_run(tmp_path, RUN.format(passes=3, extra=""), "whole")
    short = tiny_run(tmp_path, RUN.format(passes=2, extra=""), "short")
    assert (short / "passes.csv").read_bytes() != (whole / "passes.csv").read_bytes()
    assert main(["resume", str(short), "--passes", "3", "--quiet"]) == 0
    assert _files(short) == _files(whole)  # passes, trials, ledger and config.toml alike
    assert main(["resume", str(short), "--quiet"]) == 0  # now finished at 3: nothing to do
    assert _files(short) == _files(whole)


def test_fewer_passes_than_done_or_an_early_stop_is_refused_and_nothing_changes(tmp_path):
    run = tiny_run(tmp_path, RUN.format(passes=2, extra=""), "run")
    before = _files(run)
    for bad, words in (
        ("1", "--passes must be >= 2, the passes this run has done; got 1"),
        ("10000", "--passes must be an integer in [1, 9999], got 10000"),
    ):
        done = eea("resume", str(run), "--passes", bad)
        assert done.returncode != 0 and "Traceback" not in done.stderr
        assert done.stderr.strip().splitlines() == [f"eea: error: {words}"]
        assert _files(run) == before
    # the estimation stalls within 4 passes here, so the run stops early
    stopped = tiny_run(tmp_path, RUN.format(passes=4, extra="stall_passes = 1"), "stopped")
    n = len((stopped / "passes.csv").read_text().splitlines()) - 1
    assert n < 4
    kept = _files(stopped)
    done = eea("resume", str(stopped), "--passes", "5")
    assert done.returncode != 0 and f"stopped early after pass {n} " in done.stderr
    assert _files(stopped) == kept
    # the benchmarks' path leaves it as it is (as a replication does), instead of failing
    more = from_dict({"run": {"passes": 5, "stall_passes": 1, "seed": 6, "threads": 1}})
    spec = load_target("paper", more.estimation.max_lag)
    assert record_run(stopped, Problem.build(more), spec, make_engine("numpy", 1)) == stopped
    assert _files(stopped) == kept


TINY = {**EQUAL, "baselines": {**EQUAL["baselines"], "no_estimation_trials": 3}}
"""test_equal_trials.py's tiny configuration, with best of 3 in every best-of-N baseline."""


def test_best_of_n_baselines_extended_are_the_ones_that_asked_for_more(engine):
    # a noisy target draws each trial's noise from its index, so an extension that tried
    # its new controllers as trials 1, 2, ... again (or one too far) would differ
    spec = with_noise(load_target("paper"), 1.0)  # the realistic level
    whole_problem = Problem.build(from_dict(TINY))
    fewer = {**TINY, "baselines": {**TINY["baselines"], "no_estimation_trials": 1, "best_of": 2}}
    few_problem = Problem.build(from_dict(fewer))
    truth = spec.simulator(whole_problem.robot)

    def baselines(problem, done=None):
        target = lambda: SimulatedTarget(problem.robot, spec, engine)  # noqa: E731
        return run_baselines(problem, engine, target, 1.0, truth=truth, done=done)

    whole = baselines(whole_problem)
    few = baselines(few_problem)
    assert few["domain_randomisation"]["trials"] == few["oracle"]["trials"] == 2
    assert not baselines_complete(few, whole_problem.config.baselines, truth=True)
    assert baselines_complete(few, few_problem.config.baselines, truth=True)
    extended = baselines(whole_problem, done=few)
    assert extended == whole and list(extended) == list(whole)  # in the same order too
    for name, n in (("no_estimation", 3), ("domain_randomisation", 3), ("oracle", 3)):
        assert extended[name]["trials"] == len(extended[name]["target_distances"]) == n
    assert baselines_complete(extended, whole_problem.config.baselines, truth=True)


def test_a_run_and_its_baselines_extended_equal_the_pair_that_asked_for_more(tmp_path):
    # the equal-trials benchmark's path (examples/experiments/equal_trials.py --trials)
    def pair(out, trials):
        config = from_dict({**TINY, "run": {**TINY["run"], "passes": trials}}).replace(
            "baselines", best_of=trials, no_estimation_trials=trials
        )
        problem, engine = Problem.build(config), make_engine("numpy", 1)
        spec = draw_targets(problem, 1, 2026)[0]
        ensure_baselines(record_run(out, problem, spec, engine), config, spec, engine)

    pair(tmp_path / "whole", 3)
    pair(tmp_path / "extended", 2)
    before = _files(tmp_path / "extended")
    pair(tmp_path / "extended", 3)
    after = _files(tmp_path / "extended")
    assert before["baselines.json"] != after["baselines.json"]
    assert after == _files(tmp_path / "whole")
    pair(tmp_path / "extended", 2)  # asked for fewer than it has: left as it is
    assert _files(tmp_path / "extended") == after


REPLICATION = (
    "[run]\npasses = {n}\nthreads = 1\n[exploration]\npopulation = 8\ngenerations = 2\n"
    "steps = 60\n[estimation]\npopulation = 8\ngenerations = 2\n[baselines]\nbest_of = {n}\n"
    "no_estimation_trials = {n}\ntarget_generations = 1\nnoise_simulators = 2\n"
)


def _replication(root, name: str, n: int) -> int:
    (root / f"{name}_{n}.toml").write_text(REPLICATION.format(n=n))
    args = ["replicate", "--out", str(root / name), "--config", str(root / f"{name}_{n}.toml")]
    return main([*args, "--runs", "2", "--workers", "1", "--quiet", "--no-report"])


def test_a_replication_extended_is_the_one_that_asked_for_more(tmp_path, capsys):
    assert _replication(tmp_path, "whole", 3) == 0
    assert not (tmp_path / "whole" / "report.md").exists()  # --no-report: runs only
    assert _replication(tmp_path, "extended", 2) == 0
    assert _replication(tmp_path, "extended", 3) == 0
    for name in ("config.toml", "replication.json"):
        got, want = (tmp_path / "extended" / name), (tmp_path / "whole" / name)
        assert got.read_bytes() == want.read_bytes()
    for run in ("run_000", "run_001"):
        got, want = _files(tmp_path / "extended" / run), _files(tmp_path / "whole" / run)
        assert got.pop("timing.json") and want.pop("timing.json")  # wall times
        assert got == want
    capsys.readouterr()
    assert _replication(tmp_path, "extended", 2) == 2  # shortened: refused, in one line
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "eea: error: [run] passes = 2 is fewer than this replication's 3; a replication can "
        "be extended, not shortened (choose a new directory)"
    ]
