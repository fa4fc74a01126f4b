"""Layer 6, runs: a cycle in its directory, and the targets it is run against.

The run directory's files written atomically (`eea.runs.store`), the target-trial ledger
(`eea.runs.ledger`), checkpoints (`eea.runs.checkpoint`), starting and resuming a run
(`eea.runs.runner`); simulated targets and target files (`eea.runs.targets`, Table 1 in
``builtin_targets/``) and a target that is a program (`eea.runs.target_program`).

May import: every layer below (`eea.cycle` and down).
"""
