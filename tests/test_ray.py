"""Replications on Ray: the same files as on the process pool, a killed task retried."""

from __future__ import annotations

from pathlib import Path

import pytest

from eea.cli import main

ray = pytest.importorskip("ray", reason="Ray is the optional extra eea[ray]")
# one local Ray cluster at a time: with pytest-xdist these tests share one worker
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("ray")]

TINY = (
    "[run]\npasses = 2\n[exploration]\npopulation = 8\ngenerations = 2\nsteps = 40\n"
    "[estimation]\npopulation = 8\ngenerations = 2\n[baselines]\nno_estimation_trials = 1\n"
    "target_generations = 2\nnoise_simulators = 2\n"
)


def run_files(out: Path) -> dict[str, bytes]:
    """Every file of every run, but the wall times."""
    return {
        str(p.relative_to(out)): p.read_bytes()
        for p in sorted(out.glob("run_*/**/*"))
        if p.is_file() and p.name != "timing.json"
    }


@pytest.fixture(scope="module")
def local_ray():
    import os

    os.environ.pop("EEA_FAULT", None)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    yield
    ray.shutdown()


def replicate(out: Path, cfg: Path, *extra: str) -> int:
    return main(
        [
            "replicate",
            "--out",
            str(out),
            "--config",
            str(cfg),
            "--runs",
            "2",
            "--seed",
            "5",
            "--workers",
            "2",
            "--quiet",
            *extra,
        ]
    )


def test_ray_replication_equals_the_process_pool_file_for_file(tmp_path, local_ray):
    cfg = tmp_path / "c.toml"
    cfg.write_text(TINY)
    assert replicate(tmp_path / "pool", cfg, "--no-report") == 0
    assert replicate(tmp_path / "ray", cfg, "--ray", "--no-report") == 0
    pool, on_ray = run_files(tmp_path / "pool"), run_files(tmp_path / "ray")
    assert pool.keys() == on_ray.keys() and len(pool) > 10
    assert pool == on_ray


def test_a_task_killed_mid_run_is_retried_and_gives_the_same_files(
    tmp_path, local_ray, monkeypatch
):
    cfg = tmp_path / "c.toml"
    cfg.write_text(TINY)
    assert replicate(tmp_path / "pool", cfg, "--no-report") == 0
    marker = tmp_path / "killed-once"
    # the first worker to reach pass 2's estimation dies (SIGKILL); Ray retries the task
    monkeypatch.setenv("EEA_FAULT", "estimation:2:1")
    monkeypatch.setenv("EEA_FAULT_ONCE", str(marker))
    ray.shutdown()  # restart so that the workers inherit the fault
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    assert replicate(tmp_path / "ray", cfg, "--ray", "--no-report") == 0
    assert marker.exists()  # a worker was killed
    assert run_files(tmp_path / "ray") == run_files(tmp_path / "pool")
