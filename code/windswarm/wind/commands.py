"""``windswarm generate-wind | index-wind | verify`` (:mod:`windswarm.wind.commands`)."""

from __future__ import annotations

import argparse
import logging
import re
import sys
from pathlib import Path

from windswarm.cli import command_help
from windswarm.wind.config import WindConfig


def _logging() -> None:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    logging.getLogger("fluidsim").setLevel(logging.WARNING)


def generate_wind(argv: list[str]) -> int:
    """Simulate one field and write it as netCDF."""
    parser = argparse.ArgumentParser(**command_help("generate-wind"))
    parser.add_argument("--config", help="profile YAML (config/*.yaml)")
    parser.add_argument("--id", type=int, help="field id, 0 .. n_fields - 1")
    parser.add_argument("--like", type=Path, metavar="FILE",
                        help="regenerate FILE's field from the parameters recorded in it "
                             "(instead of --config and --id)")  # fmt: skip
    parser.add_argument("--out", type=Path, required=True, help="output wind_XXX.nc")
    args = parser.parse_args(argv)
    _logging()
    if args.like is not None:
        if args.config or args.id is not None:
            parser.error("--like takes the profile and id from the file: no --config, --id")
        from windswarm.wind.dataset import WindFileError
        from windswarm.wind.generate import config_of_file

        try:
            cfg, field_id = config_of_file(args.like)
        except WindFileError as exc:
            print(f"generate-wind: {exc}", file=sys.stderr)
            return 1
    else:
        if not args.config or args.id is None:
            parser.error("give --config and --id (or --like FILE)")
        from windswarm.config import load_config, section

        cfg, field_id = section(load_config(args.config), "wind", WindConfig), args.id
        if not 0 <= field_id < cfg.n_fields:
            parser.error(f"--id {field_id} outside 0 .. {cfg.n_fields - 1} (wind.n_fields)")

    from windswarm.integrity import write_local_record
    from windswarm.wind.dataset import write_field
    from windswarm.wind.fetch import terminate_as_exit
    from windswarm.wind.generate import extra_fftw_flags, simulate_field

    with terminate_as_exit():  # SIGTERM: the fluidsim folder and the temporary file go
        result = simulate_field(cfg, field_id)
        write_field(result, cfg, args.out)
    # the local record: if these bytes are not the canonical ones (other hardware), later
    # stages still check the file against what was written here
    write_local_record(args.out, fftw_flags=list(extra_fftw_flags()), seed=result.seed)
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
    """Write index.csv, fingerprints.nc4 and SHA256SUMS, or check files against recorded ones."""
    parser = argparse.ArgumentParser(**command_help("index-wind"))
    parser.add_argument("files", nargs="+", type=Path, help="wind_XXX.nc files")
    parser.add_argument("--data-dir", type=Path, required=True, help="where the index lives")
    parser.add_argument("--force", action="store_true",
                        help="write a new reference over a recorded index (explicit, "
                             "never run by the pipeline)")  # fmt: skip
    args = parser.parse_args(argv)
    from windswarm.wind import dataset

    if (args.data_dir / dataset.INDEX_NAME).is_file() and not args.force:
        # a recorded (committed) index is the reference: regenerated files are verified
        # against it (bit-identical or equivalent pass), never written over it
        ids = []
        for path in args.files:
            if path.parent.resolve() != args.data_dir.resolve():
                parser.error(f"{path}: not in --data-dir {args.data_dir}")
            match = re.fullmatch(r"wind_(\d+)\.nc", path.name)
            if match is None:
                parser.error(f"{path}: not a wind_XXX.nc file name")
            ids.append(int(match.group(1)))
        from windswarm.wind.verify import verify_wind

        report = verify_wind(args.data_dir, ids=sorted(ids))
        _print_report(report, "index-wind")
        if not report.ok:
            message = "the recorded files are kept (use --force to write a new reference)"
            print(f"index-wind: {message}", file=sys.stderr)
            return 1
        print(f"{len(ids)} fields match the recorded index in {args.data_dir}")
        return 0
    rows = dataset.write_index(args.files, args.data_dir)
    print(f"indexed {len(rows)} fields in {args.data_dir}")
    return 0


def _print_report(report, prog: str) -> None:
    """The table on stdout; the problems and a one-line summary of equivalents on stderr."""
    print(report.table())
    for problem in report.all_problems():
        print(problem, file=sys.stderr)
    equivalent = [f"{c.field_id:03d}" for c in report.fields if c.level == "equivalent"]
    if equivalent:
        # said once: the pipeline goes on with fields that are the same flow, other bits
        summary = f"{len(equivalent)} field(s) equivalent within the tolerance, not bit-identical"
        print(f"{prog}: {summary} (regenerated here): {' '.join(equivalent)}", file=sys.stderr)


def verify(argv: list[str]) -> int:
    """Check wind files (integrity, then reproducibility level) and/or shipped checkpoints."""
    parser = argparse.ArgumentParser(**command_help("verify"))
    parser.add_argument(
        "data_dir",
        nargs="?",
        type=Path,
        help="wind folder (default wind_data; none when only --checkpoints is given)",
    )
    parser.add_argument("--ids", type=int, nargs="+", help="only these field ids")
    parser.add_argument("--split", choices=["train", "test"], help="only this split")
    parser.add_argument(
        "--shallow", action="store_true", help="do not open canonical files (sha256 only)"
    )
    parser.add_argument(
        "--present",
        action="store_true",
        help="only the files that are there (a subset fetched with --ids or --split)",
    )
    parser.add_argument(
        "--checkpoints",
        type=Path,
        metavar="DIR",
        help="check DIR/SHA256SUMS (shipped checkpoints), in its own report",
    )
    args = parser.parse_args(argv)
    wind_asked = args.data_dir is not None or args.ids or args.split or args.checkpoints is None
    status = 0
    if wind_asked:
        status |= _verify_wind(args.data_dir or Path("wind_data"), args)
    if args.checkpoints is not None:
        status |= _verify_checkpoints(args.checkpoints)
    return status


def _verify_wind(data_dir: Path, args) -> int:
    from windswarm.wind.dataset import WindFileError, split_ids
    from windswarm.wind.verify import verify_wind

    ids = args.ids
    if args.split:
        try:
            in_split = split_ids(data_dir, args.split)
            ids = [i for i in in_split if ids is None or i in ids]
        except WindFileError as exc:
            print(exc, file=sys.stderr)
            print(f"verify: {data_dir}: cannot select split {args.split}", file=sys.stderr)
            return 1
    report = verify_wind(data_dir, ids=ids, deep=not args.shallow, present=args.present)
    _print_report(report, "verify")
    levels = ", ".join(
        f"{report.count(level)} {level}"
        for level in ("bit-identical", "equivalent", "different", "fault")
        if report.count(level)
    )
    if not report.ok:
        n = len(report.all_problems())
        print(
            f"verify: {n} problem(s) in {data_dir} ({levels or 'no field checked'})",
            file=sys.stderr,
        )
        return 1
    print(f"verify: {data_dir} OK ({levels})")
    return 0


def _verify_checkpoints(folder: Path) -> int:
    from windswarm.integrity import SUMS_NAME, check_sums, load_sums

    problems = check_sums(folder)
    for problem in problems:
        print(problem, file=sys.stderr)
    if problems:
        print(f"verify: {len(problems)} problem(s) in {folder}", file=sys.stderr)
        return 1
    n = len(load_sums(folder)[0])
    print(f"verify: {folder} OK ({n} files of {folder / SUMS_NAME})")
    return 0
