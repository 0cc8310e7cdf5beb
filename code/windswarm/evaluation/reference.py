"""Shipping checkpoints with their reference numbers (:mod:`windswarm.evaluation.reference`).

``windswarm ship-checkpoints --checkpoint-dir checkpoints --results results/eval/*/seed*.nc``
writes, into the checkpoint folder,

- ``SHA256SUMS``: the sha256 of every checkpoint, sidecar and training curve (``windswarm verify
  --checkpoints checkpoints`` checks it);
- ``reference_eval.json``: for each evaluated checkpoint, its sha256 and the mean
  position error (m) of every protocol episode with the episode's wind field, so that a
  user (and ``tests/test_shipped_checkpoints.py``) can re-run one field and compare.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import xarray as xr

from windswarm.integrity import atomic_write_text, file_sha256, write_sums

REFERENCE_NAME = "reference_eval.json"


def episode_errors(path: str | Path) -> dict[str, object]:
    """Per-episode mean position error (m, over robots and steps) of one evaluation file."""
    with xr.open_dataset(path, engine="netcdf4") as ds:
        error = ds["position_error"].isel(method=0, seed=0).mean(("robot", "time"))
        return {
            "checkpoint": ds.attrs["checkpoint"],
            "checkpoint_sha256": ds.attrs["checkpoint_sha256"],
            "episode_seed": int(ds.attrs["episode_seed"]),
            "episodes": {
                str(int(e)): {
                    "field_id": int(ds["field_id"].sel(episode=e)),
                    "position_error_m": round(float(error.sel(episode=e)), 7),
                }
                for e in ds["episode"].values
            },
        }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="windswarm ship-checkpoints", description=__doc__)
    parser.add_argument("--checkpoint-dir", required=True, type=Path)
    parser.add_argument("--results", nargs="+", required=True, help="evaluations of checkpoints")
    args = parser.parse_args(argv)

    folder = args.checkpoint_dir
    shipped = sorted(p for p in folder.rglob("*") if p.suffix in (".pt", ".json", ".csv")
                     and ".resume" not in p.name and p.name != REFERENCE_NAME)  # fmt: skip
    reference = {}
    for path in sorted(args.results):
        entry = episode_errors(path)
        ckpt = Path(entry["checkpoint"])
        if file_sha256(ckpt) != entry["checkpoint_sha256"]:
            raise SystemExit(f"{path}: evaluated {ckpt} has changed since (sha256 differs)")
        reference[ckpt.relative_to(folder).as_posix()] = entry
    atomic_write_text(folder / REFERENCE_NAME, json.dumps(reference, indent=1, sort_keys=True))
    write_sums(folder, shipped + [folder / REFERENCE_NAME])
    print(f"{folder}: {len(shipped)} files in SHA256SUMS, {len(reference)} reference evaluations")
    return 0
