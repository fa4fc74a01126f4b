"""Progress of a run on stderr: a live status line on a terminal, one line per pass."""

from __future__ import annotations

import time
from typing import TextIO

from eea.cycle.additions import text
from eea.cycle.hedge import HEDGED
from eea.cycle.problem import Problem
from eea.cycle.record import PassRecord, Progress
from eea.robot.quadruped import SENSOR_NAMES
from eea.robot.start_check import start_report


class Display:
    """Progress on stderr: a live status line on a terminal, one line per pass always."""

    def __init__(self, stream: TextIO, passes: int, quiet: bool) -> None:
        self.stream = stream
        self.passes = passes
        self.quiet = quiet
        self.live = stream.isatty() and not quiet
        self.start = time.monotonic()

    def started(self, problem: Problem) -> None:
        """The run is about to start: its notes (warnings, always) and its start (unless quiet)."""
        for note in problem.notes:
            self.stream.write(f"eea: warning: {note}\n")
        if not self.quiet:
            self.stream.write(f"{start_report(problem.robot).line()}\n")
        self.stream.flush()

    def progress(self, p: Progress) -> None:
        """One generation done: the live status line (on a terminal only)."""
        if self.live:
            self.stream.write(
                f"\r\033[Kpass {p.pass_index}/{self.passes}  {p.phase:<11} "
                f"{p.unit} {p.generation:>3}/{p.generations}  best {p.best_fitness:.6g}"
            )
            self.stream.flush()

    def finished(self, r: PassRecord) -> None:
        """One pass done: its line (unless quiet)."""
        if self.quiet:
            return
        names = r.lag_sensors or SENSOR_NAMES
        lags = " ".join(f"{n}={int(v)}" for n, v in zip(names, r.lags))
        fell = f" FELL at step {r.target_fell}" if r.target_fell >= 0 else ""
        if r.change_detected:
            fell += f"  CHANGED (the champion's retest scored {r.change_score:.3g})"
        if r.change_diagnosis is not None:
            fell += f"  {r.change_diagnosis.said()}"
        if r.added:
            fell += f"  added: {text(r.added)}"
        if r.explored_from != "estimate":
            fell += f"  hedged: explored in the {HEDGED[r.explored_from]}"
        line = (
            f"pass {r.index:>3}/{self.passes}  sim {r.sim_distance:7.3f} m"
            f"{' (the estimate alone: trusted)' if r.trusted else ''}  target "
            f"{r.target_distance:7.3f} m{fell}  best {r.best_target_distance:7.3f} m (pass "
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
