"""Training the learned models (:mod:`windswarm.training`)
=========================================================

.. autosummary::

   sac          SACConfig and the soft actor-critic loop (CleanRL style)
   buffer       replay of whole team graphs
   checkpoint   atomic checkpoints + JSON sidecars, resume, architecture checks
   progress     progress lines with rate and ETA, training-curve CSV, NaN/inf checks
   commands     ``windswarm train``
"""
