"""Learned compensation models (:mod:`windswarm.agents`)
=======================================================

.. autosummary::

   gcnn         the paper's graph convolution, eq. (graph_conv), and its two-layer encoder
   mlp          per-robot MLPs (the ablation's baselines and the decoders)
   policy       tanh-squashed Gaussian actor and soft Q critics
   registry     the learned variants: full, no_relpos, mlp_base, mlp_wider, mlp_deeper, ...
   controller   a trained actor behind the swarm's compensation-controller interface
"""

from windswarm.agents.registry import MODELS, PAPER_MODELS, ModelSpec, get_spec

__all__ = ["MODELS", "PAPER_MODELS", "ModelSpec", "get_spec"]
