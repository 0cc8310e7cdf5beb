"""The direct-optimisation table (:mod:`windswarm.studies.direct`)
================================================================

Does the reward or the optimiser cap the paper's method near half of tracking only's error?
The policies of :mod:`windswarm.training.direct` (the full GCNN, the Base MLP and a linear
policy, each optimised for the paper's reward and for the 10-60 s position error, without
RL) are evaluated on the frozen protocol beside SAC's shipped seed-0 checkpoints and
tracking only, and tabulated in ``runs/default/results/direct/direct_table.{md,csv}``::

    python -m windswarm.studies.direct train     # the grid of GRID (missing checkpoints only)
    python -m windswarm.studies.direct evaluate  # windswarm evaluate + the reward of each
    python -m windswarm.studies.direct table     # the table and the per-episode results

Score: the headline's, the robot-mean position error at 10, 20, ..., 60 s averaged per
episode, then over the 3 episodes of each of the 10 test fields; ratio to tracking only
with a bootstrap interval paired over the fields (:mod:`windswarm.studies.scores`). The
reward is the paper's (``-|| beta (.) e ||_1``), the mean over robots and the 900 steps of
each episode, then over the episodes of a field; Student t interval over the fields.
The reward comes from a second run of the protocol's episodes
(:func:`protocol_rewards`), whose position errors are checked against the record's.

.. autosummary::

   Run               one cell of the grid
   GRID              the cells run
   protocol_rewards  per-episode mean reward of a controller on the protocol's episodes
   build_rows        records -> table rows
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import subprocess
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
import xarray as xr

from windswarm.config import load_config
from windswarm.evaluation import metrics, protocol
from windswarm.evaluation.run import load_protocol_winds, settings
from windswarm.integrity import atomic_write_text
from windswarm.studies.scores import field_scores, instants, interval, ratio_interval
from windswarm.swarm.controllers import CompensationController, TrackingOnly
from windswarm.swarm.env import SwarmEnv
from windswarm.swarm.rollout import rollout
from windswarm.training import checkpoint as ckpt

CONFIG = "config/default.yaml"
CHECKPOINTS = Path("checkpoints/direct")
RECORDS = Path("results/direct/eval")
OUT = Path("runs/default/results/direct")
TRAIN_IDS = (1, 2, 11, 20, 44)  # the train fields on disk when the grid ran (the table says so)


@dataclass(frozen=True)
class Run:
    """One cell: a policy, an objective and an optimiser, with its budget."""

    policy: str
    objective: str
    method: str = "apg"
    args: tuple[str, ...] = ()
    """Further ``python -m windswarm.training.direct`` arguments (budget)."""

    @property
    def name(self) -> str:
        policy = self.policy if self.policy != "linear" else f"linear_{self.method}"
        return f"{policy}__{self.objective}"

    @property
    def checkpoint(self) -> Path:
        return CHECKPOINTS / f"{self.name}.pt"

    @property
    def model(self) -> str:
        return "mlp_base" if self.policy == "linear" else self.policy

    def command(self, stage: str = "run") -> list[str]:
        """The command that trains (``train``), selects (``select``) or does both."""
        ids = [str(i) for i in TRAIN_IDS]
        return [
            sys.executable, "-m", "windswarm.training.direct", stage, "--config", CONFIG,
            "--train-ids", *ids, "--objective", self.objective, "--policy", self.policy,
            "--method", self.method, *self.args, "--out", str(self.checkpoint),
        ]  # fmt: skip


# the budget is small (the grid ran on a shared 2-core machine): 6 batches of 8 episodes
# (APG: 30 windows each), 12 CMA-ES generations of 10 candidates on 4 episodes
APG_BUDGET = ("--episodes", "6", "--num-envs", "8", "--val-every", "2")
CMAES_BUDGET = ("--episodes", "12", "--popsize", "10", "--num-envs", "4", "--val-every", "3")
GRID: tuple[Run, ...] = tuple(
    run
    for objective in ("reward", "position")
    for run in (
        Run("linear", objective, args=APG_BUDGET),
        Run("full", objective, args=APG_BUDGET),
        Run("mlp_base", objective, args=APG_BUDGET),
        Run("linear", objective, "cmaes", CMAES_BUDGET),
    )
)

LABELS = {"full": "full GCNN", "mlp_base": "Base MLP", "linear": "linear policy"}


@dataclass
class Method:
    """A row's method: name, label, controller source."""

    name: str
    label: str
    policy: str
    objective: str
    optimiser: str
    checkpoint: str = ""
    extra: dict = field(default_factory=dict)


def methods() -> list[Method]:
    """Tracking only, SAC's shipped seed-0 models and the grid, in the table's order."""
    rows = [
        Method("tracking", "tracking only", "none", "-", "-"),
        Method("sac_full", "full GCNN", "full", "reward", "SAC (shipped)",
               "checkpoints/full/seed0.pt"),
        Method("sac_mlp_base", "Base MLP", "mlp_base", "reward", "SAC (shipped)",
               "checkpoints/mlp_base/seed0.pt"),
    ]  # fmt: skip
    for run in GRID:
        optimiser = "APG (BPTT)" if run.method == "apg" else "CMA-ES"
        rows.append(
            Method(
                f"direct_{run.name}",
                LABELS[run.policy],
                run.policy,
                run.objective,
                optimiser,
                str(run.checkpoint),
            )
        )
    return rows


def _controller(method: Method) -> CompensationController:
    if not method.checkpoint:
        return TrackingOnly()
    return ckpt.load_controller(method.checkpoint)


@torch.no_grad()
def protocol_rewards(
    controller: CompensationController, config: dict
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The protocol's episodes (:func:`windswarm.evaluation.protocol.evaluate`'s batches,
    seeds and fields) run again, keeping the reward.

    Returns
    -------
    reward : array, shape (episodes,)
        Mean reward over robots and steps, dimensionless.
    position_error : array, shape (episodes, steps)
        Robot-mean position error of each record row, m (to check against the record).
    field_id : array of int, shape (episodes,)
    """
    cfg, profile_swarm = settings(config)
    prev = bool(getattr(controller, "state_prev_compensation", False))
    swarm_cfg = protocol.protocol_swarm(profile_swarm, cfg, prev)
    torch.set_num_threads(cfg.num_threads)
    winds = load_protocol_winds(config, cfg)
    seed = protocol.episode_seed(cfg.seed)
    rewards, errors, fields = [], [], []
    for start in range(0, cfg.episodes, cfg.batch_envs):
        size = min(cfg.batch_envs, cfg.episodes - start)
        env = SwarmEnv(swarm_cfg, winds, size, seed, first_env=start)
        rec = rollout(env, controller, fields=torch.arange(start, start + size) % winds.num_fields)
        rewards.append(rec["reward"].astype(np.float64).mean(("robot", "time")).values)
        errors.append(rec["position_error"].mean("robot").values)
        fields.append(rec["field_id"].values)
    return np.concatenate(rewards), np.concatenate(errors), np.concatenate(fields)


def evaluate(names: list[str] | None = None) -> None:
    """``windswarm evaluate`` and :func:`protocol_rewards` of every method lacking a record."""
    config = load_config(CONFIG)
    RECORDS.mkdir(parents=True, exist_ok=True)
    for method in methods():
        if names and method.name not in names:
            continue
        nc, side = RECORDS / f"{method.name}.nc", RECORDS / f"{method.name}.reward.json"
        if method.checkpoint and not Path(method.checkpoint).is_file():
            print(f"{method.name}: no checkpoint {method.checkpoint} yet, skipped", flush=True)
            continue
        if not nc.is_file():
            cmd = ["windswarm", "evaluate", "--config", CONFIG, "--out", str(nc)]
            if method.checkpoint:
                model = json.loads(ckpt.sidecar_path(method.checkpoint).read_text())["model"]
                cmd += ["--method", model, "--checkpoint", method.checkpoint]
            else:
                cmd += ["--method", "tracking"]
            cmd += ["--name", method.name]
            print(" ".join(cmd), flush=True)
            subprocess.run(cmd, check=True)
        if not side.is_file():
            reward, error, fields = protocol_rewards(_controller(method), config)
            with xr.open_dataset(nc, engine="netcdf4") as ds:
                recorded = ds["position_error"].isel(method=0, seed=0).mean("robot").values
                same_fields = np.array_equal(ds["field_id"].values, fields)
            gap = float(np.abs(recorded - error).max())
            if not same_fields or gap > 1e-6:  # float32 record
                raise RuntimeError(f"{method.name}: the reward run is not the record's ({gap})")
            text = json.dumps(
                {"reward": reward.tolist(), "field_id": fields.tolist(), "check_gap_m": gap}
            )
            atomic_write_text(side, text + "\n")
            print(f"{method.name}: mean reward {reward.mean():.4f} (record gap {gap:.1e} m)")


@dataclass
class Row:
    """One method on the 10 test fields. Errors in m; ratio and reward dimensionless."""

    name: str
    label: str
    policy: str
    objective: str
    optimiser: str
    error: float
    error_low: float
    error_high: float
    ratio: float
    ratio_low: float
    ratio_high: float
    reward: float
    reward_low: float
    reward_high: float
    reward_vs_sac: float = float("nan")
    """Mean reward minus SAC full's, paired over the fields (positive: above SAC's)."""
    reward_vs_sac_low: float = float("nan")
    reward_vs_sac_high: float = float("nan")
    val_objective: float = float("nan")
    selected_batch: int = -1
    checkpoint: str = ""
    checkpoint_sha256: str = ""


def build_rows(reps: int, seed: int) -> tuple[list[Row], list[dict], str, list[str]]:
    """Rows of every method with a record, the per-episode results, the instants and the
    methods without a record (not run)."""
    base, fields, attrs = field_scores(RECORDS / "tracking.nc")
    when = " ".join(f"{t:g}" for t in instants(attrs))
    rows, episodes, missing = [], [], []
    sac_per_field = None  # SAC full's per-field rewards, for the paired comparison
    for method in methods():
        nc = RECORDS / f"{method.name}.nc"
        side = RECORDS / f"{method.name}.reward.json"
        if not (nc.is_file() and side.is_file()):
            missing.append(method.name)
            continue
        x, ids, _ = field_scores(nc)
        if not np.array_equal(ids, fields):
            raise ValueError(f"{nc}: other test fields than tracking only's")
        rec = json.loads(side.read_text())
        reward = np.asarray(rec["reward"])
        per_field = metrics.cluster_means(reward[None], np.asarray(rec["field_id"]))
        r_mean, r_low, r_high = (float(v) for v in metrics.t_interval(per_field))
        if method.name == "sac_full":
            sac_per_field = per_field
        ratio = (
            (1.0, 1.0, 1.0) if method.name == "tracking" else ratio_interval(x, base, reps, seed)
        )
        row = Row(
            method.name, method.label, method.policy, method.objective, method.optimiser,
            *interval(x, reps, seed), *ratio, r_mean, r_low, r_high,
        )  # fmt: skip
        if sac_per_field is not None:
            diff = metrics.t_interval(per_field - sac_per_field)
            row.reward_vs_sac, row.reward_vs_sac_low, row.reward_vs_sac_high = map(float, diff)
        if method.checkpoint:
            side_ck = json.loads(ckpt.sidecar_path(method.checkpoint).read_text())
            row.checkpoint = method.checkpoint
            row.checkpoint_sha256 = side_ck["weights_sha256"]
            direct = side_ck.get("direct")
            if direct:
                chosen = [h for h in direct["history"] if h["batch"] == direct["selected_batch"]]
                row.val_objective = chosen[0]["val_objective"]
                row.selected_batch = direct["selected_batch"]
        rows.append(row)
        with xr.open_dataset(nc, engine="netcdf4") as ds:
            rows_t = [int(np.argmin(np.abs(ds["time"].values - t))) for t in instants(attrs)]
            err = ds["position_error"].isel(method=0, seed=0).mean("robot").values[:, rows_t]
            for e, fid in enumerate(ds["field_id"].values):
                episodes.append(
                    {
                        "name": method.name,
                        "episode": e,
                        "field_id": int(fid),
                        "position_error_10_60s_m": float(err[e].mean()),
                        "mean_reward": float(reward[e]),
                    }
                )
    return rows, episodes, when, missing


def _verdict(rows: list[Row]) -> str:
    """What the rows decide, from the measured ratios (the issue's rule)."""
    by = {r.name: r for r in rows}
    reward_rows = [
        r for r in rows if r.optimiser not in ("-", "SAC (shipped)") and r.objective == "reward"
    ]
    position_rows = [
        r for r in rows if r.optimiser not in ("-", "SAC (shipped)") and r.objective == "position"
    ]
    if not reward_rows or not position_rows:
        return "Not decided: the grid is incomplete."
    best_reward = max(reward_rows, key=lambda r: r.reward)
    best_position = min(position_rows, key=lambda r: r.ratio)
    sac = by.get("sac_full")
    lines = [
        f"The best reward found directly is {best_reward.reward:.3f} ({best_reward.label}, "
        f"{best_reward.optimiser}), with a ratio of {best_reward.ratio:.2f} "
        f"[{best_reward.ratio_low:.2f}, {best_reward.ratio_high:.2f}] to tracking only; "
        f"the lowest ratio found for the position objective is {best_position.ratio:.2f} "
        f"[{best_position.ratio_low:.2f}, {best_position.ratio_high:.2f}] ({best_position.label}, "
        f"{best_position.optimiser}), at a reward of {best_position.reward:.3f}."
    ]
    better = best_reward.reward_vs_sac_low > 0
    if sac is not None:
        lines.append(
            f"SAC's full model scores a reward of {sac.reward:.3f} and a ratio of "
            f"{sac.ratio:.2f}; the best direct reward minus SAC's, paired over the fields, is "
            f"{best_reward.reward_vs_sac:+.3f} [{best_reward.reward_vs_sac_low:+.3f}, "
            f"{best_reward.reward_vs_sac_high:+.3f}]: "
            + ("above SAC's (SAC is below the optimum of its own reward)."
               if better else "not above SAC's.")
        )  # fmt: skip
    if sac is not None and not better:
        lines.append(
            "Caveat: within this budget the direct optimisation is not above SAC on the "
            "reward beyond the paired interval, so the reward optimum is not established and "
            "the rule below reads a lower bound of it."
        )
    if best_reward.ratio < 0.4:
        lines.append(
            "Reading (the issue's rule): the reward-optimal ratio is well below 0.5, so the "
            "optimiser (SAC), not the reward, keeps the method near 0.5."
        )
    elif best_position.ratio <= 0.3:
        lines.append(
            "Reading (the issue's rule): the reward-optimal ratio stays near 0.5 while the "
            "position-optimal one is far lower, so the reward design caps the method."
        )
    else:
        lines.append(
            "Reading (the issue's rule): neither case holds cleanly (the reward-optimal ratio "
            "is not well below 0.5 and the position-optimal one is not near 0.2 within this "
            "budget)."
        )
    return " ".join(lines)


def write_table(reps: int, seed: int) -> None:
    """``direct_table.{md,csv}`` and ``episodes.csv`` under :data:`OUT`."""
    rows, episodes, when, missing = build_rows(reps, seed)
    OUT.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(asdict(rows[0])))
    writer.writeheader()
    for row in rows:
        writer.writerow(asdict(row))
    atomic_write_text(OUT / "direct_table.csv", buf.getvalue())
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(episodes[0]))
    writer.writeheader()
    writer.writerows(episodes)
    atomic_write_text(OUT / "episodes.csv", buf.getvalue())

    budgets = "; ".join(f"{r.name}: {' '.join(r.args)}" for r in GRID)
    header = [
        "# Direct optimisation: the best memoryless policy, without RL",
        "",
        "Generated by `python -m windswarm.studies.direct table` (module docstring of "
        "`windswarm.studies.direct`; the runs by `windswarm.training.direct`). Default "
        "profile (n 25, k 12, the paper's noise, prediction `paper`, static pressure). "
        f"Policies optimised on the train fields {list(TRAIN_IDS)} (the train fields on "
        "disk when the grid ran), initialised from SAC's seed-0 checkpoints (the linear "
        "policy from zero, i.e. tracking only); the snapshot kept is the one with the best "
        "objective on the 5 validation fields; then evaluated once on the 10 test fields "
        "(30 episodes). Budgets: " + budgets + ".",
        "",
        f"Score: robot-mean position error at {when} s, averaged per episode, then per test "
        "field; brackets: 95 % intervals with the field as the unit (Student t; the ratio's "
        "from a bootstrap paired over the fields). Reward: the paper's, mean over robots and "
        "steps, per field, Student t over the fields (higher is better).",
        "",
        "**What it decides.** " + _verdict(rows),
        "",
        "Not run (no record): " + (", ".join(missing) or "none") + ".",
        "",
        "| method | optimiser | objective | error 10-60 s (m) | ratio to tracking only "
        "| mean reward | val. objective (selected batch) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        val = "" if r.selected_batch < 0 else f"{r.val_objective:.4f} ({r.selected_batch})"
        header.append(
            f"| {r.label} | {r.optimiser} | {r.objective} | {r.error:.3f} [{r.error_low:.3f}, "
            f"{r.error_high:.3f}] | **{r.ratio:.3f}** [{r.ratio_low:.3f}, {r.ratio_high:.3f}] "
            f"| {r.reward:.3f} [{r.reward_low:.3f}, {r.reward_high:.3f}] | {val} |"
        )
    atomic_write_text(OUT / "direct_table.md", "\n".join(header) + "\n")
    print(f"wrote {OUT / 'direct_table.md'}, {OUT / 'direct_table.csv'}, {OUT / 'episodes.csv'}")


def main(argv: list[str] | None = None) -> int:
    """``python -m windswarm.studies.direct {train,evaluate,table}``."""
    p = argparse.ArgumentParser(
        prog="python -m windswarm.studies.direct",
        description=__doc__.split("\n\n")[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("stage", choices=("train", "evaluate", "table"))
    p.add_argument("--only", nargs="+", help="method names (default: all)")
    args = p.parse_args(argv)
    config = load_config(CONFIG)
    if args.stage == "train":
        for run in GRID:
            if args.only and run.name not in args.only:
                continue
            if run.checkpoint.is_file():
                print(f"{run.checkpoint}: there, kept", flush=True)
                continue
            subprocess.run(run.command(), check=True)
    elif args.stage == "evaluate":
        evaluate(args.only)
    else:
        ev = config.get("evaluation", {})
        write_table(int(ev.get("bootstrap_reps", 10000)), int(config.get("seed", 0)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
