"""Progress of a run on stderr: a live status line on a terminal, one line per pass."""

from __future__ import annotations

import time
from typing import TextIO

from eea.cycle.algorithm import PassRecord, Progress
from eea.robot.quadruped import SENSOR_NAMES


class Display:
    """Progress on stderr: a live status line on a terminal, one line per pass always."""

    def __init__(self, stream: TextIO, passes: int, quiet: bool) -> None:
        self.stream = stream
        self.passes = passes
        self.quiet = quiet
        self.live = stream.isatty() and not quiet
        self.start = time.monotonic()

    def progress(self, p: Progress) -> None:
        """One generation done: the live status line (on a terminal only)."""
        if self.live:
            self.stream.write(
                f"\r\033[Kpass {p.pass_index}/{self.passes}  {p.phase:<11} "
                f"generation {p.generation:>3}/{p.generations}  best {p.best_fitness:.6g}"
            )
            self.stream.flush()

    def finished(self, r: PassRecord) -> None:
        """One pass done: its line (unless quiet)."""
        if self.quiet:
            return
        lags = " ".join(f"{n}={int(v)}" for n, v in zip(SENSOR_NAMES, r.lags))
        line = (
            f"pass {r.index:>3}/{self.passes}  sim {r.sim_distance:7.3f} m"
            f"{' (the estimate alone: trusted)' if r.trusted else ''}  target "
            f"{r.target_distance:7.3f} m  best {r.best_target_distance:7.3f} m (pass "
            f"{r.best_pass}{_retested(r)})  "
            f"estimation {r.estimation.fitness:.5f} {r.estimate_status}  "
            f"lags {lags}  "
            f"[{time.monotonic() - self.start:.0f} s]"
        )
        self.stream.write(("\r\033[K" if self.live else "") + line + "\n")
        self.stream.flush()


def _retested(r: PassRecord) -> str:
    """`` x3 +-0.12`` where the champion is a mean over several trials, else nothing."""
    if r.best_target_trials > 1:
        return f" x{r.best_target_trials} +-{r.best_target_sd:.2f}"
    return ""
