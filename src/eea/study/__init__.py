"""Layer 7, studies: many runs, baselines and measurements over runs.

Replication on worker processes (`eea.study.replicate`, one run in `eea.study.one_run`)
or Ray (`eea.study.ray_backend`); the baselines (`eea.study.baselines`); a replication
read into arrays (`eea.study.replication`) and its statistics (`eea.study.stats`);
sensitivity of distances (`eea.study.sensitivity`); the estimation re-run on recorded
trials (`eea.study.offline`); throughput (`eea.study.bench`).

May import: every layer below (`eea.runs` and down).
"""
