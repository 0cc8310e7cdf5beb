"""``windswarm generate-wind | index-wind | verify`` (:mod:`windswarm.wind.commands`)."""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from windswarm.config import load_config, section
from windswarm.wind.config import WindConfig


def _logging() -> None:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    logging.getLogger("fluidsim").setLevel(logging.WARNING)


def generate_wind(argv: list[str]) -> int:
    """Simulate one field and write it as netCDF."""
    parser = argparse.ArgumentParser(prog="windswarm generate-wind", description=__doc__)
    parser.add_argument("--config", required=True, help="profile YAML (config/*.yaml)")
    parser.add_argument("--id", type=int, required=True, help="field id, 0 .. n_fields - 1")
    parser.add_argument("--out", type=Path, required=True, help="output wind_XXX.nc")
    args = parser.parse_args(argv)
    _logging()
    cfg = section(load_config(args.config), "wind", WindConfig)
    if not 0 <= args.id < cfg.n_fields:
        parser.error(f"--id {args.id} outside 0 .. {cfg.n_fields - 1} (wind.n_fields)")

    from windswarm.wind.dataset import write_field
    from windswarm.wind.generate import simulate_field

    result = simulate_field(cfg, args.id)
    write_field(result, cfg, args.out)
    logging.getLogger("windswarm").info(
        "wrote %s: seed %d, scale %.4f, %d attempt(s), %.1f s wall",
        args.out,
        result.seed,
        result.scale,
        result.attempts,
        result.wall_seconds,
    )
    return 0


def index_wind(argv: list[str]) -> int:
    """Write index.csv and SHA256SUMS, or check the files against recorded ones."""
    parser = argparse.ArgumentParser(prog="windswarm index-wind", description=__doc__)
    parser.add_argument("files", nargs="+", type=Path, help="wind_XXX.nc files")
    parser.add_argument("--data-dir", type=Path, required=True, help="where the index lives")
    parser.add_argument("--force", action="store_true",
                        help="overwrite a recorded index that the files do not match")  # fmt: skip
    args = parser.parse_args(argv)
    from windswarm.wind import dataset

    if (args.data_dir / dataset.INDEX_NAME).is_file() and not args.force:
        # a recorded (committed) index is the reference: regenerated files must match it
        problems = dataset.compare_with_index(dataset.compute_index(args.files), args.data_dir)
        for problem in problems:
            print(problem, file=sys.stderr)
        if problems:
            message = "the recorded files are kept (use --force to replace them)"
            print(f"index-wind: {len(problems)} difference(s); {message}", file=sys.stderr)
            return 1
        print(f"{len(args.files)} fields match the recorded index in {args.data_dir}")
        return 0
    rows = dataset.write_index(args.files, args.data_dir)
    print(f"indexed {len(rows)} fields in {args.data_dir}")
    return 0


def verify(argv: list[str]) -> int:
    """Check wind files (and checkpoints, if given) against their manifests."""
    parser = argparse.ArgumentParser(prog="windswarm verify", description=__doc__)
    parser.add_argument("data_dir", nargs="?", type=Path, default=Path("wind_data"))
    parser.add_argument("--ids", type=int, nargs="*", help="only these field ids")
    parser.add_argument("--split", choices=["train", "test"], help="only this split")
    parser.add_argument("--shallow", action="store_true", help="skip the content hashes")
    parser.add_argument("--checkpoints", type=Path, metavar="DIR",
                        help="also check DIR/SHA256SUMS (shipped checkpoints)")  # fmt: skip
    args = parser.parse_args(argv)
    from windswarm.wind.dataset import split_ids, verify_directory

    ids = args.ids
    if args.split:
        ids = split_ids(args.data_dir, args.split)
    problems = verify_directory(args.data_dir, ids=ids, deep=not args.shallow)
    if args.checkpoints is not None:
        from windswarm.integrity import check_sums

        problems += check_sums(args.checkpoints)
    for problem in problems:
        print(problem, file=sys.stderr)
    if problems:
        print(f"verify: {len(problems)} problem(s) in {args.data_dir}", file=sys.stderr)
        return 1
    checked = f" and {args.checkpoints}" if args.checkpoints is not None else ""
    print(f"verify: {args.data_dir}{checked} OK")
    return 0
