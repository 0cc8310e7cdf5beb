"""The shipped checkpoints' committed reference (:mod:`windswarm.evaluation.reference`)
======================================================================================

``checkpoints/reference_eval.json`` is a committed reference: for each shipped checkpoint of
the ablation, its sha256, the protocol's episode seed and, per evaluation episode, the
episode's wind field and its mean position error (m, over robots and steps). The normal
pipeline never rewrites it. Two commands:

- ``windswarm check-reference --checkpoint-dir checkpoints --results results/eval/*/seed*.nc
  --report results/reference_check.md`` compares fresh evaluations with the committed
  reference (the ``check_reference`` rule of ``snakemake all``). Each checkpoint is
  ``equal`` (to the 7 stored decimals), ``within tolerance`` (the largest deviation and its
  episode are given), ``MISMATCH`` (the first episode beyond the tolerance), ``checkpoint
  changed`` (its sha256 is not the reference's: retrained or replaced), ``protocol
  changed`` (other episodes or fields), ``not in reference`` or ``not evaluated``. It
  writes the report, prints one summary line and exits 0 (``--strict``: 1 unless every
  checkpoint is equal or within tolerance). A mismatch warns rather than stops the
  workflow: the fresh figures are still built and the report says what differs.
- ``windswarm ship-checkpoints --write --checkpoint-dir checkpoints --results ...`` writes
  a new reference and ``checkpoints/SHA256SUMS`` (the ``new_reference`` target:
  ``snakemake --cores 2 new_reference``). Without ``--write`` it refuses.

The tolerance (:data:`RTOL`, :data:`ATOL`) covers what legitimately moves a shipped
checkpoint's numbers: wind fields regenerated on other hardware, which verify calls
"equivalent" (not bit-identical), and the last bits of batched arithmetic. Measured with
``code/benchmarks/reference_tolerance.py`` on test field 6 and the shipped full model
(docs/statistics.md): another batch size changed nothing; 1e-6 m/s of noise on the wind
(the other-hardware deviation of a regenerated field) moved an episode's error by 1.4e-7
relative; another training seed's checkpoint by 6.3e-2, and of the 58 230 episode pairs
of two different shipped checkpoints 22 (0.04 %) fall within the tolerance. The tolerance
tells checkpoints, code and protocols apart; telling wind fields apart is ``windswarm
verify``'s job (1e-3 m/s of noise moves an episode's error by only 1.4e-5).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import xarray as xr

from windswarm.cli import command_help
from windswarm.integrity import atomic_write_text, check_sums, file_sha256, write_sums

REFERENCE_NAME = "reference_eval.json"
DECIMALS = 7  # stored decimals of an episode's error, m
RTOL = 1e-4  # relative tolerance of an episode's error (measured deviations <= ~1e-6)
ATOL = 1e-6  # m: absolute floor, for the near-zero errors of the observer variants
OK_STATUSES = ("equal", "within tolerance")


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
                    "position_error_m": round(float(error.sel(episode=e)), DECIMALS),
                }
                for e in ds["episode"].values
            },
        }


def within(fresh: float, reference: float, rtol: float = RTOL, atol: float = ATOL) -> bool:
    """``|fresh - reference| <= atol + rtol |reference|`` (errors in m)."""
    return abs(fresh - reference) <= atol + rtol * abs(reference)


@dataclass
class Check:
    """The comparison of one checkpoint's fresh evaluation with its reference entry."""

    checkpoint: str
    status: str
    detail: str
    max_deviation_m: float | None = None

    @property
    def ok(self) -> bool:
        return self.status in OK_STATUSES


def compare_entry(name: str, fresh: dict, reference: dict | None) -> Check:
    """Compare the :func:`episode_errors` of a fresh evaluation with a reference entry."""
    if reference is None:
        return Check(name, "not in reference", "a checkpoint the reference does not list")
    if fresh["checkpoint_sha256"] != reference["checkpoint_sha256"]:
        return Check(
            name,
            "checkpoint changed",
            f"sha256 {fresh['checkpoint_sha256'][:12]}, reference "
            f"{reference['checkpoint_sha256'][:12]} (retrained or replaced: not comparable)",
        )
    ours, theirs = fresh["episodes"], reference["episodes"]
    common = sorted(set(ours) & set(theirs), key=int)
    same_layout = fresh["episode_seed"] == reference["episode_seed"] and all(
        ours[e]["field_id"] == theirs[e]["field_id"] for e in common
    )
    if not same_layout or not common:
        return Check(
            name,
            "protocol changed",
            f"{len(ours)} episodes, episode seed {fresh['episode_seed']}; the reference has "
            f"{len(theirs)}, episode seed {reference['episode_seed']}, other fields",
        )
    numbers = _compare_numbers(ours, theirs, common)
    if set(ours) != set(theirs):  # episodes added or removed: a protocol change
        return Check(
            name,
            "protocol changed",
            f"{len(ours)} episodes, the reference {len(theirs)}; the {len(common)} common "
            f"episodes: {numbers.status}, {numbers.detail}",
            numbers.max_deviation_m,
        )
    return Check(name, numbers.status, numbers.detail, numbers.max_deviation_m)


def _compare_numbers(ours: dict, theirs: dict, episodes: list[str]) -> Check:
    worst, worst_episode, first_bad = 0.0, episodes[0], None
    for episode in episodes:
        a, b = ours[episode]["position_error_m"], theirs[episode]["position_error_m"]
        if abs(a - b) > worst:
            worst, worst_episode = abs(a - b), episode
        if first_bad is None and not within(a, b):
            first_bad = (episode, a, b)
    if first_bad is not None:
        episode, a, b = first_bad
        field = ours[episode]["field_id"]
        return Check(
            "",
            "MISMATCH",
            f"episode {episode} (field {field}): {a:.7f} m, reference {b:.7f} m "
            f"(beyond {RTOL:g} relative + {ATOL:g} m); largest deviation {worst:.2e} m",
            worst,
        )
    if worst == 0.0:
        return Check("", "equal", f"{len(episodes)} episodes equal to {DECIMALS} decimals", 0.0)
    return Check(
        "",
        "within tolerance",
        f"largest deviation {worst:.2e} m in episode {worst_episode} "
        f"(tolerance {RTOL:g} relative + {ATOL:g} m)",
        worst,
    )


def check(
    folder: Path, results: list[str], only: tuple[str, ...] = (), exclude: tuple[str, ...] = ()
) -> list[Check]:
    """One :class:`Check` per checkpoint in the fresh ``results`` or the reference.

    ``only`` and ``exclude`` are prefixes of reference names (``conditions/``): a check of
    one part of the workflow leaves the reference entries of the other parts out, instead
    of reporting them as not evaluated.
    """
    path = folder / REFERENCE_NAME
    reference = json.loads(path.read_text()) if path.is_file() else {}
    reference = {
        name: entry
        for name, entry in reference.items()
        if (not only or name.startswith(only)) and not (exclude and name.startswith(exclude))
    }
    checks, seen = [], set()
    for result in sorted(results):
        fresh = episode_errors(result)
        name = _relative(Path(fresh["checkpoint"]), folder)
        seen.add(name)
        checks.append(compare_entry(name, fresh, reference.get(name)))
    for name in sorted(set(reference) - seen):
        checks.append(Check(name, "not evaluated", "in the reference, but no fresh evaluation"))
    return checks


def _relative(checkpoint: Path, folder: Path) -> str:
    try:
        return checkpoint.resolve().relative_to(folder.resolve()).as_posix()
    except ValueError:
        return checkpoint.as_posix()


def summary(checks: list[Check], folder: Path) -> str:
    """The one line the workflow's log shows."""
    bad = [c for c in checks if not c.ok]
    if not (folder / REFERENCE_NAME).is_file():
        return f"reference check: no committed {folder / REFERENCE_NAME}; nothing compared"
    if not bad:
        return (
            f"reference check OK: {len(checks)} checkpoints equal or within tolerance of "
            f"{folder / REFERENCE_NAME}"
        )
    kinds = sorted({c.status for c in bad})
    return (
        f"reference check WARNING: {len(bad)} of {len(checks)} checkpoints differ from "
        f"{folder / REFERENCE_NAME} ({', '.join(kinds)})"
    )


def report(checks: list[Check], folder: Path) -> str:
    """The Markdown report: one row per checkpoint."""
    lines = [
        "# Fresh evaluations against the committed reference",
        "",
        f"Reference: `{folder / REFERENCE_NAME}` (never rewritten by `snakemake all`; "
        "`snakemake --cores 2 new_reference` writes a new one). Tolerance per episode: "
        f"{RTOL:g} relative + {ATOL:g} m (windswarm.evaluation.reference).",
        "",
        summary(checks, folder),
        "",
        "| checkpoint | status | detail |",
        "|---|---|---|",
    ]
    lines += [f"| {c.checkpoint} | {c.status} | {c.detail} |" for c in checks]
    return "\n".join(lines) + "\n"


def check_main(argv: list[str] | None = None) -> int:
    """Entry point of ``windswarm check-reference``."""
    parser = argparse.ArgumentParser(**command_help("check-reference"))
    parser.add_argument("--checkpoint-dir", required=True, type=Path)
    parser.add_argument("--results", nargs="+", required=True, help="evaluations of checkpoints")
    parser.add_argument("--report", required=True, type=Path, help="Markdown report to write")
    parser.add_argument("--strict", action="store_true", help="exit 1 on any difference")
    parser.add_argument(
        "--only", nargs="+", default=[], help="check only reference entries under these folders"
    )
    parser.add_argument(
        "--exclude", nargs="+", default=[], help="leave reference entries under these folders out"
    )
    args = parser.parse_args(argv)
    checks = check(args.checkpoint_dir, args.results, tuple(args.only), tuple(args.exclude))
    args.report.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.report, report(checks, args.checkpoint_dir))
    line = summary(checks, args.checkpoint_dir)
    print(f"{line}; details in {args.report}")
    return 1 if args.strict and any(not c.ok for c in checks) else 0


def _profile_folders() -> list[Path]:
    """The checkpoint folders of the profiles in ``config/`` (relative to the project)."""
    from windswarm.config import CONFIG_DIR, PROJECT_ROOT, load_config

    folders = []
    for profile in sorted(CONFIG_DIR.glob("*.yaml")):
        folder = Path(load_config(profile)["checkpoint_dir"])
        folders += [folder, PROJECT_ROOT / folder]
    return folders


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``windswarm ship-checkpoints``: write (``--write``) or extend (``--add``)."""
    parser = argparse.ArgumentParser(**command_help("ship-checkpoints"))
    parser.add_argument("--checkpoint-dir", required=True, type=Path)
    parser.add_argument("--results", nargs="+", required=True, help="evaluations of checkpoints")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--write", action="store_true", help="really replace the committed reference")
    mode.add_argument(
        "--add",
        action="store_true",
        help="add only the checkpoints the committed reference does not list, keeping its "
        "entries and the SHA256SUMS lines of its files as they are",
    )
    args = parser.parse_args(argv)
    folder = args.checkpoint_dir
    if not (args.write or args.add):
        print(
            f"windswarm ship-checkpoints: this replaces the committed {folder / REFERENCE_NAME} "
            "and SHA256SUMS; pass --write (or run `snakemake --cores 2 new_reference`), or "
            "--add to extend them with the checkpoints they do not list",
            file=sys.stderr,
        )
        return 2
    path = folder / REFERENCE_NAME
    reference, added, kept = {}, 0, 0
    if args.add:
        if not path.is_file():
            print(f"windswarm ship-checkpoints --add: {path} not found; nothing to add to "
                  "(--write makes a first one)", file=sys.stderr)  # fmt: skip
            return 1
        # never bless a changed file: the lines it keeps must still hold
        problems = check_sums(folder)
        if problems:
            listed = "\n  ".join(problems)
            print("windswarm ship-checkpoints --add: the committed SHA256SUMS does not hold; "
                  f"restore these files first:\n  {listed}", file=sys.stderr)  # fmt: skip
            return 1
        reference = json.loads(path.read_text())

    # another profile's checkpoint folder inside this one (checkpoints/smoke) is not shipped
    # (only folders strictly inside it: checkpoints/smoke itself lies inside checkpoints)
    nested = [
        d.resolve()
        for d in _profile_folders()
        if d.resolve() != folder.resolve() and d.resolve().is_relative_to(folder.resolve())
    ]
    shipped = sorted(p for p in folder.rglob("*") if p.suffix in (".pt", ".json", ".csv")
                     and ".resume" not in p.name and p.name != REFERENCE_NAME
                     and not any(p.resolve().is_relative_to(d) for d in nested))  # fmt: skip
    for result in sorted(args.results):
        entry = episode_errors(result)
        ckpt = Path(entry["checkpoint"])
        name = _relative(ckpt, folder)
        if args.add and name in reference:
            kept += 1
            continue
        if file_sha256(ckpt) != entry["checkpoint_sha256"]:
            print(f"windswarm ship-checkpoints: {result}: evaluated {ckpt} has changed since "
                  "(sha256 differs); evaluate it again", file=sys.stderr)  # fmt: skip
            return 1
        reference[name] = entry
        added += 1
    atomic_write_text(path, json.dumps(reference, indent=1, sort_keys=True))
    write_sums(folder, shipped + [path])
    counts = f"{added} added, {kept} kept as committed" if args.add else f"{added} written"
    print(f"{folder}: {len(shipped)} files in SHA256SUMS; reference evaluations: {counts}")
    return 0
