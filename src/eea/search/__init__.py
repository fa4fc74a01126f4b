"""Layer 3, the searches: optimisers over genomes in [-1, 1], with no robot in sight.

The paper's GA as pure operators and an ask/tell object (`eea.search.ga`); the multistart
search (`eea.search.multistart`) and its alternating moves of lag sweeps and CMA-ES
(`eea.search.alternating`); what they share: the result record, the loop over
generations, the per-pass generators (`eea.search.base`). A search sees a fitness
function of arrays, never a simulator.

May import: `eea.errors`, `eea.robot` (the estimation's genome coding), NumPy and the
`cmaes` package.
"""
