"""Checksum manifests in ``sha256sum -c`` format (:mod:`windswarm.integrity`).

Shared by the wind files (``wind_data/SHA256SUMS``) and the shipped checkpoints
(``checkpoints/SHA256SUMS``); paths in a manifest are relative to its folder.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

SUMS_NAME = "SHA256SUMS"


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
