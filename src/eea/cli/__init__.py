"""The ``eea`` command: the parser, one module per command group, and `main`.

Layer 9, the top: the only place that prints. Every user error becomes one line on
stderr and exit status 2, without a traceback. May import every layer below.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from eea.cli.analyse import cmd_bench, cmd_estimate, cmd_sensitivity
from eea.cli.outputs import cmd_config, cmd_export, cmd_model, cmd_video
from eea.cli.parser import build_parser
from eea.cli.replicate import cmd_compare, cmd_replicate, cmd_report
from eea.cli.run import cmd_resume, cmd_run, cmd_target
from eea.errors import EeaError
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


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``eea`` command."""
    args = build_parser().parse_args(argv)
    quiet_mujoco_warnings()  # stdout carries data (eea target's JSON): warnings stay off it
    try:
        return COMMANDS[args.command](args)
    except EeaError as err:
        print(f"eea: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("eea: interrupted", file=sys.stderr)
        return 130


__all__ = ["main"]
