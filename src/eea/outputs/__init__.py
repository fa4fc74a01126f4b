"""Layer 8, outputs: what a person reads or loads from runs and studies.

The report (`eea.outputs.report`) with its claims (`eea.outputs.claims`), figures
(`eea.outputs.plots`) and tables (`eea.outputs.markdown`); two replications compared
(`eea.outputs.compare`); videos (`eea.outputs.video`); the estimated simulator as MJCF
(`eea.outputs.export`).

May import: every layer below (`eea.study` and down).
"""
