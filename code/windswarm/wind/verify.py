"""Verifying wind files: integrity, then reproducibility (:mod:`windswarm.wind.verify`)
====================================================================================

Two questions, kept apart:

1. *Integrity: is this the file that was written?* Its sha256 is compared with the
   committed ``SHA256SUMS`` (the canonical build's bytes) or, for a file regenerated
   here that is not bit-identical, with the local record written when it was generated
   (:func:`windswarm.integrity.write_local_record`). ``index.csv`` and the reference
   fingerprints are pinned by ``SHA256SUMS`` too, and each file's own recorded id, seed
   and split are compared with its index row. Every fault is named with its cause:
   missing, truncated, altered bytes, an extra file, a swapped file, a missing variable,
   another seed, an edited index.
2. *Reproducibility: is it the same flow?* A file that is not the canonical bytes is
   compared with its reference fingerprint (:mod:`windswarm.wind.fingerprint`).

Each field gets one level:

- ``bit-identical``: the canonical bytes;
- ``equivalent``: written here, every frame within the tolerance (max deviation and its frame);
- ``different``: written here, but another flow (the first frame beyond the tolerance);
- ``fault``: not the file that was written, or it does not match its index row.

The pipeline goes on for the first two and stops for the last two.

.. autosummary::

   verify_wind
   Report
   FieldCheck
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from windswarm.integrity import (
    SUMS_NAME,
    ManifestError,
    file_sha256,
    load_sums,
    local_record_path,
    read_local_record,
)
from windswarm.wind.dataset import (
    INDEX_NAME,
    WindFileError,
    WindUnitsError,
    content_hash,
    field_path,
    open_field,
    read_index,
)
from windswarm.wind.fingerprint import (
    FINGERPRINT_NAME,
    TOLERANCE,
    Comparison,
    compare,
    fingerprint,
    reference_fingerprint,
)

PASSING = ("bit-identical", "equivalent")
FILE_PATTERN = re.compile(r"wind_(\d+)\.nc")


@dataclass
class FieldCheck:
    """The verdict on one field."""

    field_id: int
    path: Path
    level: str = "fault"
    detail: str = ""
    problems: list[str] = field(default_factory=list)
    holds: int | None = None
    """Id of the field whose bytes or attributes this file holds instead (swaps)."""
    comparison: Comparison | None = None

    def fault(self, message: str) -> FieldCheck:
        self.level = "fault"
        self.problems.append(f"{self.path}: {message}")
        return self


@dataclass
class Report:
    """Verdicts of :func:`verify_wind`: per field, plus problems of the folder itself."""

    data_dir: Path
    fields: list[FieldCheck] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    """Problems of the folder (index, manifests, extra files), each naming its file."""

    @property
    def ok(self) -> bool:
        return not self.problems and all(c.level in PASSING for c in self.fields)

    def all_problems(self) -> list[str]:
        return self.problems + [p for c in self.fields for p in c.problems]

    def count(self, level: str) -> int:
        return sum(c.level == level for c in self.fields)

    def table(self) -> str:
        """One line per field: id, file, level, detail (fixed-width columns)."""
        lines = [f"{'id':>3}  {'file':<11}  {'level':<13}  detail"]
        for c in self.fields:
            lines.append(f"{c.field_id:03d}  {c.path.name:<11}  {c.level:<13}  {c.detail}")
        return "\n".join(lines)


def _file_id(name: str) -> int | None:
    match = FILE_PATTERN.fullmatch(name)
    return int(match.group(1)) if match else None


def _attribute_problems(ds, row: dict[str, str], field_id: int) -> tuple[list[str], int | None]:
    """Differences between a file's own attributes and its index row; and the id it holds."""
    attrs = ds.attrs
    problems, holds = [], None
    recorded_id = attrs.get("field_id")
    if recorded_id is not None and int(recorded_id) != field_id:
        holds = int(recorded_id)
        problems.append(f"holds field {holds:03d} (its field_id attribute), not {field_id:03d}")
    if str(attrs.get("seed")) != row["seed"]:
        seed = attrs.get("seed")
        problems.append(f"seed: the file records {seed}, {INDEX_NAME} says {row['seed']}")
    if attrs.get("split") != row["split"]:
        problems.append(
            f"split: {INDEX_NAME} says {row['split']}, the file records {attrs.get('split')}"
        )
    problems += _shape_problems(ds, row)
    return problems, holds


def _shape_problems(ds, row: dict[str, str]) -> list[str]:
    """Frames and grid of a file that differ from its index row (a resampled copy)."""
    time = ds["time"].values.astype(float)
    n, recorded_n = time.size, int(row["n_frames"])
    period = float(time[1] - time[0]) if n > 1 else float("nan")
    recorded_period = float(row["frame_period_s"])
    problems = []
    if n != recorded_n or not abs(period - recorded_period) <= 1e-6 * max(1.0, recorded_period):
        problems.append(
            f"{n} frames every {period:g} s, {INDEX_NAME} says {recorded_n} every "
            f"{recorded_period:g} s (a resampled or cut copy?)"
        )
    grid = (ds.sizes.get("y"), ds.sizes.get("x"))
    if grid != (int(row["store_grid"]),) * 2:
        problems.append(
            f"{grid[1]} x {grid[0]} grid, {INDEX_NAME} says {row['store_grid']} x "
            f"{row['store_grid']}"
        )
    return problems


class _References:
    """Reference fingerprints, read from ``fingerprints.nc4`` when first needed."""

    def __init__(self, data_dir: Path, trusted: bool):
        self.path = data_dir / FINGERPRINT_NAME
        self.trusted = trusted

    def get(self, field_id: int):
        if not self.trusted:
            return None
        return reference_fingerprint(self.path, field_id)


def _compare_flow(check: FieldCheck, ds, refs: _References) -> Comparison | None:
    ref = refs.get(check.field_id)
    if ref is None:
        return None
    comparison = compare(fingerprint(ds), ref)
    check.comparison = comparison
    return comparison


def _check_written_here(check: FieldCheck, row, refs: _References, record: dict) -> FieldCheck:
    """A file whose bytes match its local record: the same flow as the canonical one?"""
    try:
        with open_field(check.path) as ds:
            problems, check.holds = _attribute_problems(ds, row, check.field_id)
            for problem in problems:
                check.fault(problem)
            if problems:
                return check
            ds = ds.load()
            if content_hash(ds) == row["content_hash"]:
                check.level = "equivalent"
                check.detail = "identical arrays, other bytes (netCDF library); max deviation 0"
                return check
            comparison = _compare_flow(check, ds, refs)
    except (WindFileError, OSError, RuntimeError) as exc:
        return check.fault(f"unreadable although it matches its local record ({exc})")
    if comparison is None:
        return check.fault(
            f"regenerated here (not bit-identical) and no trusted reference fingerprint "
            f"in {refs.path.name} to compare with"
        )
    check.level = comparison.level
    where = f"; FFTW flags {record['fftw_flags']}" if record.get("fftw_flags") else ""
    check.detail = comparison.describe() + where
    if comparison.level == "different":
        check.problems.append(f"{check.path}: a different flow: {comparison.describe()}")
    return check


def _diagnose(check: FieldCheck, row, refs: _References, digest: str, record) -> FieldCheck:
    """A file whose bytes match neither manifest: name the real cause."""
    # a file written here is measured against its local record, a canonical one against the index
    source = "its local record" if record else INDEX_NAME
    expected = record if record else {"sha256": row["sha256"], "bytes": row["bytes"]}
    size, recorded = check.path.stat().st_size, int(expected["bytes"])
    altered = (
        f"wrong checksum: bytes altered after they were written (sha256 {digest[:12]}..., "
        f"{'its local record' if record else SUMS_NAME} says {expected['sha256'][:12]}...)"
    )
    try:
        ds = open_field(check.path)
    except WindUnitsError as exc:  # values in other units: say so, not "flow: different"
        return check.fault(f"{str(exc).split(': ', 1)[1]}; {altered}")
    except WindFileError as exc:
        if "wrong variables" in str(exc):
            return check.fault(str(exc).split(": ", 1)[1] + " (the file was rewritten)")
        if size < recorded:
            return check.fault(f"truncated ({size} bytes, {source} says {recorded})")
        if size > recorded:
            return check.fault(
                f"larger than recorded ({size} bytes, {source} says {recorded}) and not a "
                "readable netCDF file"
            )
        return check.fault(f"{altered}; it no longer opens as netCDF")
    with ds:
        problems, check.holds = _attribute_problems(ds, row, check.field_id)
        for problem in problems:
            check.fault(problem)
        if problems:
            return check
        try:
            comparison = _compare_flow(check, ds.load(), refs)
            flow = f"; flow: {comparison.level}, {comparison.describe()}" if comparison else ""
        except (OSError, RuntimeError, ValueError) as exc:
            flow = f"; a frame cannot be read ({type(exc).__name__}: {exc})"
    hint = "" if record else " (no local record of a regeneration here)"
    return check.fault(f"{altered}{hint}{flow}")


def _check_field(
    field_id: int, row, data_dir: Path, sums: dict[str, str], refs: _References, deep: bool
) -> FieldCheck:
    path = field_path(field_id, data_dir)
    check = FieldCheck(field_id, path)
    if row is None:
        return check.fault(f"id {field_id} is not in {INDEX_NAME}")
    if not path.is_file():
        return check.fault("missing")
    digest = file_sha256(path)
    by_sha = {d: n for n, d in sums.items() if _file_id(n) is not None}
    if digest == sums.get(path.name, row["sha256"]):
        if deep:
            try:
                with open_field(path) as ds:
                    problems, check.holds = _attribute_problems(ds, row, field_id)
            except WindFileError as exc:  # a canonical file is readable; an index edit is not
                return check.fault(str(exc).split(": ", 1)[1])
            for problem in problems:
                check.fault(problem)
            if problems:
                return check
        check.level = "bit-identical"
        return check
    other = by_sha.get(digest)
    if other is not None:
        check.holds = _file_id(other)
        return check.fault(f"holds the bytes of {other} (field {check.holds:03d})")
    try:
        record = read_local_record(path)
    except ManifestError as exc:
        return check.fault(str(exc))
    if record is not None and record.get("sha256") == digest:
        return _check_written_here(check, row, refs, record)
    check = _diagnose(check, row, refs, digest, record)
    if record is not None:
        check.detail = f"matches neither {SUMS_NAME} nor {local_record_path(path).name}"
    return check


def _name_swaps(checks: dict[int, FieldCheck]) -> None:
    """Two files that each hold the other's field are reported as swapped, once each."""
    for check in checks.values():
        other = checks.get(check.holds) if check.holds is not None else None
        if other is not None and other.holds == check.field_id:
            check.problems = [f"{check.path}: swapped with {other.path.name}"]


def _trusted_files(data_dir: Path, sums: dict[str, str], report: Report) -> dict[str, bool]:
    """The index and fingerprint files that match ``SHA256SUMS`` (name -> True).

    The problems of the others (unlisted, missing, altered) are added to ``report``.
    """
    trusted = {}
    for name, hint in ((INDEX_NAME, " (a split relabelled, a row deleted or edited?)"),
                       (FINGERPRINT_NAME, "")):  # fmt: skip
        path = data_dir / name
        if name not in sums:
            report.problems.append(f"{path}: not listed in {SUMS_NAME}")
        elif not path.is_file():
            report.problems.append(f"{path}: missing (listed in {SUMS_NAME})")
        elif file_sha256(path) != sums[name]:
            report.problems.append(f"{path}: wrong checksum: altered after {SUMS_NAME}{hint}")
        else:
            trusted[name] = True
    return trusted


def _check_lists_agree(
    data_dir: Path, rows: dict[int, dict[str, str]], canonical: dict[str, str], report: Report
) -> None:
    """Add to ``report`` each wind file that the index and ``SHA256SUMS`` list differently."""
    for field_id, row in rows.items():
        name = field_path(field_id, ".").name
        if canonical.get(name, row["sha256"]) != row["sha256"]:
            report.problems.append(f"{data_dir / name}: {INDEX_NAME} and {SUMS_NAME} disagree")
        elif name not in canonical:
            report.problems.append(f"{data_dir / name}: not listed in {SUMS_NAME}")
    for name in sorted(canonical):
        if _file_id(name) not in rows:
            report.problems.append(
                f"{data_dir / name}: listed in {SUMS_NAME} but has no row in {INDEX_NAME} "
                "(a row deleted?)"
            )


def _check_extra_files(
    data_dir: Path, rows: dict[int, dict[str, str]], canonical: dict[str, str], report: Report
) -> None:
    """Add to ``report`` each ``wind_*.nc`` in ``data_dir`` that the index does not list."""
    for path in sorted(data_dir.glob("wind_*.nc")):
        if _file_id(path.name) not in rows:
            listed = ""
            if path.name in canonical:
                same = file_sha256(path) == canonical[path.name]
                listed = f"; {SUMS_NAME} lists it" + ("" if same else ", with other bytes")
            report.problems.append(f"{path}: extra file: not in {INDEX_NAME}{listed}")


def _present_ids(
    data_dir: Path, ids: list[int] | None, rows: dict[int, dict[str, str]], report: Report
) -> list[int]:
    """The fields asked for (default: all of the index) whose files are in ``data_dir``.

    None of them there is a problem, added to ``report``.
    """
    wanted = ids if ids is not None else sorted(rows)
    ids = [i for i in wanted if field_path(i, data_dir).is_file()]
    if not ids:
        report.problems.append(
            f"{data_dir}: none of the {len(wanted)} wind file(s) asked for is there"
        )
    return ids


def verify_wind(
    data_dir: str | Path, ids: list[int] | None = None, deep: bool = True, present: bool = False
) -> Report:
    """Check the wind files of ``data_dir`` (integrity, then reproducibility).

    Parameters
    ----------
    data_dir : str or Path
        Folder with ``wind_XXX.nc``, ``index.csv``, ``SHA256SUMS`` and ``fingerprints.nc4``.
    ids : list of int, optional
        Only these fields (default: every field of the index, and files on disk that the
        index does not list are reported as extra).
    deep : bool
        Also open canonical files and compare their recorded id, seed and split with the
        index (files that are not the canonical bytes are always opened).
    present : bool
        Only the fields whose files are there (a subset fetched with ``--ids`` or
        ``--split``): absent files are not reported, extra files still are. A folder with
        none of the index's files is a problem.

    Returns
    -------
    Report
        One :class:`FieldCheck` per field and the problems of the folder itself.
    """
    data_dir = Path(data_dir)
    report = Report(data_dir)
    try:
        rows = {int(r["id"]): r for r in read_index(data_dir)}
    except WindFileError as exc:
        report.problems.append(str(exc))
        return report
    sums, problems = load_sums(data_dir)
    if problems:
        report.problems += problems
        return report
    trusted = _trusted_files(data_dir, sums, report)
    canonical = {n: d for n, d in sums.items() if _file_id(n) is not None}
    _check_lists_agree(data_dir, rows, canonical, report)
    if ids is None:
        _check_extra_files(data_dir, rows, canonical, report)
    if present:
        ids = _present_ids(data_dir, ids, rows, report)
    refs = _References(data_dir, trusted.get(FINGERPRINT_NAME, False))
    checks = {}
    for field_id in ids if ids is not None else sorted(rows):
        checks[field_id] = _check_field(field_id, rows.get(field_id), data_dir, sums, refs, deep)
    _name_swaps(checks)
    for check in checks.values():
        if check.level == "fault" and not check.detail:
            check.detail = check.problems[0].split(": ", 1)[1] if check.problems else ""
    report.fields = list(checks.values())
    return report


__all__ = ["verify_wind", "Report", "FieldCheck", "TOLERANCE", "PASSING"]
