"""The direct-optimisation table (:mod:`windswarm.studies.direct`)
================================================================

Does the reward or the optimiser cap the paper's method near half of tracking only's error?
The policies of :mod:`windswarm.training.direct` (the full GCNN, the Base MLP and a linear
policy, each optimised for the paper's reward and for the 10-60 s position error, without
RL) are evaluated on the frozen protocol beside SAC's seed-0 checkpoints and tracking only,
in several CELLS of the issue's grid (noise, prediction, pressure, winds), and tabulated in
``runs/default/results/direct/direct_table.{md,csv}``, one section per cell::

    python -m windswarm.studies.direct train     # every cell's runs (missing checkpoints only)
    python -m windswarm.studies.direct evaluate  # windswarm evaluate + the reward of each
    python -m windswarm.studies.direct table     # the table and the per-episode results
    python -m windswarm.studies.direct train --cells noise0 --only full__reward  # a subset

The cells (:data:`CELLS`), each ``config/default.yaml`` with a few keys changed:

- ``default``: no change; the 8 runs of :data:`GRID` (linear, full and Base-MLP APG, linear
  CMA-ES, for each objective), beside SAC's shipped models;
- ``noise0``: sensor noise off. Does the noise make the reward penalise the decoded route?
  Decoding the tracking force from ``e_r`` multiplies the position noise by
  ``m / (c_N dt^2)``, so with the paper's noise that route costs reward;
- ``substep``: the authors' prediction (``substep`` from the true state), which removes the
  decoded-tracking channel: ``e`` then holds the disturbance and the present step's noise;
- ``authors``: the authors' wind strength (release authors-1, ``winds.authors`` of
  ``config/studies/conditions.yaml``), about 2.5x our drag, so the force noise is no longer
  the size of the drag; beside the conditions study's ``authors_ours`` SAC models.

The other cells run the linear policy and the full GCNN by APG, for both objectives, with the
default cell's APG budget, train fields and initial weights (SAC's default-profile seed-0
models). The pressure cell (``swarm.pressure_model: dynamic``) is not run, for its cost: a
cell is about an hour of optimisation on the shared 2-core machine (the default cell's runs
took 430-1380 s each) plus five evaluations, and the dynamic pressure adds a sensed channel
rather than changing how the reward treats the decoded route, which is the question here.

A non-default cell's profile is written to ``results/direct/profiles/<cell>.yaml`` and passed
as ``--config`` to the optimiser and to ``windswarm evaluate``; its checkpoints go to
``checkpoints/direct/<cell>/`` and its records to ``results/direct/eval/<cell>/`` (the
default cell keeps ``checkpoints/direct/`` and ``results/direct/eval/``). Each cell's ratios
are to its own tracking-only record. A SAC row runs only where it is legitimate
(:func:`sac_check`): the checkpoint trained in the cell's winds, with the cell's simulator
(``windswarm evaluate`` refuses another), and a train section that differs at most in the
fields it trained on.

Score: the headline's, the robot-mean position error at 10, 20, ..., 60 s averaged per
episode, then over the 3 episodes of each of the 10 test fields; ratio to tracking only
with a bootstrap interval paired over the fields (:mod:`windswarm.studies.scores`). The
reward is the paper's (``-|| beta (.) e ||_1``), the mean over robots and the 900 steps of
each episode, then over the episodes of a field; Student t interval over the fields.
The reward comes from a second run of the protocol's episodes
(:func:`protocol_rewards`), whose position errors are checked against the record's.

.. autosummary::

   Cell              one cell of the grid: its profile changes and SAC rows
   CELLS             the cells run
   Run               one optimisation of a cell
   GRID              the default cell's runs
   write_profile     a cell's profile, validated, as YAML
   sac_check         whether a SAC checkpoint may be scored in a cell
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
from dataclasses import fields as dataclass_fields
from pathlib import Path

import numpy as np
import torch
import xarray as xr
import yaml

from windswarm.config import CONFIG_DIR, load_config, section, validate_config
from windswarm.evaluation import metrics, protocol
from windswarm.evaluation.run import load_protocol_winds, settings
from windswarm.integrity import atomic_write_text
from windswarm.studies.profiles import load_study, override
from windswarm.studies.scores import field_scores, instants, interval, ratio_interval
from windswarm.swarm.controllers import CompensationController, TrackingOnly
from windswarm.swarm.env import SwarmEnv
from windswarm.swarm.rollout import rollout
from windswarm.training import checkpoint as ckpt
from windswarm.training.sac import SACConfig

CONFIG = "config/default.yaml"
CHECKPOINTS = Path("checkpoints/direct")
RECORDS = Path("results/direct/eval")
PROFILES = Path("results/direct/profiles")
OUT = Path("runs/default/results/direct")
TRAIN_IDS = (1, 2, 11, 20, 44)  # the train fields on disk when the grid ran (the table says so)
DEFAULT = "default"  # the cell whose paths predate the cells (its checkpoints are shipped)


def profile_path(cell: str, folder: Path = PROFILES) -> str:
    """The ``--config`` of a cell's commands: ``config/default.yaml`` for the default cell,
    else its written profile ``<folder>/<cell>.yaml``."""
    return CONFIG if cell == DEFAULT else str(folder / f"{cell}.yaml")


@dataclass(frozen=True)
class Run:
    """One optimisation: a policy, an objective and an optimiser, with its budget, in a cell
    (its snapshots: ``windswarm.training.direct.snapshots_path``, one file per cell and run)."""

    policy: str
    objective: str
    method: str = "apg"
    args: tuple[str, ...] = ()
    """Further ``python -m windswarm.training.direct`` arguments (budget)."""
    cell: str = DEFAULT

    @property
    def name(self) -> str:
        policy = self.policy if self.policy != "linear" else f"linear_{self.method}"
        return f"{policy}__{self.objective}"

    @property
    def checkpoint(self) -> Path:
        folder = CHECKPOINTS if self.cell == DEFAULT else CHECKPOINTS / self.cell
        return folder / f"{self.name}.pt"

    @property
    def model(self) -> str:
        return "mlp_base" if self.policy == "linear" else self.policy

    def command(self, stage: str = "run") -> list[str]:
        """The command that trains (``train``), selects (``select``) or does both."""
        ids = [str(i) for i in TRAIN_IDS]
        return [
            sys.executable, "-m", "windswarm.training.direct", stage,
            "--config", profile_path(self.cell),
            "--train-ids", *ids, "--objective", self.objective, "--policy", self.policy,
            "--method", self.method, *self.args, "--out", str(self.checkpoint),
        ]  # fmt: skip


# the budget is small (the grid ran on a shared 2-core machine): 6 batches of 8 episodes
# (APG: 30 windows each); CMA-ES: 60 generations of 12 candidates on 4 episodes (12
# generations of 10 never left the start for the reward: its validation objective rose)
APG_BUDGET = ("--episodes", "6", "--num-envs", "8", "--val-every", "2")
CMAES_BUDGET = ("--episodes", "60", "--popsize", "12", "--num-envs", "4", "--val-every", "6")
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


@dataclass(frozen=True)
class Cell:
    """One cell of the issue's grid: ``config/default.yaml`` with ``changes`` set."""

    name: str
    label: str
    changes: dict = field(default_factory=dict)
    """Dotted profile keys and their values (as a study file's ``set``)."""
    sac: dict = field(default_factory=dict)
    """SAC rows: model -> checkpoint, scored beside the cell's runs."""

    @property
    def runs(self) -> tuple[Run, ...]:
        """The default cell's :data:`GRID`; elsewhere linear and full APG, both objectives."""
        if self.name == DEFAULT:
            return GRID
        return tuple(
            Run(policy, objective, args=APG_BUDGET, cell=self.name)
            for objective in ("reward", "position")
            for policy in ("linear", "full")
        )

    @property
    def config(self) -> str:
        """The profile the cell's commands run under."""
        return profile_path(self.name)

    @property
    def records(self) -> Path:
        return RECORDS if self.name == DEFAULT else RECORDS / self.name


# the authors' winds are the conditions study's (one definition: its winds.authors entry)
_AUTHORS = load_study(CONFIG_DIR / "studies" / "conditions.yaml")["winds"]["authors"]
_NOISE = ("swarm.noise_position", "swarm.noise_velocity", "swarm.noise_pressure")
CELLS: tuple[Cell, ...] = (
    Cell(
        DEFAULT,
        "the default profile",
        sac={"full": "checkpoints/full/seed0.pt", "mlp_base": "checkpoints/mlp_base/seed0.pt"},
    ),
    Cell("noise0", "sensor noise off", dict.fromkeys(_NOISE, 0.0)),
    Cell(
        "substep",
        "the authors' prediction (substep, from the true state)",
        {"swarm.prediction": "substep", "swarm.prediction_state": "true_state"},
    ),
    Cell(
        "authors",
        _AUTHORS["label"],
        dict(_AUTHORS["set"]),
        sac={
            "full": "checkpoints/conditions/authors_ours/full/seed0.pt",
            "mlp_base": "checkpoints/conditions/authors_ours/mlp_base/seed0.pt",
        },
    ),
)
CELL = {cell.name: cell for cell in CELLS}


def cell_profile(cell: Cell) -> dict:
    """``config/default.yaml`` with the cell's changes, validated by the profile schema."""
    base = load_config(CONFIG)
    if cell.name == DEFAULT:
        return base
    profile = override(base, cell.changes, f"{__name__}: cell {cell.name}")
    name = f"{base['profile']}/direct/{cell.name}"
    return validate_config(dict(profile, profile=name), source=name)


def write_profile(cell: Cell, folder: Path = PROFILES) -> Path:
    """Write a non-default cell's profile to ``<folder>/<cell>.yaml`` (atomically)."""
    out = Path(profile_path(cell.name, folder))
    out.parent.mkdir(parents=True, exist_ok=True)
    changes = ", ".join(f"{k}: {v!r}" for k, v in cell.changes.items())
    header = f"# written by python -m {__name__} from {CONFIG}: cell {cell.name} ({changes})\n"
    atomic_write_text(out, header + yaml.safe_dump(cell_profile(cell), sort_keys=False))
    return out


# train keys a SAC row may differ in: the fields it trained on (the conditions study used
# all 50 train fields, val_fields 0); the test fields do not depend on them
SAC_TRAIN_DIFFERENCES = frozenset({"val_fields"})


def sac_check(checkpoint: str | Path, config: dict) -> tuple[list[str], str]:
    """Whether a SAC checkpoint may be scored under the cell profile ``config``.

    The simulator settings are ``windswarm evaluate``'s to check (it refuses others); the
    winds it does not check, so this does.

    Returns
    -------
    accepted : list of str
        Train-section differences within :data:`SAC_TRAIN_DIFFERENCES` (then the evaluation
        passes ``--allow-train-mismatch``).
    refusal : str
        Why the row is not legitimate here, or ``""``.
    """
    side = json.loads(ckpt.sidecar_path(checkpoint).read_text())
    trained = side.get("profile", {})
    here, there = trained.get("wind_dir"), config["wind_dir"]
    if here != there:
        return [], f"trained in the winds of {here!r}, the cell's are {there!r}"
    wind = json.loads(json.dumps(config["wind"]))
    # keys an older sidecar lacks are left out; source and url say only where files came from
    keys = (set(trained.get("wind", {})) & set(wind)) - {"source", "url"}
    other = sorted(k for k in keys if trained["wind"][k] != wind[k])
    if other:
        return [], f"trained in other winds ({', '.join(f'wind.{k}' for k in other)})"
    profile_train = asdict(section(config, "train", SACConfig))
    stale = ckpt.train_mismatch(side.get("train", {}), profile_train, frozenset({"seed"}))
    keys = {line.split(":")[0].removeprefix("train.") for line in stale}
    if keys - SAC_TRAIN_DIFFERENCES:
        return [], "trained with another train section: " + "; ".join(stale)
    return stale, ""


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


def methods(cell: Cell = CELLS[0]) -> list[Method]:
    """Tracking only, the cell's SAC models and its runs, in the table's order."""
    rows = [Method("tracking", "tracking only", "none", "-", "-")]
    for model, path in cell.sac.items():
        rows.append(Method(f"sac_{model}", LABELS[model], model, "reward", "SAC (shipped)", path))
    for run in cell.runs:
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


def evaluate(names: list[str] | None = None, cell: Cell = CELLS[0]) -> None:
    """``windswarm evaluate`` and :func:`protocol_rewards` of every method of ``cell``
    lacking a record."""
    if cell.name != DEFAULT:
        write_profile(cell)
    config = load_config(cell.config)  # what windswarm evaluate reads
    cell.records.mkdir(parents=True, exist_ok=True)
    for method in methods(cell):
        if names and method.name not in names:
            continue
        nc = cell.records / f"{method.name}.nc"
        side = cell.records / f"{method.name}.reward.json"
        where = f"[{cell.name}] {method.name}"
        if method.checkpoint and not Path(method.checkpoint).is_file():
            print(f"{where}: no checkpoint {method.checkpoint} yet, skipped", flush=True)
            continue
        if not nc.is_file():
            cmd = ["windswarm", "evaluate", "--config", cell.config, "--out", str(nc)]
            if method.checkpoint:
                if method.optimiser == "SAC (shipped)":
                    accepted, refusal = sac_check(method.checkpoint, config)
                    if refusal:
                        print(f"{where}: not scored in this cell: {refusal}", flush=True)
                        continue
                    if accepted:
                        print(f"{where}: accepted: {'; '.join(accepted)}", flush=True)
                        cmd += ["--allow-train-mismatch"]
                model = json.loads(ckpt.sidecar_path(method.checkpoint).read_text())["model"]
                cmd += ["--method", model, "--checkpoint", method.checkpoint]
            else:
                cmd += ["--method", "tracking"]
            cmd += ["--name", method.name]
            print(" ".join(cmd), flush=True)
            subprocess.run(cmd, check=True)
        if not side.is_file():
            reward, error, fields_ = protocol_rewards(_controller(method), config)
            with xr.open_dataset(nc, engine="netcdf4") as ds:
                recorded = ds["position_error"].isel(method=0, seed=0).mean("robot").values
                same_fields = np.array_equal(ds["field_id"].values, fields_)
            gap = float(np.abs(recorded - error).max())
            if not same_fields or gap > 1e-6:  # float32 record
                raise RuntimeError(f"{where}: the reward run is not the record's ({gap})")
            text = json.dumps(
                {"reward": reward.tolist(), "field_id": fields_.tolist(), "check_gap_m": gap}
            )
            atomic_write_text(side, text + "\n")
            print(f"{where}: mean reward {reward.mean():.4f} (record gap {gap:.1e} m)")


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


def build_rows(
    reps: int, seed: int, cell: Cell = CELLS[0]
) -> tuple[list[Row], list[dict], str, list[str]]:
    """Rows of every method of ``cell`` with a record, the per-episode results, the instants
    and the methods without a record (not run); ratios to the cell's own tracking only."""
    base, fields, attrs = field_scores(cell.records / "tracking.nc")
    when = " ".join(f"{t:g}" for t in instants(attrs))
    rows, episodes, missing = [], [], []
    sac_per_field = None  # SAC full's per-field rewards, for the paired comparison
    for method in methods(cell):
        nc = cell.records / f"{method.name}.nc"
        side = cell.records / f"{method.name}.reward.json"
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


MARGIN = 0.1
"""Ratio points by which "well below" and "far lower" of the issue's rule are meant."""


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
    # the rule, read against the cell's own SAC model where there is one (else the
    # 0.5 of the default cell's): "well below" and "far lower" mean by more than MARGIN
    ref, ref_text = (sac.ratio, f"SAC's {sac.ratio:.2f}") if sac else (0.5, "0.5")
    if best_reward.ratio < ref - MARGIN:
        then = (
            "so the optimiser (SAC), not the reward, caps the method."
            if sac
            else "so the reward does not cap the method here (no SAC model was trained in "
            "this cell, so whether SAC reaches that optimum is not measured)."
        )
        lines.append(
            f"Reading (the issue's rule): the reward-optimal ratio ({best_reward.ratio:.2f}) is "
            f"well below {ref_text}, " + then
        )
    elif best_position.ratio <= best_reward.ratio - MARGIN:
        lines.append(
            f"Reading (the issue's rule): the reward-optimal ratio ({best_reward.ratio:.2f}) "
            f"stays near {ref_text} while the position-optimal one "
            f"({best_position.ratio:.2f}) is far lower, so the reward design caps the method."
        )
    else:
        lines.append(
            "Reading (the issue's rule): neither case holds: neither objective reaches "
            f"below {min(best_reward.ratio, best_position.ratio):.2f} within this budget, so "
            "what a memoryless policy can read from this state, not the reward, caps it."
        )
    return " ".join(lines)


def _changes(cell: Cell) -> str:
    return ", ".join(f"`{k}: {v}`" for k, v in cell.changes.items()) or "no change"


def _section(cell: Cell, reps: int, seed: int) -> tuple[list[str], list[Row], list[dict]]:
    """The markdown of one cell, its rows and its per-episode results."""
    lines = [f"## {cell.label} (`{cell.name}`: {_changes(cell)})", ""]
    tracking = cell.records / "tracking.nc"
    if not tracking.is_file():
        return lines + [f"Not run: no tracking-only record ({tracking}).", ""], [], []
    rows, episodes, when, missing = build_rows(reps, seed, cell)
    config, notes = cell_profile(cell), []
    for r in rows:
        if r.optimiser == "SAC (shipped)":
            accepted, _ = sac_check(r.checkpoint, config)
            notes += [f"{r.checkpoint}, {a}" for a in accepted]
    budgets = "; ".join(f"{r.name}: {' '.join(r.args)}" for r in cell.runs)
    lines += [
        f"Score at {when} s. Runs: {budgets}. SAC: "
        + (", ".join(f"`{p}`" for p in cell.sac.values()) or "none (no SAC model trained here)")
        + (f" (trained otherwise in: {'; '.join(notes)})" if notes else "")
        + ".",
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
        lines.append(
            f"| {r.label} | {r.optimiser} | {r.objective} | {r.error:.3f} [{r.error_low:.3f}, "
            f"{r.error_high:.3f}] | **{r.ratio:.3f}** [{r.ratio_low:.3f}, {r.ratio_high:.3f}] "
            f"| {r.reward:.3f} [{r.reward_low:.3f}, {r.reward_high:.3f}] | {val} |"
        )
    return lines + [""], rows, episodes


def write_table(reps: int, seed: int, cells: tuple[Cell, ...] = CELLS) -> None:
    """``direct_table.{md,csv}`` and ``episodes.csv`` under :data:`OUT`, one section (and
    a ``cell`` column) per cell."""
    header = [
        "# Direct optimisation: the best memoryless policy, without RL",
        "",
        "Generated by `python -m windswarm.studies.direct table` (module docstring of "
        "`windswarm.studies.direct`; the runs by `windswarm.training.direct`). The profile "
        "is `config/default.yaml` (n 25, k 12, the paper's noise, prediction `paper`, static "
        "pressure, release 2) with each cell's changes; the cells of the issue's grid run: "
        + ", ".join(f"`{c.name}`" for c in cells)
        + ". The pressure cell (`swarm.pressure_model: dynamic`) is not run, for its cost "
        "(about an hour of optimisation per cell on the shared 2-core machine, plus five "
        "evaluations; it adds a sensed channel rather than changing how the reward treats "
        f"the decoded route). Policies optimised on the train fields {list(TRAIN_IDS)} (the "
        "train fields on disk when the grid ran), initialised from SAC's default-profile "
        "seed-0 checkpoints (the linear policy from zero, i.e. tracking only); the snapshot "
        "kept is the one with the best objective on the 5 validation fields; then evaluated "
        "once on the 10 test fields (30 episodes). Each cell's ratios are to its own "
        "tracking only.",
        "",
        "Score: robot-mean position error at the instants named in each section, averaged "
        "per episode, then per test field; brackets: 95 % intervals with the field as the "
        "unit (Student t; the ratio's from a bootstrap paired over the fields). Reward: the "
        "paper's, mean over robots and steps, per field, Student t over the fields (higher "
        "is better).",
        "",
    ]
    table, episodes = [], []
    for cell in cells:
        lines, rows, eps = _section(cell, reps, seed)
        header += lines
        table += [{"cell": cell.name, **asdict(row)} for row in rows]
        episodes += [{"cell": cell.name, **ep} for ep in eps]
    OUT.mkdir(parents=True, exist_ok=True)
    columns = ["cell", *(f.name for f in dataclass_fields(Row))]
    ep_columns = ["cell", "name", "episode", "field_id", "position_error_10_60s_m", "mean_reward"]
    for name, cols, data in (
        ("direct_table.csv", columns, table),
        ("episodes.csv", ep_columns, episodes),
    ):
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=cols)
        writer.writeheader()
        writer.writerows(data)
        atomic_write_text(OUT / name, buf.getvalue())
    atomic_write_text(OUT / "direct_table.md", "\n".join(header).rstrip() + "\n")
    print(f"wrote {OUT / 'direct_table.md'}, {OUT / 'direct_table.csv'}, {OUT / 'episodes.csv'}")


def train(names: list[str] | None = None, cell: Cell = CELLS[0]) -> None:
    """Run the optimiser for every run of ``cell`` lacking a checkpoint."""
    if cell.name != DEFAULT:
        print(f"[{cell.name}] profile {write_profile(cell)}", flush=True)
    for run in cell.runs:
        if names and run.name not in names:
            continue
        if run.checkpoint.is_file():
            print(f"[{cell.name}] {run.checkpoint}: there, kept", flush=True)
            continue
        print(f"[{cell.name}] {run.name}: {' '.join(run.command())}", flush=True)
        subprocess.run(run.command(), check=True)


def main(argv: list[str] | None = None) -> int:
    """``python -m windswarm.studies.direct {train,evaluate,table}``."""
    p = argparse.ArgumentParser(
        prog="python -m windswarm.studies.direct",
        description=__doc__.split("\n\n")[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("stage", choices=("train", "evaluate", "table"))
    p.add_argument("--cells", nargs="+", choices=list(CELL), help="cells (default: all)")
    p.add_argument("--only", nargs="+", help="run or method names (default: all)")
    args = p.parse_args(argv)
    cells = tuple(CELL[c] for c in args.cells) if args.cells else CELLS
    if args.stage == "table":
        config = load_config(CONFIG)
        ev = config.get("evaluation", {})
        write_table(int(ev.get("bootstrap_reps", 10000)), int(config.get("seed", 0)), cells)
        return 0
    for cell in cells:
        (train if args.stage == "train" else evaluate)(args.only, cell)
    return 0


if __name__ == "__main__":
    sys.exit(main())
