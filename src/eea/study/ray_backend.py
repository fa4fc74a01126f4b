"""Replications on a Ray cluster (``eea replicate --ray [ADDRESS]``, ``pip install 'eea[ray]'``).

Each run (with its baselines) is one Ray task, retried by Ray if its worker dies. Workers
need not share a disk with the driver: a task receives the files its run directory already
holds (a resumed run), works in a temporary directory of its own, and returns every file of
the finished run; the driver writes them into ``DIR/run_NNN/`` (the checkpoint last, each
file atomically), exactly the files a local replication writes. A run's results depend on
its seed only, so a retried task, another worker or another machine gives the same files.

Starting a cluster: ``ray start --head`` on one machine, ``ray start --address HEAD:6379``
on the others (every machine with eea installed), then ``eea replicate ... --ray auto`` on
one of them; ``--ray`` alone (``local``) starts a Ray instance on this machine.
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from eea.errors import EeaError
from eea.runs.lock import LOCK_NAME, acquire, release
from eea.runs.store import atomic_write
from eea.study.one_run import one_run, run_dir, run_failed

MAX_RETRIES = 3
"""Attempts Ray makes after a task's worker died (a killed process, a lost node)."""
FILES_LAST = ("checkpoint.json",)
"""Written after every other file of a run, so a partial copy never looks checkpointed."""


def _files(root: Path) -> dict[str, bytes]:
    """Every file under ``root``, by path relative to it (temporary files left out)."""
    return {
        str(p.relative_to(root)): p.read_bytes()
        for p in sorted(root.rglob("*"))
        if p.is_file() and not p.name.endswith(".tmp") and p.name != LOCK_NAME
    }


def run_task(
    index: int, text: str, target_text: str, name: str, baselines: bool, files: dict[str, bytes]
) -> dict[str, bytes]:
    """A Ray task: run (or resume) run ``index`` in a scratch directory; return its files."""
    with tempfile.TemporaryDirectory(prefix="eea-ray-") as scratch:
        run = run_dir(Path(scratch), index)
        for rel, data in files.items():
            (run / rel).parent.mkdir(parents=True, exist_ok=True)
            (run / rel).write_bytes(data)
        one_run(scratch, text, target_text, name, index, baselines)
        return _files(run)


def _write_run(run: Path, files: dict[str, bytes]) -> None:
    """Lay a finished run's files into its directory, the checkpoint last."""
    order = sorted(files, key=lambda rel: (Path(rel).name in FILES_LAST, rel))
    for rel in order:
        target = run / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(target, files[rel])


def run_on_ray(
    out: Path,
    todo: list[int],
    job: tuple[str, str, str, bool],
    address: str,
    report: Callable[[int, int], None],
) -> None:
    """Run the runs ``todo`` of the replication in ``out`` as Ray tasks.

    Raises:
        EeaError: if Ray is not installed or cannot connect, or a run failed (finished
            runs are kept, and the same command resumes the others).
    """
    try:
        import ray
    except ImportError:
        raise EeaError("--ray needs Ray: pip install 'eea[ray]'") from None
    started_here = not ray.is_initialized()
    if started_here:
        try:
            ray.init(
                address=None if address == "local" else address,
                include_dashboard=False,
                log_to_driver=False,
                configure_logging=False,
            )
        except Exception as err:  # noqa: BLE001 - any failure to connect is one line
            why = (str(err).strip().splitlines() or [type(err).__name__])[0][:200]
            raise EeaError(f"--ray {address}: cannot start or join Ray ({why})") from None
    held: list[Path] = []
    try:
        task = ray.remote(max_retries=MAX_RETRIES, num_cpus=1)(run_task)
        text, target_text, name, baselines = job
        index = {}
        for i in todo:  # the driver holds each run's directory until its files are back
            run = run_dir(out, i)
            run.mkdir(parents=True, exist_ok=True)
            acquire(run, "run directory")
            held.append(run)
            files = _files(run) if (run / "checkpoint.json").exists() else {}
            ref = task.remote(i, text, target_text, name, baselines, files)
            index[ref] = i
        pending = list(index)
        parallel = max(1, int(ray.cluster_resources().get("CPU", 1)))
        while pending:
            ready, pending = ray.wait(pending, num_returns=1, timeout=2.0)
            for ref in ready:
                try:
                    files = ray.get(ref)
                except Exception as err:  # noqa: BLE001 - a task's failure, reported in one line
                    for other in pending:
                        ray.cancel(other, force=True)
                    cause = getattr(err, "cause", None) or err
                    raise run_failed(out, index[ref], cause) from None
                run = run_dir(out, index[ref])
                if not (run / "checkpoint.json").exists():  # stopped before a checkpoint
                    for p in run.iterdir():
                        if p.name != LOCK_NAME:
                            shutil.rmtree(p) if p.is_dir() else p.unlink()
                _write_run(run, files)
                release(run)
                held.remove(run)
            report(len(pending), parallel)
    finally:
        for run in held:
            release(run)
        if started_here:
            ray.shutdown()
