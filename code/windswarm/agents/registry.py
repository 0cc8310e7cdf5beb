"""The learned models of the ablation and beyond (:mod:`windswarm.agents.registry`)
================================================================================

========================  =====================================================================
name                      what it is
========================  =====================================================================
``full``                  the paper's model: GCNN (2 x 64, with r_ij) -> decoder (64, 16)
``no_relpos``             the same GCNN without r_ij (ablation "no rel. position")
``mlp_base``              per-robot MLP (64, 64), no neighbours (ablation "Base MLP")
``mlp_wider``             per-robot MLP (128, 128) (ablation "Wider MLP")
``mlp_deeper``            per-robot MLP (64 x 4) (ablation "Deeper MLP")
``residual_dob``          beyond the paper: ``full`` adds a residual to the disturbance
                          observer's force, and sees that force (scaled to the bound)
``full_prevcomp``         beyond the paper: ``full`` on the state with the previous compensation
``mlp_base_prevcomp``     beyond the paper: ``mlp_base`` on that state
========================  =====================================================================

Actor and both critics of a model share its encoder design (not its weights).
An MLP encoder replaces only the graph layers: the decoder (64, 16) is the same in all
models, so ``mlp_wider`` has about 3.8x and ``mlp_deeper`` about 2.8x the encoder weights
of ``mlp_base`` (the paper: "approximately a factor of four" and "doubling").
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from torch import nn

from windswarm.agents.gcnn import GCNNEncoder
from windswarm.agents.mlp import MLPEncoder
from windswarm.agents.policy import Actor, SoftQNetwork

ACTION_DIM = 2
DECODER = (64, 16)


@dataclass(frozen=True)
class ModelSpec:
    """One learned variant.

    Attributes
    ----------
    name : str
    encoder : {"gcnn", "mlp"}
    hidden : tuple of int
        Widths of the encoder layers.
    use_relpos : bool
        GCNN only: concatenate r_ij (m) to the neighbour features.
    prev_compensation : bool
        Train and run on the simulator's state with the previous compensation appended.
    residual : str or None
        ``"dob"``: the action is added to the disturbance observer's force.
    in_paper : bool
        One of the paper's ablation methods.
    label : str
        Row label in tables and figures (not part of the architecture).
    """

    name: str
    encoder: str
    hidden: tuple[int, ...] = (64, 64)
    use_relpos: bool = True
    prev_compensation: bool = False
    residual: str | None = None
    in_paper: bool = True
    label: str = ""

    @property
    def extra_features(self) -> int:
        """Node features the agent appends to the simulator's (the DOB force, 2)."""
        return ACTION_DIM if self.residual else 0


MODELS: dict[str, ModelSpec] = {
    s.name: s
    for s in (
        ModelSpec("full", "gcnn", label="Ours - full model"),
        ModelSpec("no_relpos", "gcnn", use_relpos=False, label="Ours - no rel. position"),
        ModelSpec("mlp_base", "mlp", label="Base MLP"),
        ModelSpec("mlp_wider", "mlp", hidden=(128, 128), label="Wider MLP"),
        ModelSpec("mlp_deeper", "mlp", hidden=(64, 64, 64, 64), label="Deeper MLP"),
        ModelSpec(
            "residual_dob", "gcnn", residual="dob", in_paper=False, label="Ours + observer residual"
        ),
        ModelSpec(
            "full_prevcomp",
            "gcnn",
            prev_compensation=True,
            in_paper=False,
            label="Ours - with prev. compensation",
        ),
        ModelSpec(
            "mlp_base_prevcomp",
            "mlp",
            prev_compensation=True,
            in_paper=False,
            label="Base MLP - with prev. compensation",
        ),
    )
}
PAPER_MODELS = tuple(name for name, s in MODELS.items() if s.in_paper)


def get_spec(name: str) -> ModelSpec:
    """The :class:`ModelSpec` called ``name``; a clear error listing the choices otherwise."""
    if name not in MODELS:
        raise ValueError(f"unknown model {name!r}; choose one of {', '.join(MODELS)}")
    return MODELS[name]


def architecture(
    name: str, obs_dim: int, aggregation: str = "sum", graph_layers: int | None = None
) -> dict[str, Any]:
    """Everything that fixes the shapes and the function of a model's networks.

    Stored in each checkpoint and compared on load.

    Parameters
    ----------
    name : str
        Model name (see :data:`MODELS`).
    obs_dim : int
        The simulator's node feature width F (7, or 9 with the previous compensation).
    aggregation : {"sum", "mean"}
        Neighbour aggregation of the graph layers.
    graph_layers : int, optional
        Number of graph layers of a GCNN encoder, each as wide as the spec's last one
        (the paper: 2 of 64; code-as-run: 3); None: the spec's own. MLP encoders ignore it.
    """
    spec = get_spec(name)
    arch = dataclasses.asdict(spec)
    del arch["label"]  # presentation, not architecture: checkpoints stay comparable
    arch["hidden"] = list(spec.hidden)
    if graph_layers is not None and spec.encoder == "gcnn":
        if graph_layers < 1:
            raise ValueError(f"graph_layers = {graph_layers}: must be >= 1")
        arch["hidden"] = [spec.hidden[-1]] * graph_layers
    arch.update(
        obs_dim=obs_dim + spec.extra_features,
        action_dim=ACTION_DIM,
        decoder=list(DECODER),
        aggregation=aggregation if spec.encoder == "gcnn" else "none",
    )
    return arch


def _encoder(arch: dict[str, Any], in_dim: int) -> nn.Module:
    hidden = tuple(arch["hidden"])
    if arch["encoder"] == "gcnn":
        return GCNNEncoder(in_dim, hidden, arch["use_relpos"], arch["aggregation"])
    return MLPEncoder(in_dim, hidden)


def build_actor(arch: dict[str, Any]) -> Actor:
    """The actor of an :func:`architecture` dict."""
    return Actor(
        _encoder(arch, arch["obs_dim"]), arch["obs_dim"], arch["action_dim"], tuple(arch["decoder"])
    )


def build_critic(arch: dict[str, Any]) -> SoftQNetwork:
    """One critic of an :func:`architecture` dict (call twice for the twin critics)."""
    in_dim = arch["obs_dim"] + arch["action_dim"]
    return SoftQNetwork(
        _encoder(arch, in_dim), arch["obs_dim"], arch["action_dim"], tuple(arch["decoder"])
    )
