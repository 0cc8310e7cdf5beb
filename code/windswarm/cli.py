"""The ``windswarm`` command line (:mod:`windswarm.cli`)
=======================================================

``windswarm <command> [options]`` (also ``python -m windswarm``). Each command lives
in the stage that owns it and is imported only when called, so ``windswarm verify``
does not pay for importing torch.
"""

from __future__ import annotations

import importlib
import sys

# command -> "module:function"; each function takes argv (list[str]) and returns an exit code.
COMMANDS: dict[str, tuple[str, str]] = {
    "generate-wind": ("windswarm.wind.commands:generate_wind", "simulate one wind field"),
    "index-wind": ("windswarm.wind.commands:index_wind", "write index.csv and SHA256SUMS"),
    "verify": ("windswarm.wind.commands:verify", "check files against index and SHA256SUMS"),
    "plot-re-evolution": ("windswarm.plots.re_evolution:main", "figures/re_evolution.pdf"),
    "plot-wind-snapshots": ("windswarm.plots.wind_snapshots:main", "figures/wind_snapshots.pdf"),
    "plot-scenario": ("windswarm.plots.scenario:main", "figures/scenario.pdf (paper Fig. 1)"),
    "rollout": ("windswarm.swarm.commands:rollout", "run a controller, write an xarray record"),
    "train": ("windswarm.training.commands:train", "train a SAC agent"),
    "plot-training-curves": ("windswarm.plots.training_curves:main", "figures/training_curves.pdf"),
    "evaluate": ("windswarm.evaluation.commands:evaluate", "frozen evaluation of a method"),
    "ship-checkpoints": (
        "windswarm.evaluation.reference:main",
        "checkpoints/SHA256SUMS and reference_eval.json",
    ),
    "ablation-table": ("windswarm.evaluation.table:main", "figures/ablation_table.*"),
    "plot-position-velocity-error": (
        "windswarm.plots.position_velocity_error:main",
        "figures/position_velocity_error.pdf (Exp. 1)",
    ),
    "plot-control-signal": ("windswarm.plots.control_signal:main", "figures/control_signal.pdf"),
    "plot-sensitivity-k": ("windswarm.plots.sensitivity_k:main", "figures/sensitivity_k.pdf"),
    "plot-sensitivity-formation": (
        "windswarm.plots.sensitivity_formation:main",
        "figures/sensitivity_formation.pdf",
    ),
    "plot-ablation": ("windswarm.plots.ablation:main", "figures/ablation.pdf (Exp. 3)"),
}


def _usage() -> str:
    width = max(map(len, COMMANDS))
    rows = "\n".join(f"  {name:<{width}}  {help_}" for name, (_, help_) in COMMANDS.items())
    return f"usage: windswarm <command> [options]\n\ncommands:\n{rows}\n"


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage())
        return 0
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"windswarm: unknown command {name!r}\n\n{_usage()}", file=sys.stderr)
        return 2
    module, func = COMMANDS[name][0].split(":")
    return int(getattr(importlib.import_module(module), func)(rest) or 0)


if __name__ == "__main__":
    sys.exit(main())
