"""Classical baselines, tuned on validation (:mod:`windswarm.evaluation.baselines`)
================================================================================

The estimators of :mod:`windswarm.swarm.estimators` (issues 23 and 24) beside tracking only,
the observer and the oracle, at three sensor-noise levels (:data:`NOISE_LEVELS`: the
paper's, a mid level and the authors' as-run noise). Three commands::

    python -m windswarm.evaluation.baselines tune --config config/default.yaml \\
        --out-dir runs/default/results/baselines          # validation: sweep.csv, choices.csv
    python -m windswarm.evaluation.baselines evaluate --config config/default.yaml \\
        --choices runs/default/results/baselines/choices.csv --noise paper \\
        --out-dir results/eval/baselines/paper            # test: one record per row
    python -m windswarm.evaluation.baselines table --results results/eval/baselines/*/*.nc \\
        --choices runs/default/results/baselines/choices.csv --out-dir figures

*Tuning* runs the frozen protocol's episodes (:mod:`.protocol`) in the **validation**
fields (``evaluation.split = val``): a coarse grid of each row's constants
(:data:`GRIDS`), then one refinement around the best (the midpoints to its neighbours,
one constant at a time). A row's objective is the headline statistic, the robot-mean
position error averaged over the table instants after 0 s (10, 20, ..., 60 s) and over
the episodes, or, for ``decoded_tracking_reward``, the mean reward of the paper
(``-||beta (.) e||_1`` per robot and step, as the environment returns it). The choices
are frozen in ``choices.csv``; *evaluate* runs each row with them on the **test** fields
(protocol records, with each episode's mean reward added), and *table* writes the
headline statistic per row and noise level with the field as the CI unit (Student t over
the field means; the ratio to tracking only with a bootstrap paired over the fields).

.. autosummary::

   NOISE_LEVELS     level -> noise preset of :data:`~windswarm.swarm.config.NOISE_PRESETS`
   ROWS             the rows: registered controller, tuned constants, objective
   episode_scores   headline score and mean reward of every episode of the protocol
   tune             the validation sweeps and choices
   evaluate_rows    the test records of one noise level
   build_table      the headline statistic of every row and level
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import itertools
import json
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
import xarray as xr

from windswarm.config import load_config
from windswarm.evaluation import bootstrap, metrics, protocol
from windswarm.evaluation.results import load_results, time_index
from windswarm.evaluation.run import evaluate_controller, load_protocol_winds, settings
from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.controllers import CONTROLLERS, CompensationController
from windswarm.swarm.env import Observation, SwarmEnv
from windswarm.wind.sampler import WindBank

# level name -> NOISE_PRESETS key: (position m, velocity m/s, pressure Pa) std
NOISE_LEVELS = {"paper": "paper", "mid": "mid", "as_run": "code"}


@dataclass(frozen=True)
class Row:
    """One row of the baselines table.

    Attributes
    ----------
    name : str
        Row and file name.
    method : str
        Registered controller (:data:`~windswarm.swarm.controllers.CONTROLLERS`).
    label : str
        Row label.
    objective : str
        What the validation choice minimises: ``position`` (the headline error) or
        ``reward`` (maximises the mean reward); ``""``: nothing to tune.
    """

    name: str
    method: str
    label: str
    objective: str = ""


ROWS = (
    Row("tracking", "tracking", "Only trajectory tracking"),
    Row("oracle", "oracle", "Oracle (true drag)"),
    Row("observer", "observer", "Disturbance observer"),
    Row("residual", "residual", "Residual feedback -g eps", "position"),
    Row("decoded_tracking_reward", "decoded_tracking", "Decoded tracking, reward-tuned", "reward"),
    Row(
        "decoded_tracking_position",
        "decoded_tracking",
        "Decoded tracking, position-tuned",
        "position",
    ),
    Row("extrapolating", "extrapolating", "Extrapolating observer", "position"),
    Row("lowpass_observer", "lowpass_observer", "Low-pass observer", "position"),
    Row("fused_observer", "fused_observer", "Neighbour-fused observer", "position"),
)
ROW_NAMES = tuple(r.name for r in ROWS)

# coarse grids of the constructor arguments (constant: values); the refinement adds the
# midpoints around the best, one constant at a time
GRIDS: dict[str, dict[str, list[float]]] = {
    "residual": {"gain": [0.0, 0.25, 0.5, 0.7, 0.8, 0.9, 0.95, 0.98]},
    "decoded_tracking": {
        "gain": [0.5, 0.9],
        "tracking_gain": [0.0, 1.0, 3.0, 5.0],
        "velocity_gain": [0.0, 2.0],
    },
    "extrapolating": {"gain": [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5]},
    "lowpass_observer": {"cutoff_hz": [0.5, 1.0, 2.0, 4.0, 7.0]},
    "fused_observer": {"weight": [0.0, 0.1, 0.3, 1.0], "length": [0.4, 0.8, 1.6]},
}
UNITS = {  # of each constant, for the table
    "gain": "",
    "tracking_gain": "",
    "velocity_gain": " s-1",
    "cutoff_hz": " Hz",
    "weight": "",
    "length": " m",
}


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def make(method: str, params: dict[str, float]) -> CompensationController:
    """The registered controller ``method`` with constructor arguments ``params``."""
    return CONTROLLERS[method](**params)


@torch.no_grad()
def episode_scores(
    controller: CompensationController,
    swarm_cfg: SwarmConfig,
    winds: WindBank,
    cfg: protocol.EvalConfig,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The headline score and the mean reward of each episode of the protocol.

    The episodes are those of :func:`windswarm.evaluation.protocol.evaluate` (same
    environments, seeds and fields), without its records.

    Returns
    -------
    score : array, shape (episodes,)
        Robot-mean position error averaged over ``cfg.table_times`` after 0 s, m.
    reward : array, shape (episodes,)
        Mean reward per robot and step, dimensionless.
    field_id : array of int, shape (episodes,)
    """
    if cfg.episodes % winds.num_fields:
        raise ValueError(
            f"evaluation.episodes = {cfg.episodes}: must be a multiple of the "
            f"{winds.num_fields} fields of split {cfg.split!r}"
        )
    steps = swarm_cfg.episode_steps
    time = np.arange(steps) * swarm_cfg.dt
    rows = [time_index(time, t) for t in cfg.table_times if t > 0]
    seed = protocol.episode_seed(cfg.seed)
    score, reward, field_id = [], [], []
    for start in range(0, cfg.episodes, cfg.batch_envs):
        size = min(cfg.batch_envs, cfg.episodes - start)
        env = SwarmEnv(swarm_cfg, winds, size, seed, first_env=start)
        fields = torch.arange(start, start + size) % winds.num_fields
        obs = env.reset(fields)
        controller.reset(env)
        at, total = {}, torch.zeros(size, dtype=torch.float64)
        for step in range(steps):
            obs, r, _, info = env.step(controller(obs))
            total += r.double().mean(-1)
            if step + 1 in rows:  # the error after the step is record row step + 1
                at[step + 1] = info["position_error"].double().mean(-1)
        score.append(torch.stack([at[i] for i in rows]).mean(0).cpu().numpy())
        reward.append((total / steps).cpu().numpy())
        field_id.append(np.asarray(winds.ids)[fields.numpy()])
    return np.concatenate(score), np.concatenate(reward), np.concatenate(field_id)


class RewardMeter(CompensationController):
    """``controller``, recording the rewards its environments return (the protocol keeps none).

    It reads each reward as :meth:`SwarmEnv.step` returns it, by wrapping the step of the
    environment it is reset with; it changes nothing else (name, label and forces are the
    wrapped controller's).
    """

    def __init__(self, controller: CompensationController) -> None:
        self.inner = controller
        self.name, self.label, self.learned = controller.name, controller.label, controller.learned
        self.state_prev_compensation = controller.state_prev_compensation
        self.batches: list[list[torch.Tensor]] = []

    def reset(self, env: SwarmEnv) -> None:
        self.inner.reset(env)
        rewards: list[torch.Tensor] = []
        self.batches.append(rewards)
        step = env.step

        def metered(compensation: torch.Tensor):
            out = step(compensation)
            rewards.append(out[1].double().mean(-1))  # (E,) mean over the robots
            return out

        env.step = metered

    def __call__(self, obs: Observation) -> torch.Tensor:
        return self.inner(obs)

    def episode_rewards(self) -> np.ndarray:
        """Mean reward per robot and step of every episode, in episode order, shape (episodes,)."""
        return np.concatenate([torch.stack(b).mean(0).cpu().numpy() for b in self.batches])


def _noise_swarm(profile_swarm: SwarmConfig, cfg: protocol.EvalConfig, level: str) -> SwarmConfig:
    return protocol.protocol_swarm(profile_swarm.with_noise(NOISE_LEVELS[level]), cfg)


def _refinements(grid: dict[str, list[float]], best: dict[str, float]) -> list[dict[str, float]]:
    """The midpoints between the best value and its grid neighbours, one constant at a time."""
    out = []
    for key, values in grid.items():
        i = values.index(best[key])
        for j in (i - 1, i + 1):
            if 0 <= j < len(values):
                mid = round((values[i] + values[j]) / 2, 6)
                out.append({**best, key: mid})
    return out


def _write_csv(path: Path, header: list[str], rows: list[list[Any]]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "w", newline="") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(header)
        writer.writerows(rows)
    os.replace(tmp, path)


SWEEP_HEADER = ["noise", "method", "params", "stage", "position_error_m", "ratio", "mean_reward"]
CHOICE_HEADER = ["noise", "row", "method", "objective", "params", "position_error_m"]
CHOICE_HEADER += ["mean_reward"]


class _Sweep:
    """The validation runs of one noise level, each setting run once."""

    def __init__(self, level, swarm_cfg, winds, cfg, lines: list[list[Any]]) -> None:
        self.level, self.swarm_cfg, self.winds, self.cfg = level, swarm_cfg, winds, cfg
        self.lines, self.seen = lines, {}

    def run(self, method: str, params: dict[str, float], stage: str) -> tuple[float, float]:
        """(validation headline error m, mean reward) of ``method`` with ``params``."""
        if method == "fused_observer" and params.get("weight") == 0:
            params = {**params, "length": GRIDS[method]["length"][0]}  # l plays no part
        key = (method, json.dumps(params, sort_keys=True))
        if key not in self.seen:
            controller = make(method, params)
            score, reward, _ = episode_scores(controller, self.swarm_cfg, self.winds, self.cfg)
            self.seen[key] = error, mean_reward = float(score.mean()), float(reward.mean())
            base = self.seen.get(("tracking", "{}"), (error,))[0]
            self.lines.append([self.level, method, key[1], stage, error, error / base])
            self.lines[-1].append(mean_reward)
            _log(f"{self.level} {method} {key[1]}: {error:.5f} m, reward {mean_reward:.4f}")
        return self.seen[key]

    def loss(self, row: Row, params: dict[str, float], stage: str) -> float:
        """What the row's choice minimises: the error, or minus the reward."""
        error, reward = self.run(row.method, params, stage)
        return error if row.objective == "position" else -reward


def tune(
    config: dict[str, Any],
    out_dir: Path,
    levels: Sequence[str] = tuple(NOISE_LEVELS),
    data_dir: Path | None = None,
    episodes: int | None = None,
) -> list[list[Any]]:
    """Sweep every tuned row's constants on the validation fields; write the choices.

    ``episodes`` (default ``evaluation.episodes``) sets the validation episodes, a multiple
    of the validation fields: the protocol's episodes ``0 .. episodes - 1`` in them.

    Writes ``sweep.csv`` (every evaluated setting: validation headline error in m, its
    ratio to tracking only and the mean reward) and ``choices.csv`` (per noise level and
    row: the chosen constants, as JSON) into ``out_dir``, after each noise level.
    """
    cfg, profile_swarm = settings(config)
    cfg = dataclasses.replace(cfg, split="val", episodes=episodes or cfg.episodes)
    winds = load_protocol_winds(config, cfg, data_dir)
    lines, choices = [], []
    for level in levels:
        sweep = _Sweep(level, _noise_swarm(profile_swarm, cfg, level), winds, cfg, lines)
        for row in ROWS:
            best: dict[str, float] = {}
            if row.objective:
                grid = GRIDS[row.method]
                coarse = [
                    dict(zip(grid, v, strict=True)) for v in itertools.product(*grid.values())
                ]
                best = min(coarse, key=lambda p, r=row: sweep.loss(r, p, "coarse"))
                finer = [best, *_refinements(grid, best)]
                best = min(finer, key=lambda p, r=row: sweep.loss(r, p, "refine"))
            error, reward = sweep.run(row.method, best, "fixed")
            params = json.dumps(best)
            choices.append([level, row.name, row.method, row.objective, params, error, reward])
        _write_csv(out_dir / "sweep.csv", SWEEP_HEADER, _rounded(lines))
        _write_csv(out_dir / "choices.csv", CHOICE_HEADER, _rounded(choices))
    return choices


def _rounded(rows: list[list[Any]]) -> list[list[Any]]:
    return [[f"{v:.6g}" if isinstance(v, float) else v for v in row] for row in rows]


def read_choices(path: Path) -> dict[tuple[str, str], dict[str, Any]]:
    """``choices.csv`` -> {(noise level, row): its line, with ``params`` decoded}.

    Raises
    ------
    ValueError
        Naming the file and the line or key at fault.
    """
    out = {}
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        missing = set(CHOICE_HEADER) - set(reader.fieldnames or [])
        if missing:
            raise ValueError(f"{path}: missing column(s) {sorted(missing)}")
        for i, line in enumerate(reader, start=2):
            if line["noise"] not in NOISE_LEVELS or line["row"] not in ROW_NAMES:
                raise ValueError(f"{path}, line {i}: unknown noise {line['noise']!r} or row")
            try:
                line["params"] = json.loads(line["params"])
            except json.JSONDecodeError as exc:
                raise ValueError(f"{path}, line {i}: params is not JSON ({exc})") from exc
            out[(line["noise"], line["row"])] = line
    return out


def constants_text(params: dict[str, float]) -> str:
    """E.g. ``"gain 0.9, cutoff_hz 2 Hz"``; ``"-"`` for none."""
    return ", ".join(f"{k} {v:g}{UNITS.get(k, '')}" for k, v in params.items()) or "-"


def evaluate_rows(
    config: dict[str, Any],
    choices: dict[tuple[str, str], dict[str, Any]],
    level: str,
    out_dir: Path,
    rows: Sequence[str] = ROW_NAMES,
    data_dir: Path | None = None,
) -> list[Path]:
    """The protocol's test records of ``rows`` at noise ``level``, with the chosen constants.

    Each record (``{out_dir}/{row}.nc``) is :func:`~windswarm.evaluation.protocol.evaluate`'s,
    named by the row, with ``episode_reward`` (the mean reward of each episode) and the
    row's constants, objective and noise level in the attributes.
    """
    cfg, profile_swarm = settings(config)
    swarm_cfg = _noise_swarm(profile_swarm, cfg, level)
    winds = load_protocol_winds(config, cfg, data_dir)
    written = []
    for name in rows:
        row = ROWS[ROW_NAMES.index(name)]
        if (level, name) not in choices:
            raise ValueError(f"no choice for row {name!r} at noise {level!r} in the choices file")
        params = choices[(level, name)]["params"]
        attrs = {
            "noise_level": level,
            "objective": row.objective,
            "constants": json.dumps(params),
            "validation": "constants chosen on the validation fields (choices.csv)",
        }
        meter = RewardMeter(make(row.method, params))
        ds = evaluate_controller(
            meter, config, cfg=cfg, swarm_cfg=swarm_cfg, winds=winds, attrs=attrs,
            data_dir=data_dir,
        )  # fmt: skip
        reward = meter.episode_rewards()
        ds["episode_reward"] = xr.DataArray(reward, dims="episode").assign_attrs(
            units="1", long_name="mean reward per robot and step, -||beta (.) e||"
        )
        ds.attrs.update(name=name, label=f"{row.label} ({constants_text(params)})")
        written.append(protocol.write(ds, out_dir / f"{name}.nc"))
        _log(f"{level} {name}: reward {reward.mean():.4f} -> {written[-1]}")
    return written


# ---- the table


def _headline(ds: xr.Dataset) -> np.ndarray:
    """(1, F) field means of the episodes' headline scores, m."""
    stats_times = json.loads(ds.attrs["eval_config"])["table_times"]
    time = ds["time"].values
    rows = [time_index(time, t) for t in stats_times if t > 0]
    x = ds["position_error"].transpose("seed", "episode", "time").values[:, :, rows].mean(axis=2)
    return metrics.cluster_means(x, ds["field_id"].values)


TABLE_HEADER = ["noise", "noise_std", "row", "method", "label", "objective", "constants"]
TABLE_HEADER += ["error_m", "error_low", "error_high", "ratio", "ratio_low", "ratio_high"]
TABLE_HEADER += ["mean_reward", "n_fields", "episodes"]


def build_table(
    paths: Sequence[Path], choices: dict[tuple[str, str], dict[str, Any]]
) -> list[dict[str, Any]]:
    """The headline statistic of every row and noise level of the test records.

    Error: mean over the test fields of the field-mean headline score, with a Student t
    interval over the fields; ratio to tracking only at the same noise level, with a
    percentile bootstrap paired over the fields (seeded by ``evaluation.seed``).
    """
    by_level: dict[str, list[Path]] = {}
    for path in paths:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            by_level.setdefault(ds.attrs["noise_level"], []).append(Path(path))
    out = []
    for level in (lv for lv in NOISE_LEVELS if lv in by_level):
        results = load_results(by_level[level], ["position_error"])
        if "tracking" not in results:
            raise ValueError(f"noise {level!r}: tracking only is missing from the results")
        stats = next(iter(results.values())).attrs["stats"]
        base = _headline(results["tracking"])
        for name in (n for n in ROW_NAMES if n in results):
            ds = results[name]
            x = _headline(ds)
            mean, low, high = metrics.t_interval(x, stats["confidence"])
            rng = np.random.default_rng(stats["seed"])
            ratio, ci = bootstrap.ratio_ci(
                x, base, metrics.aggregate_mean, stats["bootstrap_reps"], rng, stats["confidence"]
            )
            with xr.open_dataset(ds.attrs["paths"][0], engine="netcdf4") as raw:
                reward = float(raw["episode_reward"].mean())
            row = ROWS[ROW_NAMES.index(name)]
            params = json.loads(ds.attrs["constants"])
            chosen = choices.get((level, name), {}).get("params", params)
            if chosen != params:
                raise ValueError(
                    f"{ds.attrs['paths'][0]}: evaluated with {params}, but the choices file "
                    f"holds {chosen}; re-run the evaluation"
                )
            swarm = json.loads(ds.attrs["swarm_config"])
            noise = [swarm[k] for k in ("noise_position", "noise_velocity", "noise_pressure")]
            out.append(
                dict(
                    noise=level,
                    noise_std=" / ".join(f"{v:g}" for v in noise),
                    row=name,
                    method=row.method,
                    label=row.label,
                    objective=row.objective,
                    constants=constants_text(params),
                    error_m=float(mean),
                    error_low=float(low),
                    error_high=float(high),
                    ratio=float(ratio),
                    ratio_low=float(ci[0]),
                    ratio_high=float(ci[1]),
                    mean_reward=reward,
                    n_fields=x.shape[1],
                    episodes=ds.sizes["episode"],
                )
            )
    return out


def write_table(table: list[dict[str, Any]], out_dir: Path) -> tuple[Path, Path]:
    """``baselines_table.csv`` (every number, both CI ends) and ``baselines_table.md``."""
    csv_path, md_path = out_dir / "baselines_table.csv", out_dir / "baselines_table.md"
    _write_csv(csv_path, TABLE_HEADER, _rounded([[r[k] for k in TABLE_HEADER] for r in table]))
    levels = [lv for lv in NOISE_LEVELS if any(r["noise"] == lv for r in table)]
    first = table[0]
    lines = [
        "# Classical baselines at three noise levels (test fields)",
        "",
        "Generated by `python -m windswarm.evaluation.baselines table` from the test records; "
        "the constants were chosen on the 5 validation fields "
        "(`runs/default/results/baselines/choices.csv`, sweeps in `sweep.csv`). Error: the "
        "headline statistic, the robot-mean position error averaged over 10, 20, ..., 60 s, "
        f"mean over {first['n_fields']} test fields ({first['episodes']} episodes; the episodes "
        "of a field averaged first) with its 95 % Student t interval over the fields. Ratio: "
        "to tracking only at the same noise, 95 % bootstrap CI paired over the fields. "
        "Reward: the paper's, -||beta (.) e||_1, mean per robot and step. The oracle reads the "
        "true drag (the floor).",
        "",
    ]
    for level in levels:
        rows = [r for r in table if r["noise"] == level]
        lines += [
            f"## Noise `{level}` ({rows[0]['noise_std']} m, m/s, Pa)",
            "",
            "| method | constants (validation choice) | tuned for | error (m) | ratio to "
            "tracking | mean reward |",
            "|---|---|---|---|---|---|",
        ]
        for r in rows:
            lines.append(
                f"| {r['label']} | {r['constants']} | {r['objective'] or '-'} | "
                f"{r['error_m']:.4f} [{r['error_low']:.4f}, {r['error_high']:.4f}] | "
                f"{r['ratio']:.3f} [{r['ratio_low']:.3f}, {r['ratio_high']:.3f}] | "
                f"{r['mean_reward']:.3f} |"
            )
        lines.append("")
    tmp = md_path.with_name(f".{md_path.name}.{os.getpid()}.tmp")
    tmp.write_text("\n".join(lines))
    os.replace(tmp, md_path)
    return csv_path, md_path


def write_episodes(paths: Sequence[Path], path: Path) -> Path:
    """Compact per-episode test results: headline score (m) and mean reward per episode."""
    lines = []
    for p in sorted(paths):
        with xr.open_dataset(p, engine="netcdf4") as ds:
            one = load_results([p], ["position_error"])
            ds_mean = next(iter(one.values()))
            time = ds_mean["time"].values
            instants = [t for t in json.loads(ds.attrs["eval_config"])["table_times"] if t > 0]
            rows = [time_index(time, t) for t in instants]
            x = ds_mean["position_error"].isel(seed=0).values[:, rows].mean(axis=1)
            for e in range(ds.sizes["episode"]):
                lines.append(
                    [ds.attrs["noise_level"], ds.attrs["name"], int(ds["field_id"][e]), e]
                    + [float(x[e]), float(ds["episode_reward"][e])]
                )
    header = ["noise", "row", "field_id", "episode", "position_error_10_60_m", "mean_reward"]
    _write_csv(path, header, _rounded(lines))
    return path


# ---- command line


def main(argv: list[str] | None = None) -> int:
    """Entry point: ``tune``, ``evaluate`` or ``table`` (module docstring)."""
    p = argparse.ArgumentParser(
        prog="python -m windswarm.evaluation.baselines",
        description="Classical baselines: tune on validation, evaluate on test, tabulate.",
    )
    sub = p.add_subparsers(dest="command", required=True)
    t = sub.add_parser("tune", help="validation sweeps -> sweep.csv, choices.csv")
    t.add_argument("--config", required=True, help="profile YAML")
    t.add_argument("--out-dir", required=True, type=Path)
    t.add_argument("--noise", nargs="+", choices=tuple(NOISE_LEVELS), default=list(NOISE_LEVELS))
    t.add_argument("--data-dir", type=Path, help="wind dataset (default: the profile's)")
    t.add_argument(
        "--episodes", type=int, help="validation episodes (default: evaluation.episodes)"
    )
    e = sub.add_parser("evaluate", help="test records of one noise level")
    e.add_argument("--config", required=True, help="profile YAML")
    e.add_argument("--choices", required=True, type=Path, help="choices.csv of `tune`")
    e.add_argument("--noise", required=True, choices=tuple(NOISE_LEVELS))
    e.add_argument("--rows", nargs="+", choices=ROW_NAMES, default=list(ROW_NAMES))
    e.add_argument("--out-dir", required=True, type=Path)
    e.add_argument("--data-dir", type=Path, help="wind dataset (default: the profile's)")
    b = sub.add_parser("table", help="baselines_table.md/.csv from the test records")
    b.add_argument("--results", nargs="+", required=True, type=Path)
    b.add_argument("--choices", required=True, type=Path, help="choices.csv of `tune`")
    b.add_argument("--out-dir", required=True, type=Path)
    b.add_argument("--episodes", type=Path, help="also write the per-episode results here")
    args = p.parse_args(argv)
    try:
        if args.command == "tune":
            tune(load_config(args.config), args.out_dir, args.noise, args.data_dir, args.episodes)
        elif args.command == "evaluate":
            choices = read_choices(args.choices)
            evaluate_rows(
                load_config(args.config), choices, args.noise, args.out_dir, args.rows,
                args.data_dir,
            )  # fmt: skip
        else:
            table = build_table(args.results, read_choices(args.choices))
            for path in write_table(table, args.out_dir):
                print(f"wrote {path}")
            if args.episodes:
                print(f"wrote {write_episodes(args.results, args.episodes)}")
    except (ValueError, OSError, KeyError) as exc:
        _log(f"windswarm baselines {args.command}: {exc}")
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
