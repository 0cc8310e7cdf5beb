"""Studies beyond the paper's experiments (:mod:`windswarm.studies`)
====================================================================

The conditions study (ours to the authors' as-run conditions, one factor at a time) and
the budget study (error against training budget). They read evaluation records and write
tables; their figures are in :mod:`windswarm.plots`. See ``docs/studies.md``.
"""
