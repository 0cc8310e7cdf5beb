"""Your own controller in the frozen protocol, its row beside the shipped methods' rows.

Run from the repository root: ``python code/examples/custom_controller.py [profile
[shipped results]]`` (default config/default.yaml and runs/default/results). The same
controller from the command line: ``windswarm evaluate --config config/default.yaml
--method code/examples/custom_controller.py:HalfObserver --out half_observer.nc``.
"""

import sys

import torch

from windswarm.evaluation import results
from windswarm.evaluation.run import evaluate_controller
from windswarm.swarm import CompensationController


class HalfObserver(CompensationController):
    """Cancels half of the drag a one-step disturbance observer estimates."""

    name, label, learned = "half_observer", "Half observer (example)", False

    def reset(self, env):
        super().reset(env)  # self.bound: the per-axis force bound, N
        self.m_dt, self.applied = env.cfg.mass / env.cfg.dt, None

    def __call__(self, obs):
        e_v = obs.features[..., 2:4]  # velocity part of the state, m/s
        applied = torch.zeros_like(e_v) if self.applied is None else self.applied
        drag = -self.m_dt * e_v - applied  # what the last velocity change does not explain, N
        self.applied = (-0.5 * drag).clamp(-self.bound, self.bound)
        return self.applied


if __name__ == "__main__":
    defaults = ["config/default.yaml", "runs/default/results"]
    profile, shipped = (sys.argv[1:] + defaults[len(sys.argv) - 1 :])[:2]
    mine = results.from_dataset(evaluate_controller(HalfObserver(), profile))
    print(results.format_rows(results.combine(results.load_compact(shipped), mine)))
