"""The ``windswarm evaluate`` and ``export-results`` commands (:mod:`windswarm.evaluation.commands`)
=================================================================================================

``windswarm evaluate`` runs the frozen protocol (:mod:`windswarm.evaluation.protocol`) on
one method and writes its record (netCDF):

- a built-in classical controller, without a checkpoint: ``--method observer``;
- a model of :mod:`windswarm.agents.registry` and its checkpoint: ``--method full
  --checkpoint checkpoints/full/seed0.pt``;
- a controller of your own, by import path: ``--method mypackage.module:MyController`` or
  ``--method path/to/file.py:MyController`` (a
  :class:`~windswarm.swarm.controllers.CompensationController` subclass; its class
  declares ``name``, ``label`` and ``learned``);
- a checkpoint of a network of your own, through a factory: ``--factory
  mypackage.module:build --checkpoint my.pt``, where ``build(checkpoint: Path)`` returns
  a ``CompensationController``.

``--n`` and ``--k`` vary the team for the sensitivity experiments, ``--name`` sets the
name the tables and figures group the file under (default: the method's name). Several
``--n`` values run one evaluation each in one process, which loads the winds once, and
take as many ``--out`` files and ``--name`` values: ``--n 9 16 --name a b --out a.nc
b.nc`` writes the files that ``--n 9 --name a --out a.nc`` and ``--n 16 --name b --out
b.nc`` write, bit for bit. Each ``--out`` is checked (not a folder) and locked before
anything runs: a second evaluation to the same file stops, naming the first's pid.

``windswarm export-results`` writes the compact per-episode results of evaluation files
(:func:`windswarm.evaluation.results.write_compact`), e.g. the shipped methods' into
``runs/default/results/``. A study's export keys its lines by the study's dimensions:
``--key-attr train_k=train_k test_k=k`` reads them from the files' attributes, and
``--record full:4:PATH ... --record-keys model multiple`` takes them from the records the
study's table reads (its ``--record`` arguments), each key one method (``full/4``);
``--variables`` adds the control effort, ``--robots interior`` scores the interior robots.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import sys
from pathlib import Path

from windswarm.cli import command_help
from windswarm.config import ConfigError, load_config

# simulator settings an evaluation may set differently from the checkpoint's training
VARIED = ("n", "k", "episode_steps", "controller", "state_prev_compensation")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(**command_help("evaluate"))
    p.add_argument("--config", required=True, help="profile YAML (evaluation and swarm sections)")
    p.add_argument(
        "--method",
        help="built-in controller (tracking, observer, integral, oracle), model name (with "
        "--checkpoint), or package.module:Class / file.py:Class of your own controller",
    )
    p.add_argument(
        "--factory",
        help="package.module:build, a function build(checkpoint) -> CompensationController "
        "that loads a network not in agents/registry.py (with --checkpoint)",
    )
    p.add_argument("--checkpoint", type=Path, help="the trained model (learned methods only)")
    p.add_argument(
        "--out", required=True, type=Path, nargs="+", help="netCDF file to write (one per --n)"
    )
    p.add_argument(
        "--name", nargs="+", help="name of the result in tables and figures (default: method)"
    )
    p.add_argument(
        "--train-seed",
        type=int,
        help="training seed of your own learned controller (default: its train_seed "
        "attribute, else 0)",
    )
    p.add_argument(
        "--n",
        type=int,
        nargs="+",
        help="robots per team (default: evaluation.n); several: one evaluation each, in one "
        "process that loads the winds once, with as many --out files and --name values",
    )
    p.add_argument("--k", type=int, help="neighbours per robot (default: evaluation.k)")
    p.add_argument("--data-dir", type=Path, help="wind dataset (default: the profile's wind_dir)")
    p.add_argument(
        "--variables",
        nargs="+",
        help="recorded variables to keep (default all; position_error for the sensitivity runs)",
    )
    p.add_argument(
        "--allow-swarm-mismatch",
        action="store_true",
        help="evaluate even if the profile's swarm section differs from the checkpoint's",
    )
    p.add_argument(
        "--allow-train-mismatch",
        action="store_true",
        help="evaluate even if the profile's train section differs from the checkpoint's "
        "(keys that change the weights; windswarm.training.checkpoint.train_mismatch)",
    )
    return p


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _swarm_mismatch(trained: dict, evaluated: dict) -> list[str]:
    from windswarm.training import checkpoint as ckpt

    keys = sorted((set(trained) | set(evaluated)) - set(VARIED))
    # JSON round trip so that tuples and lists compare equal; a key the sidecar predates
    # had the value it records
    a = {**ckpt.SWARM_RECORDED_BEFORE, **json.loads(json.dumps(trained))}
    b = json.loads(json.dumps(evaluated))
    return [
        f"swarm.{k}: trained {a.get(k)!r}, evaluated {b.get(k)!r}"
        for k in keys
        if a.get(k) != b.get(k)
    ]


def _checkpoint_method(args, method, profile_swarm, cfg):
    """A model of the registry from its windswarm checkpoint, checked against the profile."""
    from windswarm.agents.registry import get_spec
    from windswarm.evaluation import protocol
    from windswarm.training import checkpoint as ckpt

    if args.checkpoint is None:
        raise ValueError(f"model {method!r} needs --checkpoint")
    controller = ckpt.load_controller(args.checkpoint)
    if controller.name != method:
        raise ValueError(f"{args.checkpoint} holds model {controller.name!r}, not {method!r}")
    sidecar = json.loads(ckpt.sidecar_path(args.checkpoint).read_text())
    spec = get_spec(method)
    swarm_cfg = protocol.protocol_swarm(profile_swarm, cfg, spec.prev_compensation)
    trained = sidecar.get("swarm", {})
    mismatch = _swarm_mismatch(trained, dataclasses.asdict(swarm_cfg))
    if mismatch and not args.allow_swarm_mismatch:
        raise ValueError(
            f"{args.checkpoint} was trained with other simulator settings than the "
            "profile's (--allow-swarm-mismatch to evaluate anyway):\n  " + "\n  ".join(mismatch)
        )
    # a stale checkpoint: trained under another train section than the profile's (the
    # seed is the checkpoint's own; keys that do not change the weights are left out)
    from windswarm.config import section
    from windswarm.training.sac import SACConfig

    profile_train = dataclasses.asdict(section(load_config(args.config), "train", SACConfig))
    stale = ckpt.train_mismatch(sidecar.get("train", {}), profile_train, frozenset({"seed"}))
    if stale and not args.allow_train_mismatch:
        raise ValueError(_stale_message(args, sidecar, stale))
    if stale:
        _log("windswarm evaluate: evaluating a stale checkpoint:\n  " + "\n  ".join(stale))
    train_seed = int(sidecar.get("train", {}).get("seed", 0))
    attrs = dict(
        checkpoint=str(args.checkpoint),
        checkpoint_sha256=ckpt.sha256_file(args.checkpoint),
        checkpoint_complete=int(bool(sidecar.get("complete", True))),
        global_step=int(sidecar.get("global_step", -1)),
        train_n=int(trained.get("n", -1)),
        train_k=int(trained.get("k", -1)),
        swarm_mismatch="; ".join(mismatch),
    )
    return controller, swarm_cfg, train_seed, attrs


def _stale_message(args, sidecar: dict, stale: list[str]) -> str:
    """Why a checkpoint's training differs from the profile's, and what to do: nothing lost.

    The sidecar records the profile it was trained with: another profile's checkpoint
    (a smoke one under the default profile) is named as such, not as stale, and no
    advice deletes or replaces the file (it may be committed work).
    """
    trained = str(sidecar.get("profile", {}).get("profile", "") or "?")
    profile = str(load_config(args.config).get("profile", "") or "?")
    keys = "\n  " + "\n  ".join(stale)
    anyway = "or pass --allow-train-mismatch to evaluate it anyway"
    model = sidecar.get("model", args.method)
    seed = sidecar.get("train", {}).get("seed", 0)
    own = (
        f"windswarm train --config {args.config} --model {model} --seed {seed} --out "
        "<a path of its own>"
    )
    if trained != profile:
        return (
            f"{args.checkpoint} was trained with profile {trained!r}, and {args.config} is "
            f"profile {profile!r}, whose train section differs; evaluate it with a "
            f"{trained!r} profile, train a checkpoint for {profile!r} ({own}), {anyway}:{keys}"
        )
    return (
        f"{args.checkpoint} is stale: it was trained with other train settings than the "
        f"profile {args.config}'s (the profile changed since); evaluate it with the profile "
        f"it was trained with, train one for this profile ({own}), {anyway}:{keys}"
    )


def _check_own_name(controller, source: str) -> None:
    from windswarm.agents.registry import MODELS
    from windswarm.swarm.controllers import CONTROLLERS

    if controller.name in MODELS or CONTROLLERS.get(controller.name, type(controller)) is not type(
        controller
    ):
        raise ValueError(
            f"{source}: its name {controller.name!r} is a shipped method's; set the class "
            "attribute name to another"
        )


def _controller(args, cfg, profile_swarm):
    """The controller of ``--method`` / ``--factory``, its simulator settings, seed and attributes.

    Raises
    ------
    ValueError, OSError, CheckpointError
        Naming the argument or file at fault.
    """
    from windswarm.agents.registry import MODELS
    from windswarm.evaluation import protocol
    from windswarm.swarm.controllers import (
        CONTROLLERS,
        CompensationController,
        import_object,
        resolve_controller,
    )
    from windswarm.training import checkpoint as ckpt

    method, attrs, train_seed = args.method, {}, 0
    if (method is None) == (args.factory is None):
        raise ValueError("give --method, or --factory with --checkpoint")
    if args.factory is not None:
        if args.checkpoint is None:
            raise ValueError(f"--factory {args.factory} needs --checkpoint")
        build = import_object(args.factory, "--factory")
        try:
            controller = build(args.checkpoint)
        except Exception as exc:  # the user's code: report it, naming the factory
            raise ValueError(
                f"--factory {args.factory}({args.checkpoint}) failed: {type(exc).__name__}: {exc}"
            ) from exc
        if not isinstance(controller, CompensationController):
            raise ValueError(
                f"--factory {args.factory} returned {type(controller).__name__}, "
                "not a CompensationController"
            )
        _check_own_name(controller, f"--factory {args.factory}")
        prev = bool(controller.state_prev_compensation)
        swarm_cfg = protocol.protocol_swarm(profile_swarm, cfg, prev)
        train_seed = getattr(controller, "train_seed", 0)
        attrs.update(
            controller=f"factory {args.factory}",
            checkpoint=str(args.checkpoint),
            checkpoint_sha256=ckpt.sha256_file(args.checkpoint) or "",
        )
    elif method in MODELS:
        controller, swarm_cfg, train_seed, attrs = _checkpoint_method(
            args, method, profile_swarm, cfg
        )
    elif method in CONTROLLERS or ":" in method:
        if args.checkpoint is not None:
            raise ValueError(f"{method} takes no --checkpoint (a network of your own: --factory)")
        cls = resolve_controller(method, "--method")
        swarm_cfg = protocol.protocol_swarm(profile_swarm, cfg, cls.state_prev_compensation)
        controller = cls.from_config(swarm_cfg)
        if method not in CONTROLLERS:
            _check_own_name(controller, method)
        train_seed = getattr(controller, "train_seed", 0)
        attrs["controller"] = method
    else:
        choices = ", ".join((*CONTROLLERS, *MODELS))
        raise ValueError(
            f"unknown method {method!r}; choose one of {choices}, or an import path "
            "package.module:Class of your own CompensationController"
        )
    if args.train_seed is not None:
        train_seed = args.train_seed
    return controller, swarm_cfg, train_seed, attrs


def evaluate(argv: list[str]) -> int:
    """Entry point of ``windswarm evaluate``; returns the exit code."""
    args = _parser().parse_args(argv)
    from windswarm.evaluation import protocol
    from windswarm.evaluation.run import settings
    from windswarm.training import checkpoint as ckpt

    team_sizes = args.n or [None]
    names = args.name or [None] * len(team_sizes)
    if len(args.out) != len(team_sizes) or len(names) != len(team_sizes):
        _log(
            f"windswarm evaluate: {len(team_sizes)} team size(s) (--n) need as many --out "
            f"files and --name values; got {len(args.out)} --out and {len(args.name or [])} "
            "--name"
        )
        return 2
    try:
        config = load_config(args.config)
        runs = [settings(config, n, args.k) for n in team_sizes]
    except (ConfigError, ValueError, TypeError) as exc:
        _log(f"windswarm evaluate: {exc}")
        return 2
    variables = tuple(args.variables or protocol.RECORDED)
    if "position_error" not in variables or set(variables) - set(protocol.RECORDED):
        choices = ", ".join(protocol.RECORDED)
        _log(f"windswarm evaluate: --variables: position_error and any of {choices}")
        return 2

    problem = _bad_outputs(args.out)
    if problem:  # before any evaluation runs: it would be lost at the write
        _log(f"windswarm evaluate: {problem}")
        return 2
    with contextlib.ExitStack() as locks:
        try:  # one writer per output: a second evaluation to the same --out stops here
            for out in args.out:
                locks.enter_context(ckpt.output_lock(out))
        except ckpt.OutputBusyError as exc:
            _log(f"windswarm evaluate: {exc}")
            return 1
        return _evaluate_locked(args, config, runs, names, variables)


def _bad_outputs(outs: list[Path]) -> str | None:
    """Why the ``--out`` files cannot be written, or None."""
    if len(set(map(str, outs))) != len(outs):
        return f"--out: a file is named twice ({' '.join(map(str, outs))})"
    for out in outs:
        if out.is_dir():
            return f"--out {out}: is a folder; give the netCDF file to write, e.g. {out}/eval.nc"
        parent = next((p for p in out.parents if p.exists()), None)
        if parent is not None and not parent.is_dir():
            return f"--out {out}: {parent} is a file, not a folder"
    return None


def _evaluate_locked(args, config, runs, names, variables) -> int:
    """The evaluations of ``windswarm evaluate``, run while this process holds its --out locks."""
    from windswarm.agents.registry import MODELS
    from windswarm.evaluation import protocol
    from windswarm.evaluation.results import time_index
    from windswarm.evaluation.run import evaluate_controller, load_protocol_winds
    from windswarm.training import checkpoint as ckpt

    try:  # every team size's controller first: a bad argument stops before any evaluation
        controllers = [_controller(args, cfg, profile_swarm) for cfg, profile_swarm in runs]
    except (ValueError, OSError, ckpt.CheckpointError) as exc:
        _log(f"windswarm evaluate: {exc}")
        return 2

    # loaded once for every team size: the fields depend on the split, not on n
    winds = load_protocol_winds(config, runs[0][0], args.data_dir)
    for (cfg, _), resolved, out, name in zip(runs, controllers, args.out, names, strict=True):
        controller, swarm_cfg, train_seed, attrs = resolved
        source = attrs.get("controller") or args.method or args.factory
        try:
            ds = evaluate_controller(
                controller,
                config,
                data_dir=args.data_dir,
                cfg=cfg,
                swarm_cfg=swarm_cfg,
                method=controller.name if args.method not in MODELS else args.method,
                train_seed=int(train_seed),
                attrs=attrs,
                variables=variables,
                winds=winds,
            )
        except (FloatingPointError, TypeError) as exc:  # a controller's bad force, named
            if "SwarmEnv.step" not in str(exc):
                raise
            _log(f"windswarm evaluate: controller {controller.name!r} ({source}): {exc}")
            return 1
        if name:
            ds.attrs["name"] = name
        try:
            protocol.write(ds, out)
        except (OSError, RuntimeError) as exc:  # a full disk, a file-size limit
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
            _log(
                f"windswarm evaluate: {out}: not written: writing it failed ({reason}); the "
                "disk may be full or a file-size limit (ulimit -f) reached; its temporary file "
                f"was removed and {out} is as it was before"
            )
            return 1

        err = ds["position_error"].isel(method=0, seed=0).mean(("robot", "episode")).values
        time = ds["time"].values
        marks = []
        for t in cfg.table_times:
            if t <= time[-1] + swarm_cfg.dt:
                marks.append(f"{t:g} s {err[time_index(time, t)]:.3f}")
        print(
            f"{ds.attrs['name']} (seed {train_seed}, n {swarm_cfg.n}, k {ds.attrs['k']}): mean "
            f"position error {err.mean():.4f} m over {cfg.episodes} episodes; " + ", ".join(marks)
        )
        print(f"wrote {out}")
    return 0


def export_results(argv: list[str]) -> int:
    """Entry point of ``windswarm export-results``; returns the exit code."""
    p = argparse.ArgumentParser(**command_help("export-results"))
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument("--results", nargs="+", type=Path, help="evaluation .nc files")
    which.add_argument(
        "--record",
        nargs="+",
        help="KEY:...:PATH of a study's records, one key per --record-keys (the tables' "
        "--record): the files of one key are one method, named KEY/KEY",
    )
    p.add_argument("--record-keys", nargs="+", help="column names of the keys of --record")
    p.add_argument(
        "--key-attr",
        nargs="+",
        default=[],
        metavar="COLUMN=ATTR",
        help="a key column from the files' attribute, e.g. train_k=train_k test_k=k",
    )
    p.add_argument("--out-dir", required=True, type=Path, help="folder, e.g. runs/default/results")
    p.add_argument(
        "--times", nargs="+", type=float, help="times to keep, s (default: evaluation.table_times)"
    )
    p.add_argument(
        "--variables",
        nargs="+",
        default=["position_error"],
        help="recorded variables, one CSV each (default position_error; the control effort: "
        "position_error control_magnitude tracking_magnitude compensation_magnitude)",
    )
    p.add_argument(
        "--robots",
        choices=("all", "interior"),
        default="all",
        help="robots averaged (interior: off the lattice's border, as the conditions study's "
        "interior and as_run rows are scored)",
    )
    p.add_argument(
        "--overwrite", action="store_true", help="replace compact results already in --out-dir"
    )
    args = p.parse_args(argv)
    from windswarm.evaluation.results import ResultsError, load_results, write_compact

    if (args.out_dir / "protocol.json").exists() and not args.overwrite:
        _log(
            f"windswarm export-results: {args.out_dir} already holds compact results; "
            "pass --overwrite to replace them"
        )
        return 2
    try:
        paths, names, keys = _export_inputs(args)
        results = load_results(paths, args.variables, args.robots, names)
        _set_keys(results, keys, args.key_attr)
        variable, *extra = args.variables
        written = write_compact(results, args.out_dir, args.times, variable, extra)
    except (ResultsError, OSError, KeyError) as exc:
        _log(f"windswarm export-results: {exc}")
        return 2
    seeds = sum(ds.sizes["seed"] for ds in results.values())
    print(f"{len(results)} methods ({seeds} evaluations): wrote " + ", ".join(map(str, written)))
    return 0


def _export_inputs(args: argparse.Namespace) -> tuple[list, list | None, dict]:
    """Paths, their group names (None: their own) and the keys of each group name."""
    from windswarm.evaluation.results import ResultsError

    if args.results:
        if args.record_keys:
            raise ResultsError("--record-keys names the keys of --record, not of --results")
        return list(args.results), None, {}
    if not args.record_keys:
        raise ResultsError("--record needs --record-keys (the column of each key)")
    paths, names, keys = [], [], {}
    for item in args.record:
        *values, path = item.split(":", len(args.record_keys))
        if len(values) != len(args.record_keys) or not all(values) or not path:
            spec = ":".join(k.upper() for k in args.record_keys)
            raise ResultsError(f"--record {item!r}: expected {spec}:PATH")
        name = "/".join(values)
        paths.append(Path(path))
        names.append(name)
        keys[name] = dict(zip(args.record_keys, values, strict=True))
    return paths, names, keys


def _set_keys(results: dict, keys: dict, key_attrs: list[str]) -> None:
    """Give each method its key columns (``keys`` attribute): --record's, then --key-attr's."""
    from windswarm.evaluation.results import ResultsError

    pairs = [item.split("=", 1) for item in key_attrs]
    if any(len(pair) != 2 or not all(pair) for pair in pairs):
        raise ResultsError(f"--key-attr {key_attrs}: expected COLUMN=ATTR")
    for name, ds in results.items():
        mine = dict(keys.get(name, {}))
        for column, attr in pairs:
            if attr not in ds.attrs:
                raise ResultsError(f"{ds.attrs['paths'][0]}: no attribute {attr!r} (--key-attr)")
            mine[column] = str(ds.attrs[attr])
        if mine:
            ds.attrs["keys"] = mine
