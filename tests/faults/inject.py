"""Run ``windswarm`` with a fault injected into training (a test helper, run as a script).

``python inject.py nan-actor-at UPDATE -- train --config ...`` runs ``windswarm train``
in this process, with every actor weight set to NaN right after the actor's ``UPDATE``-th
optimiser step (1-based): what a diverged last update leaves behind. Nothing in the
package is replaced; the fault is put into the real weights by wrapping ``Adam.step``.
"""

from __future__ import annotations

import sys

import torch

from windswarm.cli import main
from windswarm.training import sac


def nan_actor_at(update: int) -> None:
    """Fill the actor's parameters with NaN after its ``update``-th Adam step."""
    actors = []
    build_actor, adam_step = sac.build_actor, torch.optim.Adam.step

    def recording_build_actor(arch):
        actors.append(build_actor(arch))
        return actors[-1]

    count = [0]

    def step(self, *args, **kwargs):
        out = adam_step(self, *args, **kwargs)
        actor_params = list(actors[0].parameters()) if actors else []
        if actor_params and self.param_groups[0]["params"][0] is actor_params[0]:
            count[0] += 1
            if count[0] == update:
                with torch.no_grad():
                    for p in actor_params:
                        p.fill_(float("nan"))
                print(f"inject: actor weights set to NaN after update {update}", file=sys.stderr)
        return out

    sac.build_actor = recording_build_actor
    torch.optim.Adam.step = step


if __name__ == "__main__":
    fault, value, sep, *argv = sys.argv[1:]
    assert fault == "nan-actor-at" and sep == "--", sys.argv
    nan_actor_at(int(value))
    sys.exit(main(argv))
