"""Fetching the canonical wind files instead of regenerating them (:mod:`windswarm.wind.fetch`)
============================================================================================

A release of the wind dataset is a folder of files served over HTTP(S) (``wind_000.nc``
... plus ``index.csv``, ``SHA256SUMS`` and the data card) and the same files in one tar
archive built by :func:`pack`. :func:`fetch` downloads the wind files one by one with
pooch (the checksummed downloader of scipy's and xarray's tutorial data) and checks each
against the *committed* manifest ``wind_data/SHA256SUMS`` (never against one that comes
with the download):

- a file whose sha256 differs is refused, named, and not kept (the files already
  fetched stay);
- an interrupted transfer is kept as ``.wind_XXX.nc.tmp.part`` beside the destination
  and resumed with an HTTP ``Range`` request on the next try or the next run;
- a file already there with the right sha256 is not downloaded again.

The canonical release is not published yet (:data:`CANONICAL_URL` is ``None``): pass
``--url`` (or set ``wind.url`` in the profile) to fetch from a mirror of your own.

.. autosummary::

   fetch
   pack
   FetchError
"""

from __future__ import annotations

import logging
import os
import sys
import tarfile
import time
from pathlib import Path

from windswarm.integrity import SUMS_NAME, atomic_write_text, file_sha256, read_sums

log = logging.getLogger(__name__)

CANONICAL_URL: str | None = None
"""Base URL of the published canonical release; ``None``: not published yet."""
PART_SUFFIX = ".tmp.part"  # git-ignored by ``*.tmp*``
CHUNK = 1 << 16  # bytes per read: a broken transfer loses at most this much of its part
RELEASE_EXTRAS = ("index.csv", SUMS_NAME, "README.md")  # packed beside the wind files
OPTIONAL_EXTRAS = ("statistics.csv",)  # packed when present (windswarm wind-stats)


class FetchError(RuntimeError):
    """A download that could not be completed or verified; the message names the file."""


def part_path(dest: Path) -> Path:
    """Where the interrupted download of ``dest`` is kept for resuming."""
    return dest.with_name(f".{dest.name}{PART_SUFFIX}")


class ResumingDownloader:
    """A pooch downloader that resumes an interrupted transfer with an HTTP Range request.

    pooch hands it a temporary ``output_file`` that it checks against the known hash and
    deletes on failure. The bytes are streamed into the persistent part file
    :func:`part_path` of ``dest`` instead, and moved to ``output_file`` only once the
    transfer is complete, so an interrupted transfer survives for the next attempt.

    Parameters
    ----------
    dest : Path
        The final file (whose part file is resumed).
    timeout : float
        Seconds without data before the connection counts as broken.
    """

    def __init__(self, dest: Path, timeout: float = 60.0) -> None:
        self.dest, self.timeout = Path(dest), timeout
        self.resumed_from = 0  # bytes already there when the last attempt started
        self.transferred = 0  # bytes received over all attempts

    def __call__(self, url: str, output_file, pooch=None, check_only: bool = False) -> bool:
        import requests

        if check_only:  # pooch asks whether the URL exists
            return requests.head(url, timeout=self.timeout, allow_redirects=True).ok
        part = part_path(self.dest)
        have = part.stat().st_size if part.is_file() else 0
        headers = {"Range": f"bytes={have}-"} if have else {}
        with requests.get(url, headers=headers, stream=True, timeout=self.timeout) as response:
            if have and response.status_code == 416:  # the part is already complete
                response.close()
            else:
                response.raise_for_status()
                if have and response.status_code != 206:  # server ignored Range: start over
                    have = 0
                self.resumed_from = have
                with open(part, "ab" if have else "wb") as f:
                    for block in response.iter_content(CHUNK):
                        f.write(block)
                        self.transferred += len(block)
                    f.flush()
                    os.fsync(f.fileno())
        os.replace(part, output_file)
        return True


def manifest_entries(manifest: Path, ids: list[int] | None = None) -> dict[str, str]:
    """``wind_XXX.nc`` name -> sha256 of the committed ``manifest`` (only ``ids`` if given)."""
    if not manifest.is_file():
        raise FetchError(f"{manifest}: checksum manifest not found (the committed SHA256SUMS)")
    sums = {name: digest for name, digest in read_sums(manifest).items()
            if name.startswith("wind_") and name.endswith(".nc")}  # fmt: skip
    if ids is None:
        return dict(sorted(sums.items()))
    wanted = {f"wind_{i:03d}.nc": i for i in ids}
    unknown = sorted(i for name, i in wanted.items() if name not in sums)
    if unknown:
        raise FetchError(f"{manifest}: no field with id(s) {unknown} in the manifest")
    return {name: sums[name] for name in sorted(wanted)}


def fetch(
    url: str | None,
    dest: str | Path = "wind_data",
    ids: list[int] | None = None,
    manifest: str | Path | None = None,
    retries: int = 3,
    timeout: float = 60.0,
) -> list[Path]:
    """Download wind files from a release at ``url`` and check them against ``manifest``.

    Parameters
    ----------
    url : str or None
        Base URL of the release folder (``{url}/wind_003.nc``); ``None`` uses
        :data:`CANONICAL_URL`, which is not published yet.
    dest : str or Path
        Where the files go (default ``wind_data``).
    ids : list of int, optional
        Field ids to fetch (default: every file of the manifest).
    manifest : str or Path, optional
        The committed checksum manifest (default ``dest/SHA256SUMS``).
    retries : int
        Further attempts per file after an interrupted transfer, each resuming it.
    timeout : float
        Seconds without data before a connection counts as broken.

    Returns
    -------
    list of Path
        The verified files, in id order.

    Raises
    ------
    FetchError
        Naming the file: a sha256 that differs from the manifest (the download is
        deleted), a transfer still broken after ``retries`` resumptions (the partial
        file is kept for the next run), or an HTTP error.
    """
    import pooch
    import requests

    base = url or CANONICAL_URL
    if not base:
        raise FetchError(
            "the canonical wind release is not published yet: pass --url (or set wind.url) "
            "to a folder that serves wind_XXX.nc files"
        )
    dest = Path(dest)
    entries = manifest_entries(Path(manifest) if manifest else dest / SUMS_NAME, ids)
    dest.mkdir(parents=True, exist_ok=True)
    pooch.get_logger().setLevel(logging.WARNING)  # our own lines say what was fetched
    done, started, fetched_bytes = [], time.perf_counter(), 0
    for number, (name, digest) in enumerate(entries.items(), 1):
        target = dest / name
        source = f"{base.rstrip('/')}/{name}"
        downloader = ResumingDownloader(target, timeout=timeout)
        file_start = time.perf_counter()
        had = target.is_file()
        for attempt in range(retries + 1):
            try:
                pooch.retrieve(source, known_hash=f"sha256:{digest}", fname=name, path=dest,
                               downloader=downloader, progressbar=False)  # fmt: skip
                break
            except ValueError as exc:  # pooch: the downloaded file's hash differs
                part_path(target).unlink(missing_ok=True)
                raise FetchError(
                    f"{target}: refused, sha256 of the download from {source} differs from "
                    f"{digest[:16]}... in the manifest (corrupted at the source or in transit;"
                    " nothing was kept)"
                ) from exc
            except requests.HTTPError as exc:
                raise FetchError(f"{target}: {source} answered {exc}") from exc
            except requests.RequestException as exc:
                part = part_path(target)
                have = part.stat().st_size if part.is_file() else 0
                if attempt == retries:
                    raise FetchError(
                        f"{target}: transfer from {source} broken after {retries + 1} "
                        f"attempt(s) ({exc.__class__.__name__}); {have} bytes kept in {part}, "
                        "run fetch again to resume"
                    ) from exc
                log.warning(
                    "%s: transfer broken at %d bytes (%s); resuming (attempt %d of %d)",
                    name, have, exc.__class__.__name__, attempt + 2, retries + 1,
                )  # fmt: skip
        size = target.stat().st_size
        seconds = time.perf_counter() - file_start
        fetched_bytes += downloader.transferred
        elapsed = time.perf_counter() - started
        eta = elapsed / number * (len(entries) - number)
        how = "already there" if had and not downloader.transferred else "fetched"
        if downloader.resumed_from:
            how += f", resumed at byte {downloader.resumed_from}"
        rate = f", {fetched_bytes / 1e6 / max(elapsed, 1e-9):.1f} MB/s" if fetched_bytes else ""
        log.info("%s: %.1f MB %s and verified in %.2f s (%d/%d files%s, ETA %.0f s)",
                 name, size / 1e6, how, seconds, number, len(entries), rate, eta)  # fmt: skip
        done.append(target)
    return done


def pack(data_dir: str | Path, out_dir: str | Path, name: str | None = None) -> tuple[Path, Path]:
    """Build the release archive of ``data_dir`` and its manifest, for maintainers to publish.

    Every file listed in ``data_dir/SHA256SUMS`` (the wind files and any other record it
    lists) is checked against it first; the archive holds them with ``index.csv``,
    ``SHA256SUMS``, the data card ``README.md`` and ``statistics.csv`` (when there) under
    one folder, with fixed owners,
    modes and times, so the same files give the same archive bytes.

    Parameters
    ----------
    data_dir : str or Path
        The dataset folder (``wind_data``).
    out_dir : str or Path
        Where ``{name}.tar`` and ``{name}.tar.sha256`` are written (atomically).
    name : str, optional
        Archive name (default ``windswarm-wind-v{release}``).

    Returns
    -------
    archive, manifest : Path
        The tar file and its ``sha256sum``-format manifest.

    Raises
    ------
    FetchError
        Naming a listed file that is missing or whose sha256 differs from the manifest,
        or a missing ``index.csv`` / data card.
    """
    from windswarm.wind.release import DATASET_VERSION

    data_dir, out_dir = Path(data_dir), Path(out_dir)
    name = name or f"windswarm-wind-v{DATASET_VERSION}"
    if not manifest_entries(data_dir / SUMS_NAME):
        raise FetchError(f"{data_dir / SUMS_NAME}: lists no wind file")
    entries = dict(sorted(read_sums(data_dir / SUMS_NAME).items()))  # wind files and the rest
    extras = [e for e in RELEASE_EXTRAS if e not in entries]
    optional = [e for e in OPTIONAL_EXTRAS if e not in entries and (data_dir / e).is_file()]
    problems = []
    for number, (file_name, digest) in enumerate(entries.items(), 1):
        path = data_dir / file_name
        if not path.is_file():
            problems.append(f"{path}: missing")
        elif file_sha256(path) != digest:
            problems.append(f"{path}: sha256 differs from {data_dir / SUMS_NAME}")
        if number % 10 == 0:
            log.info("checked %d/%d files", number, len(entries))
    for extra in extras:
        if not (data_dir / extra).is_file():
            problems.append(f"{data_dir / extra}: missing")
    if problems:
        raise FetchError("pack refused:\n  " + "\n  ".join(problems))

    out_dir.mkdir(parents=True, exist_ok=True)
    archive = out_dir / f"{name}.tar"
    tmp = archive.with_name(f".{archive.name}.tmp{os.getpid()}")
    try:
        with tarfile.open(tmp, "w", format=tarfile.PAX_FORMAT) as tar:
            for file_name in (*extras, *optional, *entries):
                info = tar.gettarinfo(str(data_dir / file_name), arcname=f"{name}/{file_name}")
                info.mtime, info.mode = 0, 0o644
                info.uid = info.gid = 0
                info.uname = info.gname = ""
                with open(data_dir / file_name, "rb") as f:
                    tar.addfile(info, f)
        os.replace(tmp, archive)
    finally:
        tmp.unlink(missing_ok=True)
    manifest = archive.with_name(f"{archive.name}.sha256")
    atomic_write_text(manifest, f"{file_sha256(archive)}  {archive.name}\n")
    return archive, manifest


def _logging() -> None:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")


def fetch_command(argv: list[str]) -> int:
    """``windswarm fetch``: download wind files and check them against the committed manifest."""
    import argparse

    from windswarm.cli import command_help

    parser = argparse.ArgumentParser(**command_help("fetch"))
    parser.add_argument("--ids", type=int, nargs="+", help="field ids (default: all listed)")
    parser.add_argument("--url", help="base URL of the release folder (default: wind.url)")
    parser.add_argument("--dest", type=Path, help="destination folder (default: wind_dir)")
    parser.add_argument("--manifest", type=Path,
                        help="committed checksum manifest (default: DEST/SHA256SUMS)")  # fmt: skip
    parser.add_argument("--config", help="profile YAML whose wind.url and wind_dir are used")
    parser.add_argument("--retries", type=int, default=3,
                        help="resumptions of a broken transfer per file (default 3)")  # fmt: skip
    parser.add_argument("--timeout", type=float, default=60.0,
                        help="seconds without data before a transfer counts as broken")  # fmt: skip
    args = parser.parse_args(argv)
    _logging()
    url, dest = args.url, args.dest
    if args.config:
        from windswarm.config import load_config

        config = load_config(args.config)
        url = url or config["wind"].get("url") or None
        dest = dest or Path(config["wind_dir"])
    dest = dest or Path("wind_data")
    try:
        files = fetch(url, dest, ids=args.ids, manifest=args.manifest, retries=args.retries,
                      timeout=args.timeout)  # fmt: skip
    except FetchError as exc:
        print(f"fetch: {exc}", file=sys.stderr)
        return 1
    print(f"fetch: {len(files)} file(s) in {dest} match the manifest")
    return 0


def pack_command(argv: list[str]) -> int:
    """``windswarm pack``: the release archive and its manifest, for maintainers."""
    import argparse

    from windswarm.cli import command_help

    parser = argparse.ArgumentParser(**command_help("pack"))
    parser.add_argument("data_dir", nargs="?", type=Path, default=Path("wind_data"))
    parser.add_argument("--out", type=Path, default=Path("dist"), help="output folder")
    parser.add_argument("--name", help="archive name (default windswarm-wind-v<release>)")
    args = parser.parse_args(argv)
    _logging()
    try:
        archive, manifest = pack(args.data_dir, args.out, name=args.name)
    except FetchError as exc:
        print(f"pack: {exc}", file=sys.stderr)
        return 1
    print(f"pack: wrote {archive} ({archive.stat().st_size / 1e6:.1f} MB) and {manifest}")
    return 0
