"""The ``eea`` command line: every command, its arguments and their help (no I/O)."""

from __future__ import annotations

import argparse

from eea.config import OPTIMIZERS
from eea.config import PRESETS as CONFIG_PRESETS
from eea.rollout import ENGINES
from eea.version import __version__


def build_parser() -> argparse.ArgumentParser:
    """The parser of the ``eea`` command."""
    parser = argparse.ArgumentParser(
        prog="eea",
        description="The estimation-exploration algorithm (Bongard & Lipson 2004): "
        "co-evolve a robot's controller and its simulator.",
    )
    parser.add_argument("--version", action="version", version=f"eea {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("run", help="run the estimation-exploration cycle into a directory")
    p.add_argument("--out", required=True, metavar="DIR", help="new run directory")
    p.add_argument(
        "--config", metavar="FILE", help="TOML configuration, over the preset (default: eea's)"
    )
    p.add_argument(
        "--preset",
        choices=sorted(CONFIG_PRESETS),
        help="paper: the paper's algorithm exactly as published (docs/spec.md)",
    )
    p.add_argument(
        "--target",
        metavar="paper|FILE",
        help="hidden target: the paper's Table 1 (default) or a target TOML file",
    )
    p.add_argument("--seed", type=int, help="overrides [run] seed")
    p.add_argument("--passes", type=int, help="overrides [run] passes")
    p.add_argument("--threads", type=int, help="overrides [run] threads (0: every core)")
    p.add_argument("--engine", choices=ENGINES, help="overrides [run] engine")
    p.add_argument(
        "--target-cmd",
        metavar="COMMAND",
        help="run the target as this program, one process per trial (JSON on stdin/stdout)",
    )
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")

    p = sub.add_parser("resume", help="continue a stopped run where its checkpoint stands")
    p.add_argument("dir", metavar="DIR", help="the run directory")
    p.add_argument("--threads", type=int, help="threads for the rest of the run")
    p.add_argument("--engine", choices=ENGINES[1:], help="continue on another engine")
    p.add_argument("--target-cmd", metavar="COMMAND", help="a new command line for the target")
    p.add_argument(
        "--passes",
        type=int,
        metavar="N",
        help="the run's passes from now on: more extends a finished run (its passes so far "
        "stay as they are)",
    )
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")

    p = sub.add_parser(
        "target", help="be a target program: one JSON trial request on stdin, recording out"
    )
    p.add_argument("--target", default="paper", metavar="paper|FILE", help="hidden target")
    p.add_argument("--config", metavar="FILE", help="configuration whose [robot] to use")

    p = sub.add_parser("replicate", help="many independent runs, their baselines and a report")
    p.add_argument("--out", required=True, metavar="DIR", help="replication directory")
    p.add_argument(
        "--preset",
        default="quick",
        choices=("quick", "paper", "robust"),
        help="quick: minutes here; paper: 50 runs at the paper's settings; robust: the "
        "paper's settings with ensemble exploration",
    )
    p.add_argument(
        "--no-baselines",
        action="store_true",
        help="run the EEA only (compare with a replication on the same seeds that has them)",
    )
    p.add_argument(
        "--no-report",
        action="store_true",
        help="runs and baselines only; eea report DIR writes the report later",
    )
    p.add_argument(
        "--ray",
        nargs="?",
        const="local",
        metavar="ADDRESS",
        help="run each run as a Ray task: alone, a local Ray instance; 'auto' or an address "
        "joins a cluster (pip install 'eea[ray]')",
    )
    p.add_argument("--runs", type=int, help="runs (default: the preset's)")
    p.add_argument("--seed", type=int, default=0, help="seed the runs' seeds derive from")
    p.add_argument("--workers", type=int, help="worker processes (default: every core)")
    p.add_argument("--config", metavar="FILE", help="TOML over the preset's configuration")
    p.add_argument("--target", default="paper", metavar="paper|FILE", help="hidden target")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")

    p = sub.add_parser("report", help="figures 4-6, claims and baselines of a run or replication")
    p.add_argument("dir", metavar="DIR", help="a replication or run directory")
    p.add_argument(
        "--no-sensitivity",
        action="store_true",
        help="leave out the sensitivity of each C_i (measured once, then cached per run)",
    )
    p.add_argument(
        "--no-video",
        action="store_true",
        help="do not render the first run's first and last pass as MP4 (eea video)",
    )

    p = sub.add_parser(
        "estimate", help="re-run a pass's estimation offline on a run's recorded trials"
    )
    p.add_argument("dir", metavar="DIR", help="a run directory")
    p.add_argument("--pass", dest="pass_index", type=int, help="the pass (default: the last)")
    p.add_argument("--optimizer", choices=OPTIMIZERS, help="overrides [estimation] optimizer")
    p.add_argument("--config", metavar="FILE", help="TOML laid over the run's configuration")
    p.add_argument("--seed", type=int, help="seed of the search (default: the run's)")
    p.add_argument(
        "--chain",
        action="store_true",
        help="re-estimate passes 1..N in turn, each from the last (as a run with these "
        "settings would on the same trials)",
    )
    p.add_argument("--threads", type=int, default=0, help="physics threads (0: every core)")
    p.add_argument("--json", action="store_true", help="print one JSON object")

    p = sub.add_parser(
        "export", help="a pass's estimated simulator (MJCF) or controller (--controller, JSON)"
    )
    p.add_argument("dir", metavar="DIR", help="a run directory")
    p.add_argument(
        "--pass",
        dest="pass_index",
        type=int,
        help="the pass (default: the last; with --controller, the champion's)",
    )
    p.add_argument("--out", required=True, metavar="FILE", help="where to write it")
    p.add_argument(
        "--controller",
        action="store_true",
        help="the controller as JSON a robot program can load (default pass: the champion, "
        "the one that walked farthest on the target)",
    )

    p = sub.add_parser("video", help="an MP4 of a pass's controller (and the target beside it)")
    p.add_argument("dir", metavar="DIR", help="a run directory")
    p.add_argument("--pass", dest="pass_index", type=int, help="the pass (default: the last)")
    p.add_argument("--out", metavar="FILE.mp4", help="default: DIR/video_pass_NNN.mp4")
    p.add_argument(
        "--side-by-side", action="store_true", help="the simulated target beside the simulator"
    )

    p = sub.add_parser(
        "compare", help="two replications on the same seeds side by side (e.g. paper, robust)"
    )
    p.add_argument("a", metavar="DIR_A", help="the first replication (e.g. --preset paper)")
    p.add_argument("b", metavar="DIR_B", help="the second replication (e.g. --preset robust)")
    p.add_argument("--out", required=True, metavar="DIR", help="where comparison.md goes")

    p = sub.add_parser(
        "sensitivity",
        help="how much each pass's controller's distance moves under tiny simulator changes",
    )
    p.add_argument("dir", metavar="DIR", nargs="?", help="a run directory")
    p.add_argument("--pass", dest="pass_index", type=int, help="one pass (default: every pass)")
    p.add_argument(
        "--random",
        type=int,
        metavar="N",
        help="instead of a run: N random controllers in the default simulator of --config",
    )
    p.add_argument("--config", metavar="FILE", help="with --random: whose [robot] to use")
    p.add_argument("--samples", type=int, default=8, help="perturbed simulators each (>= 2)")
    p.add_argument("--seed", type=int, default=0, help="seed of the perturbations")
    p.add_argument("--threads", type=int, default=0, help="physics threads (0: every core)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")

    p = sub.add_parser("config", help="print the complete default configuration as TOML")
    p.add_argument("--config", metavar="FILE", help="print this file's resolved configuration")
    p.add_argument(
        "--preset",
        choices=sorted(CONFIG_PRESETS),
        help="paper: the paper's algorithm exactly as published (a --config file over it)",
    )

    p = sub.add_parser("model", help="print the robot's MJCF (open it in MuJoCo's viewer)")
    p.add_argument("--config", metavar="FILE", help="configuration whose [robot] to use")

    p = sub.add_parser("bench", help="rollout throughput against mujoco.rollout's ceiling")
    p.add_argument(
        "--threads",
        default="",
        metavar="N[,N...]",
        help="thread counts to measure (default: 1 and every core; 0: every core)",
    )
    p.add_argument(
        "--no-pass", action="store_true", help="skip timing a pass at the paper's settings"
    )
    p.add_argument("--repeats", type=int, default=3, help="timings per measurement")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    return parser
