"""The drag predictor against the classical estimators (:mod:`windswarm.studies.drag_predictor`)
=============================================================================================

Issue 24's test of the paper's thesis where it could still hold: does a robot that reads
its neighbours' recent disturbance estimates compensate better than one that
extrapolates its own? Every method runs the frozen protocol (:mod:`windswarm.evaluation.protocol`)
on the **test** fields at each sensor-noise level: the one-step observer, the
extrapolating observer (:class:`~windswarm.swarm.estimators.ExtrapolatingObserver`, its
gain the validation choice of :mod:`windswarm.evaluation.baselines`), the oracle, and the
trained drag predictors (:mod:`windswarm.training.drag_predictor`), cooperative and
without neighbours, 3 training seeds each. Nothing here is tuned: the checkpoints and
the gains are frozen before this runs.

The score is the headline statistic (:func:`windswarm.studies.scores.field_scores`): the
robot-mean position error at 10, 20, ..., 60 s, averaged per test field. The field is
the unit; the training seed a second level (seeds and fields are redrawn independently
in each bootstrap replicate, the fields once for all methods: the design is paired
and crossed, as :mod:`windswarm.evaluation.bootstrap`). Reported:

- each method's mean with its 95 % interval;
- the paired differences learned - extrapolating and learned - no-neighbour, m;
- the share of the gap closed, ``(observer - learned) / (observer - oracle)``.

::

    python -m windswarm.studies.drag_predictor --config config/default.yaml \\
        --noise paper mid --records results/drag_predictor \\
        --out-dir runs/default/results/drag_predictor

writes ``summary.csv`` (one row per level and method), ``differences.csv``,
``drag_predictor.json`` (everything, with the checkpoints' sha256) and ``README.md``.

The workflow (``rules/anticipation.smk``) runs the same in steps: ``--collect-data`` writes
the supervised data once (:data:`TRAIN_SETTINGS`, the shipped checkpoints' settings), the
trainings read it, ``--records-only`` writes one noise level's records (:func:`runs`), and
the table is the command above with ``--reuse``, which evaluates nothing when every record
is there. The workflow imports this module to plan, so torch is imported only inside the
functions that run.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from windswarm.config import load_config
from windswarm.swarm.config import NOISE_PRESETS

# level -> (position m, velocity m/s, pressure Pa) standard deviations
NOISE_LEVELS = {
    "paper": NOISE_PRESETS["paper"],
    "mid": (0.01, 0.01, 0.3),
    "as_run": NOISE_PRESETS["code"],
}
LEARNED = ("drag_predictor", "drag_predictor_noneigh")
CLASSICAL = ("observer", "extrapolating", "oracle")
CONTRASTS = (
    ("drag_predictor", "extrapolating"),
    ("drag_predictor", "drag_predictor_noneigh"),
    ("drag_predictor_noneigh", "extrapolating"),
    ("extrapolating", "oracle"),
)
# the settings of the shipped checkpoints (their sidecars' ``train``) where they differ from
# the defaults of windswarm.training.drag_predictor.Args: the workflow collects and trains
# with them (tests/studies/test_anticipation_plan.py checks them against the sidecars)
TRAIN_SETTINGS = {"train_episodes": 24, "epochs": 4}


def runs(seeds: list[int]) -> list[tuple[str, int]]:
    """(method, training seed) of every record of one noise level, in evaluation order."""
    return [(name, 0) for name in CLASSICAL] + [(n, s) for n in LEARNED for s in seeds]


def record_path(records: str | Path, level: str, name: str, seed: int) -> Path:
    """The record of ``name`` (training seed ``seed``) at noise ``level`` under ``records``."""
    return Path(records) / level / f"{name}_seed{seed}.nc"


def training_flags(name: str) -> list[str]:
    """The command-line flags of ``python -m windswarm.training.drag_predictor`` that train
    ``name`` (a member of :data:`LEARNED`) with :data:`TRAIN_SETTINGS`, seed and paths aside."""
    if name not in LEARNED:
        raise ValueError(f"{name!r}: not a drag predictor ({', '.join(LEARNED)})")
    flags = ["--neighbours" if name == LEARNED[0] else "--no-neighbours"]
    for key, value in TRAIN_SETTINGS.items():
        flags += ["--" + key.replace("_", "-"), str(value)]
    return flags


def predictor_label(label: str, window: int, hidden: int, base_gain: float) -> str:
    """A learned row's table label, naming its constants (the epoch was chosen on validation)."""
    return (
        f"{label} (window {window}, hidden {hidden}, gain {base_gain:g}; "
        "epoch chosen on validation)"
    )


def paired_bootstrap(
    scores: Mapping[str, np.ndarray],
    statistic: Callable[[dict[str, float]], float],
    reps: int,
    seed: int,
    confidence: float = 0.95,
) -> tuple[float, float, float]:
    """A statistic of several methods' means, with a bootstrap paired over the fields.

    Parameters
    ----------
    scores : mapping of str to array (n_seeds, n_fields)
        Every method played the same fields (same order).
    statistic : callable
        ``{method: mean} -> float``, e.g. a difference or the share of a gap.
    reps : int
    seed : int
        Seed of the ``numpy.random.Generator`` (the only source of randomness).

    Returns
    -------
    point, low, high : float
        ``statistic`` of the means and the ends of its percentile interval. Each replicate
        draws one set of fields for every method, and each method's seeds (independent
        trainings) on their own.
    """
    arrays = {k: np.asarray(v, np.float64) for k, v in scores.items()}
    n_fields = {a.shape[1] for a in arrays.values()}
    if len(n_fields) != 1:
        raise ValueError(
            f"paired scores need the same fields: {[a.shape for a in arrays.values()]}"
        )
    (F,) = n_fields
    rng = np.random.default_rng(seed)
    fields = rng.integers(0, F, size=(reps, F))
    means = {}
    for name, a in arrays.items():
        seeds = rng.integers(0, a.shape[0], size=(reps, a.shape[0]))
        means[name] = a[seeds[:, :, None], fields[:, None, :]].mean(axis=(1, 2))  # (reps,)
    point = statistic({k: float(a.mean()) for k, a in arrays.items()})
    reps_values = np.array([statistic({k: m[r] for k, m in means.items()}) for r in range(reps)])
    alpha = 1 - confidence
    low, high = np.nanpercentile(reps_values, [100 * alpha / 2, 100 * (1 - alpha / 2)])
    return float(point), float(low), float(high)


def _controllers(checkpoints: Path, seeds: list[int]):
    """(name, seed, controller factory, checkpoint or None) of every evaluated method."""
    from windswarm.swarm.controllers import DisturbanceObserver, Oracle, resolve_controller
    from windswarm.training.drag_predictor import load_drag_predictor

    classical = {
        "observer": DisturbanceObserver,
        "extrapolating": resolve_controller("extrapolating", "--method"),
        "oracle": Oracle,
    }
    out = []
    for name, seed in runs(seeds):
        if name in classical:
            out.append((name, seed, classical[name], None))
        else:
            path = checkpoints / name / f"seed{seed}.pt"
            out.append((name, seed, lambda p=path: load_drag_predictor(p), path))
    return out


def evaluate_level(
    config: dict,
    level: str,
    records: Path,
    checkpoints: Path,
    seeds: list[int],
    reuse: bool,
    split: str = "test",
) -> dict[str, list[Path]]:
    """Run (or reuse) every method's record at one noise level; name -> record paths.

    ``split = "val"`` runs the same protocol in the validation fields (for the choice of
    the hyper-parameters, never with the test fields). A learned record's ``label`` names
    its constants (:func:`predictor_label`), as the tuned estimators' records do.
    """
    from windswarm.evaluation import protocol
    from windswarm.evaluation.run import evaluate_controller, load_protocol_winds, settings
    from windswarm.training import checkpoint as ckpt

    cfg, profile_swarm = settings(config)
    cfg = dataclasses.replace(cfg, split=split)
    pos, vel, pres = NOISE_LEVELS[level]
    swarm_cfg = dataclasses.replace(
        protocol.protocol_swarm(profile_swarm, cfg),
        noise_position=pos,
        noise_velocity=vel,
        noise_pressure=pres,
    )
    winds = None
    paths: dict[str, list[Path]] = {}
    for name, seed, make, checkpoint in _controllers(checkpoints, seeds):
        path = record_path(records, level, name, seed)
        paths.setdefault(name, []).append(path)
        if reuse and path.is_file():
            continue
        winds = winds or load_protocol_winds(config, cfg)
        attrs = {"noise_level": level}
        controller = make()
        if checkpoint is not None:
            attrs.update(checkpoint=str(checkpoint), checkpoint_sha256=ckpt.sha256_file(checkpoint))
            arch = controller.model.arch
            attrs["label"] = predictor_label(
                controller.label, arch.window, arch.hidden, arch.base_gain
            )
        ds = evaluate_controller(
            controller,
            config,
            cfg=cfg,
            swarm_cfg=swarm_cfg,
            method=name,
            train_seed=seed,
            attrs=attrs,
            variables=("position_error",),
            winds=winds,
        )
        protocol.write(ds, path)
        print(f"{level} {name} seed {seed}: wrote {path}", flush=True)
    return paths


def level_scores(paths: dict[str, list[Path]]) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """(seeds, fields) headline scores per method, m, and the field ids."""
    from windswarm.studies.scores import field_scores

    scores, ids = {}, None
    for name, files in paths.items():
        rows = []
        for f in files:
            s, fields, _ = field_scores(f)
            if ids is not None and not np.array_equal(fields, ids):
                raise ValueError(f"{f}: fields {fields.tolist()}, others {ids.tolist()}")
            ids = fields
            rows.append(s[0])
        scores[name] = np.stack(rows)
    return scores, ids


def analyse(scores: dict[str, np.ndarray], reps: int, seed: int) -> dict:
    """Means, paired differences and the share of the gap closed, at one level."""
    from windswarm.studies.scores import interval

    methods = {}
    for name, s in scores.items():
        mean, low, high = interval(s, reps, seed)
        methods[name] = dict(mean_m=mean, low_m=low, high_m=high, n_seeds=int(s.shape[0]))
        methods[name]["per_seed_m"] = [float(x) for x in s.mean(axis=1)]
    differences = []
    for a, b in CONTRASTS:
        point, low, high = paired_bootstrap(
            {a: scores[a], b: scores[b]}, lambda m, a=a, b=b: m[a] - m[b], reps, seed
        )
        differences.append(
            dict(
                contrast=f"{a} - {b}",
                diff_m=point,
                low_m=low,
                high_m=high,
                excludes_zero=bool(low > 0 or high < 0),
            )
        )
    gap = {}
    for name in (*LEARNED, "extrapolating"):
        trio = {k: scores[k] for k in ("observer", "oracle", name)}
        point, low, high = paired_bootstrap(
            trio,
            lambda m, n=name: (m["observer"] - m[n]) / (m["observer"] - m["oracle"]),
            reps,
            seed,
        )
        gap[name] = dict(share=point, low=low, high=high)
    return dict(methods=methods, differences=differences, gap_closed=gap)


def _write_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    tmp.replace(path)


def write_outputs(out_dir: Path, results: dict) -> list[Path]:
    """summary.csv, differences.csv, drag_predictor.json and README.md in ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    levels = results["levels"]
    rows = ["level,method,n_seeds,mean_m,low_m,high_m,gap_closed,gap_low,gap_high"]
    diffs = ["level,contrast,diff_m,low_m,high_m,excludes_zero"]
    md = [
        "# Cooperative drag predictor vs classical estimators (issue 24)",
        "",
        "Written by `python -m windswarm.studies.drag_predictor` (see the module docstring).",
        f"Split {results['split']}, fields {results['field_ids']}; {results['episodes']} "
        f"episodes; n {results['n']}, k {results['k']}. Score: robot-mean position error at "
        "10-60 s, "
        "averaged per field (the field is the unit); learned rows pool their training seeds. "
        "95 % intervals: Student t over fields (one seed) or the seed x field bootstrap; "
        "differences and the gap share: bootstrap paired over the fields.",
        "",
    ]
    for level, r in levels.items():
        md += [
            f"## noise {level} {tuple(NOISE_LEVELS[level])} (m, m/s, Pa)",
            "",
            "| method | seeds | error (m) | 95 % CI | gap closed |",
            "|---|---|---|---|---|",
        ]
        for name, m in r["methods"].items():
            g = r["gap_closed"].get(name)
            share = f"{g['share']:.2f} [{g['low']:.2f}, {g['high']:.2f}]" if g else ""
            rows.append(
                f"{level},{name},{m['n_seeds']},{m['mean_m']:.6g},{m['low_m']:.6g},"
                f"{m['high_m']:.6g},{g['share'] if g else ''},{g['low'] if g else ''},"
                f"{g['high'] if g else ''}"
            )
            md.append(
                f"| {name} | {m['n_seeds']} | {m['mean_m']:.5f} | "
                f"[{m['low_m']:.5f}, {m['high_m']:.5f}] | {share} |"
            )
        md += ["", "| paired difference | mean (m) | 95 % CI | excludes 0 |", "|---|---|---|---|"]
        for d in r["differences"]:
            diffs.append(
                f"{level},{d['contrast']},{d['diff_m']:.6g},{d['low_m']:.6g},"
                f"{d['high_m']:.6g},{d['excludes_zero']}"
            )
            md.append(
                f"| {d['contrast']} | {d['diff_m']:+.5f} | [{d['low_m']:+.5f}, "
                f"{d['high_m']:+.5f}] | {'yes' if d['excludes_zero'] else 'no'} |"
            )
        md.append("")
    written = []
    for name, text in (
        ("summary.csv", "\n".join(rows) + "\n"),
        ("differences.csv", "\n".join(diffs) + "\n"),
        ("drag_predictor.json", json.dumps(results, indent=2) + "\n"),
        ("README.md", "\n".join(md) + "\n"),
    ):
        _write_text(out_dir / name, text)
        written.append(out_dir / name)
    return written


def collect_data(config_path: str, data: Path) -> Path:
    """The drag predictors' supervised data (train and validation rollouts) with
    :data:`TRAIN_SETTINGS`, made at ``data`` unless it is there with the same settings
    (:func:`windswarm.training.drag_predictor.make_data`, which every training reads)."""
    from windswarm.training.drag_predictor import Args, make_data

    args = Args(config=config_path, data=str(data), **TRAIN_SETTINGS)
    make_data(args, load_config(config_path))
    return data


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", required=True, help="profile YAML (evaluation, swarm)")
    p.add_argument("--noise", nargs="+", default=["paper"], choices=list(NOISE_LEVELS))
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2], help="training seeds")
    p.add_argument("--checkpoints", type=Path, default=Path("checkpoints"))
    p.add_argument(
        "--records",
        type=Path,
        default=Path("results/drag_predictor"),
        help="folder of the evaluation records (netCDF)",
    )
    p.add_argument("--out-dir", type=Path, help="summary folder")
    p.add_argument("--reuse", action="store_true", help="keep records already written")
    p.add_argument(
        "--split",
        default="test",
        choices=["test", "val"],
        help="test (the frozen evaluation) or val (choosing hyper-parameters)",
    )
    p.add_argument(
        "--records-only",
        action="store_true",
        help="write the records of the --noise levels and stop (no summary, no --out-dir)",
    )
    p.add_argument(
        "--collect-data",
        type=Path,
        metavar="PATH",
        help="only collect the training data to PATH (the settings of TRAIN_SETTINGS)",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point: the study (module docstring), or one of its workflow steps."""
    p = _parser()
    args = p.parse_args(argv)
    if args.collect_data is not None:
        print(f"wrote {collect_data(args.config, args.collect_data)}")
        return 0
    if args.out_dir is None and not args.records_only:
        p.error("--out-dir is required (unless --records-only or --collect-data)")

    from windswarm.evaluation.run import settings
    from windswarm.swarm.controllers import resolve_controller
    from windswarm.training import checkpoint as ckpt

    config = load_config(args.config)
    cfg, _ = settings(config)
    results: dict = {"levels": {}, "checkpoints": {}}
    for level in args.noise:
        paths = evaluate_level(
            config, level, args.records, args.checkpoints, args.seeds, args.reuse, args.split
        )
        if args.records_only:
            continue
        scores, ids = level_scores(paths)
        results["levels"][level] = analyse(scores, cfg.bootstrap_reps, cfg.seed)
        results["field_ids"] = [int(i) for i in ids]
    if args.records_only:
        return 0
    for name in LEARNED:
        for seed in args.seeds:
            path = args.checkpoints / name / f"seed{seed}.pt"
            results["checkpoints"][str(path)] = ckpt.sha256_file(path)
    extrapolating = resolve_controller("extrapolating", "--method")()
    results.update(
        split=args.split,
        episodes=cfg.episodes,
        n=cfg.n,
        k=cfg.k,
        extrapolation_gain=float(getattr(extrapolating, "gain", 1.0)),
        bootstrap_reps=cfg.bootstrap_reps,
        bootstrap_seed=cfg.seed,
    )
    for path in write_outputs(args.out_dir, results):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
