"""Layer 5, the cycle: the estimation-exploration algorithm itself, with no I/O.

The resolved problem a run works on (`eea.cycle.problem`); exploration
(`eea.cycle.exploration`), its ensembles (`eea.cycle.ensemble`) and when it trusts the
estimate alone (`eea.cycle.trust`); what a target trial is (`eea.cycle.trial`); estimation
(`eea.cycle.estimation`), its fitness (`eea.cycle.metrics`) and each parameter's spread
(`eea.cycle.uncertainty`); the cycle of passes and its state (`eea.cycle.algorithm`).

May import: `eea.errors`, `eea.robot`, `eea.rollout`, `eea.search`, `eea.config`.
"""
