"""Checksum manifests in ``sha256sum -c`` format (:mod:`windswarm.integrity`).

Shared by the wind files (``wind_data/SHA256SUMS``) and the shipped checkpoints
(``checkpoints/SHA256SUMS``); paths in a manifest are relative to its folder.

A committed manifest is the canonical build's and is never rewritten by the pipeline.
A file regenerated here that is equivalent but not bit-identical (other hardware) gets a
*local record* instead, written when it is generated: ``<folder>/.local/<name>.json``
with its sha256 and size (git-ignored). Later stages check the file against it, so a
corruption of the local file is still caught.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

SUMS_NAME = "SHA256SUMS"
LOCAL_DIR = ".local"


class ManifestError(ValueError):
    """A manifest that cannot be read; the message names the file and line."""


def file_sha256(path: str | Path) -> str:
    """sha256 of a file's bytes, hex."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, then rename it over ``path``."""
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)


def atomic_to_netcdf(ds, path: Path, encoding: dict) -> None:
    """Write ``ds`` (an xarray.Dataset) as NetCDF-4 to a temporary file beside ``path``,
    then rename it over ``path``; a failed write leaves neither a partial file nor ``path``
    changed."""
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4", encoding=encoding)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def read_sums(path: str | Path) -> dict[str, str]:
    """Relative path -> sha256 of a ``sha256sum`` manifest."""
    path = Path(path)
    sums = {}
    for number, line in enumerate(path.read_text().splitlines(), 1):
        parts = line.split(maxsplit=1)
        if len(parts) != 2 or len(parts[0]) != 64:
            raise ManifestError(f"{path}:{number}: not a `sha256sum` line: {line!r}")
        sums[parts[1].strip().lstrip("*")] = parts[0]
    return sums


def write_sums(folder: str | Path, files: list[str | Path]) -> Path:
    """Write ``folder/SHA256SUMS`` for ``files`` (sorted, relative to ``folder``)."""
    folder = Path(folder).resolve()
    rel = sorted(Path(f).resolve().relative_to(folder).as_posix() for f in files)
    text = "".join(f"{file_sha256(folder / r)}  {r}\n" for r in rel)
    atomic_write_text(folder / SUMS_NAME, text)
    return folder / SUMS_NAME


def load_sums(folder: str | Path) -> tuple[dict[str, str], list[str]]:
    """``folder/SHA256SUMS`` as (sums, []), or ({}, [the problem]) when it is missing or bad."""
    manifest = Path(folder) / SUMS_NAME
    if not manifest.is_file():
        return {}, [f"{manifest}: checksum manifest not found"]
    try:
        return read_sums(manifest), []
    except ManifestError as exc:
        return {}, [str(exc)]


def check_sums(folder: str | Path) -> list[str]:
    """Problems (one message per file, naming it) of the files listed in ``folder/SHA256SUMS``."""
    folder = Path(folder)
    sums, problems = load_sums(folder)
    for rel, digest in sums.items():
        path = folder / rel
        if not path.is_file():
            problems.append(f"{path}: missing")
        elif file_sha256(path) != digest:
            problems.append(f"{path}: wrong checksum (expected {digest[:12]}...)")
    return problems


def local_record_path(path: str | Path) -> Path:
    """Where the local record of ``path`` lives: ``<folder>/.local/<name>.json``."""
    path = Path(path)
    return path.parent / LOCAL_DIR / f"{path.name}.json"


def write_local_record(path: str | Path, **extra: object) -> Path:
    """Record ``path``'s sha256 and size (plus ``extra`` JSON-able facts) as written here."""
    path = Path(path)
    record = {"file": path.name, "sha256": file_sha256(path), "bytes": path.stat().st_size}
    record.update(extra)
    target = local_record_path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(target, json.dumps(record, indent=1) + "\n")
    return target


def read_local_record(path: str | Path) -> dict | None:
    """The local record of ``path``, or None; ManifestError naming a record that is not JSON."""
    record_path = local_record_path(path)
    if not record_path.is_file():
        return None
    try:
        record = json.loads(record_path.read_text())
    except json.JSONDecodeError as exc:
        raise ManifestError(f"{record_path}: not a local record ({exc})") from exc
    if not isinstance(record, dict) or len(str(record.get("sha256", ""))) != 64:
        raise ManifestError(f"{record_path}: local record without a sha256")
    return record
