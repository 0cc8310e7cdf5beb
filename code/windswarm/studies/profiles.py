"""Profiles of the studies (:mod:`windswarm.studies.profiles`)
==============================================================

A study file (``config/studies/conditions.yaml``, ``config/studies/budget.yaml``) names
the dotted keys each of its runs changes in the profile the workflow runs under (the base).
This module turns one of its runs into a complete profile, validated by the profile schema
like any other, so the usual commands (``windswarm train``, ``windswarm evaluate``) run it
unchanged::

    windswarm study-profile --base config/default.yaml \\
        --study config/studies/conditions.yaml --condition noise \\
        --out results/studies/conditions/noise/profile.yaml

.. autosummary::

   load_study          read and check a study file
   condition_profile   the profile of one condition of the conditions study
   budget_profile      the profile of one model's run of the budget study
   override            a profile with dotted keys changed
"""

from __future__ import annotations

import argparse
import copy
from pathlib import Path
from typing import Any

import yaml

from windswarm.cli import command_help
from windswarm.config import ConfigError, load_config, validate_config
from windswarm.integrity import atomic_write_text

ROBOT_SETS = ("all", "interior")


def load_study(path: str | Path) -> dict[str, Any]:
    """Read a study file and check the keys every study needs.

    Raises
    ------
    ConfigError
        Naming the file and the missing or malformed key.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: study file not found")
    study = yaml.safe_load(path.read_text()) or {}
    if not isinstance(study, dict):
        raise ConfigError(f"{path}: a study is a mapping")
    if not isinstance(study.get("set", {}), dict):
        raise ConfigError(f"{path}: 'set' (the keys every run of the study changes) is a mapping")
    if "conditions" in study:
        for name, cond in study["conditions"].items():
            if not isinstance(cond, dict) or not isinstance(cond.get("set", {}), dict):
                raise ConfigError(f"{path}: conditions.{name}: needs a 'set' mapping")
            robots = cond.get("robots", "all")
            if robots not in ROBOT_SETS:
                raise ConfigError(f"{path}: conditions.{name}.robots = {robots!r}: {ROBOT_SETS}")
            unknown = set(cond.get("models", [])) - set(study["models"])
            if unknown:
                raise ConfigError(f"{path}: conditions.{name}.models: {sorted(unknown)} unknown")
            if cond.get("winds") is not None and cond["winds"] not in study.get("winds", {}):
                raise ConfigError(
                    f"{path}: conditions.{name}.winds = {cond['winds']!r}: no such entry in "
                    f"'winds' ({sorted(study.get('winds', {}))})"
                )
    elif "runs" in study:
        for model, run in study["runs"].items():
            if run.get("up_to") not in study["multiples"]:
                raise ConfigError(f"{path}: runs.{model}.up_to must be one of 'multiples'")
    else:
        raise ConfigError(f"{path}: a study has 'conditions' or 'runs'")
    study["path"] = str(path)
    return study


def override(profile: dict[str, Any], changes: dict[str, Any], source: str) -> dict[str, Any]:
    """``profile`` with the dotted keys of ``changes`` set, validated again.

    Raises
    ------
    ConfigError
        Naming ``source`` and the key, for a key the profile schema does not know.
    """
    out = copy.deepcopy(profile)
    for dotted, value in changes.items():
        *parents, key = dotted.split(".")
        node = out
        for part in parents:
            if not isinstance(node.get(part), dict):
                raise ConfigError(f"{source}: {dotted}: {part!r} is not a profile section")
            node = node[part]
        node[key] = value
    return validate_config(out, source=f"{source} (profile after the changes)")


def _with_paths(profile: dict[str, Any], name: str, checkpoints: str, results: str):
    profile = dict(profile, profile=name, checkpoint_dir=checkpoints, results_dir=results)
    return validate_config(profile, source=name)


def condition_profile(
    study: dict[str, Any], condition: str, base: dict[str, Any]
) -> dict[str, Any]:
    """The profile of ``condition``: the profile ``base`` with the study's common keys
    (its top-level ``set``) and then the condition's own keys changed.

    A condition that changes nothing, with no common keys either, keeps the base's
    checkpoint folder, so its models are the base's own; every other condition trains into
    ``<checkpoint_dir>/conditions/<name>``.
    """
    if condition not in study["conditions"]:
        raise ConfigError(
            f"{study['path']}: no condition {condition!r}; choose {sorted(study['conditions'])}"
        )
    spec = study["conditions"][condition]
    winds = study.get("winds", {}).get(spec.get("winds"), {})
    changes = {**study.get("set", {}), **winds.get("set", {}), **spec.get("set", {})}
    profile = override(base, changes, f"{study['path']}: conditions.{condition}")
    ckpts = base["checkpoint_dir"]
    if changes:
        ckpts = f"{ckpts}/conditions/{condition}"
    results = f"{base['results_dir']}/studies/conditions/{condition}"
    return _with_paths(profile, f"{base['profile']}/conditions/{condition}", ckpts, results)


def budget_profile(study: dict[str, Any], model: str, base: dict[str, Any]) -> dict[str, Any]:
    """The profile of ``model``'s budget run: ``up_to`` times the base's transitions,
    a snapshot at every smaller multiple."""
    if model not in study["runs"]:
        raise ConfigError(f"{study['path']}: no run {model!r}; choose {sorted(study['runs'])}")
    steps = int(base["train"]["total_timesteps"])
    top = int(study["runs"][model]["up_to"])
    changes = dict(study.get("set", {}))
    changes["train.total_timesteps"] = top * steps
    changes["train.snapshots"] = [m * steps for m in study["multiples"] if m < top]
    profile = override(base, changes, f"{study['path']}: runs.{model}")
    return _with_paths(
        profile,
        f"{base['profile']}/budget/{model}",
        f"{base['checkpoint_dir']}/budget",
        f"{base['results_dir']}/studies/budget",
    )


def _write_yaml(profile: dict[str, Any], out: Path, header: str) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, header + yaml.safe_dump(profile, sort_keys=False))


def main(argv: list[str] | None = None) -> int:
    """``windswarm study-profile``: write the profile of one run of a study."""
    p = argparse.ArgumentParser(**command_help("study-profile"))
    p.add_argument("--base", required=True, help="the profile the study changes")
    p.add_argument("--study", required=True, help="config/studies/<study>.yaml")
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument("--condition", help="a condition of a conditions study")
    which.add_argument("--model", help="a model of a budget study")
    p.add_argument("--out", required=True, type=Path, help="profile YAML to write")
    args = p.parse_args(argv)
    study, base = load_study(args.study), load_config(args.base)
    if args.condition:
        profile = condition_profile(study, args.condition, base)
    else:
        profile = budget_profile(study, args.model, base)
    header = f"# written by windswarm study-profile from {args.base} and {args.study}\n"
    _write_yaml(profile, args.out, header)
    print(f"wrote {args.out}")
    return 0
