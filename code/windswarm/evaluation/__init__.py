"""Frozen evaluation, its statistics and the ablation table (:mod:`windswarm.evaluation`)
=======================================================================================

Split by job, as rliable: estimators are pure, the bootstrap is separate, and the
plotting lives in :mod:`windswarm.plots`.

.. autosummary::

   protocol    EvalConfig and the frozen protocol: same episodes for every method -> netCDF
   metrics     pure estimators on (n_seeds, n_episodes, ...) scores: mean, IQM, t interval
   bootstrap   seed x episode bootstrap, paired ratios, rliable-style interval estimates
   results     read evaluation files, check they share a protocol, summarize a variable;
               compact per-episode results (write, read, join with a new method)
   run         evaluate any controller with a profile's frozen protocol (library entry point)
   table       the ablation table (.tex, .md, .csv) and the comparison with the paper
   commands    ``windswarm evaluate`` and ``windswarm export-results``

Import the modules themselves (``from windswarm.evaluation import metrics``); this
package imports nothing, so the estimators load without torch.
"""
