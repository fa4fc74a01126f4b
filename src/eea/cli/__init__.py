"""The ``eea`` command: the parser, one module per command group, and `main`.

Layer 9, the top: the only place that prints. Every user error becomes one line on
stderr and exit status 2, without a traceback. May import every layer below.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Sequence

from eea.cli.analyse import cmd_bench, cmd_estimate, cmd_sensitivity
from eea.cli.outputs import cmd_config, cmd_export, cmd_model, cmd_video
from eea.cli.parser import build_parser
from eea.cli.replicate import cmd_compare, cmd_replicate, cmd_report
from eea.cli.run import cmd_resume, cmd_run, cmd_target
from eea.errors import EeaError, Stopped
from eea.rollout import quiet_mujoco_warnings

COMMANDS = {
    "run": cmd_run,
    "resume": cmd_resume,
    "target": cmd_target,
    "replicate": cmd_replicate,
    "report": cmd_report,
    "estimate": cmd_estimate,
    "export": cmd_export,
    "video": cmd_video,
    "compare": cmd_compare,
    "sensitivity": cmd_sensitivity,
    "config": cmd_config,
    "model": cmd_model,
    "bench": cmd_bench,
}


def _stop(signum: int, frame: object) -> None:
    raise Stopped()


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``eea`` command.

    Exit status: 0 done; 2 a user error (bad input, a directory in use, a failed target
    trial); 3 the machine failed a write (disk full, read-only, permission, I/O); 130 and
    143 stopped by Ctrl-C (SIGINT) or SIGTERM. Each with one line on stderr, no traceback.
    """
    args = build_parser().parse_args(argv)
    quiet_mujoco_warnings()  # stdout carries data (eea target's JSON): warnings stay off it
    try:
        previous = signal.signal(signal.SIGTERM, _stop)
    except ValueError:  # not the main thread: leave signals alone
        previous = None
    try:
        return COMMANDS[args.command](args)
    except EeaError as err:
        print(f"eea: error: {err}", file=sys.stderr)
        return int(getattr(err, "exit_status", 2))
    except OSError as err:  # a failure of the machine outside the run's own writes
        where = f" {str(err.filename)!r}" if err.filename else ""
        print(f"eea: error:{where} {err.strerror or err} (errno {err.errno})", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("eea: interrupted (Ctrl-C)", file=sys.stderr)
        return 130
    except Stopped:
        print("eea: stopped by SIGTERM", file=sys.stderr)
        return 143
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


__all__ = ["main"]
