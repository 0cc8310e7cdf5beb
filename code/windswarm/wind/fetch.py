"""Fetching a wind release instead of regenerating it (:mod:`windswarm.wind.fetch`)
=================================================================================

A release of the wind dataset is a folder served over HTTP(S): ``wind_000.nc`` ...,
``index.csv``, ``fingerprints.nc4`` and ``SHA256SUMS`` (and the same files in one tar
archive built by :func:`pack`). :func:`fetch` makes any folder a self-contained copy:

1. the manifest: the committed ``SHA256SUMS`` of ``dest`` (a clone), a trusted copy given
   as ``manifest``, or else the server's, accepted only when its sha256 is
   :data:`~windswarm.wind.release.RELEASE_SUMS_SHA256` (the registry's root hash);
2. the records it pins, ``index.csv`` and ``fingerprints.nc4``, each checked;
3. the wind files asked for (all, ``ids`` or one ``split`` of the index), each checked
   against the manifest before it takes its final name.

So ``verify DEST`` (or ``verify DEST --present`` for a subset) and
``open_dataset(DEST, split=...)`` work there. Every download streams into a part file
``.NAME.tmp.part`` beside its final name (git-ignored); an interrupted transfer is resumed
from it with an HTTP ``Range`` request, on the next attempt or the next run. A download
whose sha256 differs is refused, named and not kept, and an HTML page served with status
200 in place of a file (a login or error page) is named as such. A file already there
with the right sha256 is not downloaded again.

The canonical release is not published yet
(:data:`~windswarm.wind.release.CANONICAL_URL` is ``None``): pass ``--url`` (or set
``wind.url`` in the profile) to fetch from a mirror.

.. autosummary::

   fetch
   pack
   FetchError
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import signal
import sys
import tarfile
import threading
import time
from pathlib import Path

from windswarm.integrity import SUMS_NAME, atomic_write_text, file_sha256, read_sums
from windswarm.wind.release import CANONICAL_URL, RELEASE_SUMS_SHA256

log = logging.getLogger(__name__)

PART_SUFFIX = ".tmp.part"  # git-ignored by ``*.tmp*``
CHUNK = 1 << 16  # bytes per read: a broken transfer loses at most this much of its part
RECORDS = ("index.csv", "fingerprints.nc4")  # pinned by SHA256SUMS, fetched with the files
RELEASE_EXTRAS = ("index.csv", SUMS_NAME, "README.md")  # packed beside the wind files
OPTIONAL_EXTRAS = ("statistics.csv",)  # packed when present (windswarm wind-stats)
HDF5_MAGIC = b"\x89HDF\r\n\x1a\n"  # first bytes of a netCDF-4 file


class FetchError(RuntimeError):
    """A download that could not be completed or verified; the message names the file."""


def part_path(dest: Path) -> Path:
    """Where the interrupted download of ``dest`` is kept for resuming."""
    return dest.with_name(f".{dest.name}{PART_SUFFIX}")


class Transfer:
    """One file's download into its part file, resumed with HTTP Range requests.

    Parameters
    ----------
    source : str
        URL of the file.
    target : Path
        Its final name; the bytes go to :func:`part_path` of it until they are checked.
    timeout : float
        Seconds without data before the connection counts as broken.
    """

    def __init__(self, source: str, target: Path, timeout: float = 60.0) -> None:
        self.source, self.target, self.timeout = source, Path(target), timeout
        self.part = part_path(self.target)
        self.resumed_from = 0  # bytes already there when the last attempt started
        self.transferred = 0  # bytes received over all attempts
        self.content_type = ""

    def attempt(self) -> None:
        """One request: append to the part file (or start it over if Range is ignored)."""
        import requests

        have = self.part.stat().st_size if self.part.is_file() else 0
        headers = {"Range": f"bytes={have}-"} if have else {}
        with requests.get(
            self.source, headers=headers, stream=True, timeout=self.timeout
        ) as response:
            self.content_type = response.headers.get("Content-Type", "")
            if have and response.status_code == 416:  # the part is already complete
                return
            response.raise_for_status()
            if have and response.status_code != 206:  # server ignored Range: start over
                have = 0
            self.resumed_from = have
            with open(self.part, "ab" if have else "wb") as f:
                for block in response.iter_content(CHUNK):
                    f.write(block)
                    self.transferred += len(block)
                f.flush()
                os.fsync(f.fileno())

    def run(self, retries: int) -> None:
        """:meth:`attempt`, resumed up to ``retries`` more times after a broken transfer."""
        import requests

        for attempt in range(retries + 1):
            try:
                self.attempt()
                return
            except requests.HTTPError as exc:
                raise FetchError(f"{self.target}: {self.source} answered {exc}") from exc
            except requests.RequestException as exc:
                have = self.part.stat().st_size if self.part.is_file() else 0
                if attempt == retries:
                    raise FetchError(
                        f"{self.target}: transfer from {self.source} broken after "
                        f"{retries + 1} attempt(s) ({exc.__class__.__name__}); {have} bytes "
                        f"kept in {self.part}, run fetch again to resume"
                    ) from exc
                log.warning(
                    "%s: transfer broken at %d bytes (%s); resuming (attempt %d of %d)",
                    self.target.name, have, exc.__class__.__name__, attempt + 2, retries + 1,
                )  # fmt: skip

    def accept(self, digest: str) -> None:
        """Give the part its final name if its sha256 is ``digest``; else delete it and say why."""
        got = file_sha256(self.part)
        if got == digest:
            os.replace(self.part, self.target)
            return
        size = self.part.stat().st_size
        with open(self.part, "rb") as f:
            head = f.read(512)
        self.part.unlink()
        looks_html = b"<html" in head.lower() or head.lstrip()[:2] in (b"<!", b"<h", b"<H")
        if "html" in self.content_type.lower() or looks_html:
            why = (
                f"{self.source} answered with {size} bytes of HTML (Content-Type "
                f"{self.content_type or 'not given'}), not the file: a login, error or index "
                "page? check that the URL is a release folder"
            )
        elif self.target.suffix in (".nc", ".nc4") and not head.startswith(HDF5_MAGIC):
            why = f"the {size} bytes from {self.source} are not a netCDF-4 (HDF5) file"
        else:
            why = (
                f"sha256 of the {size} bytes downloaded from {self.source} differs from "
                f"{digest[:16]}... in the manifest (corrupted at the source or in transit)"
            )
        raise FetchError(f"{self.target}: refused, {why}; nothing was kept")


def download(source: str, target: Path, digest: str, retries: int, timeout: float) -> Transfer:
    """``source`` to ``target`` unless it is already there with sha256 ``digest``."""
    transfer = Transfer(source, target, timeout)
    if target.is_file() and file_sha256(target) == digest:
        return transfer
    transfer.run(retries)
    transfer.accept(digest)
    return transfer


def manifest_entries(manifest: Path, ids: list[int] | None = None) -> dict[str, str]:
    """``wind_XXX.nc`` name -> sha256 of the committed ``manifest`` (only ``ids`` if given)."""
    if not manifest.is_file():
        raise FetchError(f"{manifest}: checksum manifest not found (the committed SHA256SUMS)")
    return _wind_entries(read_sums(manifest), manifest, ids)


def _wind_entries(sums: dict[str, str], where: Path, ids: list[int] | None) -> dict[str, str]:
    wind = {n: d for n, d in sums.items() if n.startswith("wind_") and n.endswith(".nc")}
    if ids is None:
        return dict(sorted(wind.items()))
    wanted = {f"wind_{i:03d}.nc": i for i in ids}
    unknown = sorted(i for name, i in wanted.items() if name not in wind)
    if unknown:
        raise FetchError(f"{where}: no field with id(s) {unknown} in the manifest")
    return {name: wind[name] for name in sorted(wanted)}


def _base_url(url: str | None) -> str:
    base = url or CANONICAL_URL
    if not base:
        raise FetchError(
            "the canonical wind release is not published yet: pass --url (or set wind.url) "
            "to a folder that serves wind_XXX.nc files"
        )
    return base.rstrip("/")


def _trusted_sums(base, dest: Path, manifest, sums_sha256, retries, timeout) -> dict[str, str]:
    """Step 1: the manifest everything is checked against, written into ``dest``."""
    target = dest / SUMS_NAME
    if manifest is not None:  # a trusted copy (the committed one of a clone)
        manifest = Path(manifest)
        if not manifest.is_file():
            raise FetchError(f"{manifest}: checksum manifest not found")
        if not target.is_file():
            atomic_write_text(target, manifest.read_text())
        elif file_sha256(target) != file_sha256(manifest):  # never rewrite a reference
            raise FetchError(
                f"{target}: differs from --manifest {manifest}; nothing was changed (fetch "
                "into another folder, or drop --manifest to use the one there)"
            )
    elif not target.is_file():  # a mirror's manifest, trusted through the pinned root hash
        root = sums_sha256 or RELEASE_SUMS_SHA256
        download(f"{base}/{SUMS_NAME}", target, root, retries, timeout)
    return read_sums(target)


def _select(dest: Path, sums: dict[str, str], ids, split) -> dict[str, str]:
    """Step 3: the wind files asked for: all, ``ids``, or one ``split`` of the index."""
    if split is not None:
        from windswarm.wind.dataset import WindFileError, split_ids

        try:
            in_split = split_ids(dest, split)
        except WindFileError as exc:
            raise FetchError(str(exc)) from exc
        ids = [i for i in in_split if ids is None or i in ids]
    return _wind_entries(sums, dest / SUMS_NAME, ids)


def fetch(
    url: str | None,
    dest: str | Path = "wind_data",
    ids: list[int] | None = None,
    manifest: str | Path | None = None,
    retries: int = 3,
    timeout: float = 60.0,
    split: str | None = None,
    sums_sha256: str | None = None,
) -> list[Path]:
    """Download a release's manifests and wind files from ``url`` into ``dest``, checked.

    Parameters
    ----------
    url : str or None
        Base URL of the release folder (``{url}/wind_003.nc``); ``None`` uses
        :data:`~windswarm.wind.release.CANONICAL_URL`, which is not published yet.
    dest : str or Path
        Where the files go (default ``wind_data``); any folder, created if needed.
    ids : list of int, optional
        Field ids to fetch (default: every file of the manifest).
    manifest : str or Path, optional
        A trusted checksum manifest (default ``dest/SHA256SUMS`` when there, else the
        server's, checked against ``sums_sha256``); copied into ``dest``.
    retries : int
        Further attempts per file after an interrupted transfer, each resuming it.
    timeout : float
        Seconds without data before a connection counts as broken.
    split : {"train", "test"}, optional
        Only the fields of this split of the release's index (with ``ids``: both).
    sums_sha256 : str, optional
        sha256 the server's ``SHA256SUMS`` must have (default: the release's,
        :data:`~windswarm.wind.release.RELEASE_SUMS_SHA256`).

    Returns
    -------
    list of Path
        The verified wind files, in id order.

    Raises
    ------
    FetchError
        Naming the file: a sha256 that differs from the manifest or an HTML page in place
        of a file (the download is deleted), a transfer still broken after ``retries``
        resumptions (the part file is kept for the next run), or an HTTP error.
    """
    base, dest = _base_url(url), Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    sums = _trusted_sums(base, dest, manifest, sums_sha256, retries, timeout)
    for name in RECORDS:  # step 2: the index and fingerprints the manifest pins
        if name in sums:
            download(f"{base}/{name}", dest / name, sums[name], retries, timeout)
    entries = _select(dest, sums, ids, split)
    done, started, fetched_bytes = [], time.perf_counter(), 0
    for number, (name, digest) in enumerate(entries.items(), 1):  # step 3: the files
        file_start, had = time.perf_counter(), (dest / name).is_file()
        transfer = download(f"{base}/{name}", dest / name, digest, retries, timeout)
        fetched_bytes += transfer.transferred
        elapsed = time.perf_counter() - started
        how = "already there" if had and not transfer.transferred else "fetched"
        if transfer.resumed_from:
            how += f", resumed at byte {transfer.resumed_from}"
        rate = f", {fetched_bytes / 1e6 / max(elapsed, 1e-9):.1f} MB/s" if fetched_bytes else ""
        eta = elapsed / number * (len(entries) - number)
        log.info("%s: %.1f MB %s and verified in %.2f s (%d/%d files%s, ETA %.0f s)", name,
                 (dest / name).stat().st_size / 1e6, how, time.perf_counter() - file_start,
                 number, len(entries), rate, eta)  # fmt: skip
        done.append(dest / name)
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
        The tar file and its ``sha256sum``-format manifest; ``out_dir/.zenodo.json`` holds
        the upload's metadata (:func:`windswarm.wind.release.upload_metadata`).

    Raises
    ------
    FetchError
        Naming a listed file that is missing or whose sha256 differs from the manifest,
        or a missing ``index.csv`` / data card.
    """
    from windswarm.wind.release import DATASET_VERSION, upload_metadata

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
    # the repository upload's metadata (title, creators, licence, version), beside it
    atomic_write_text(out_dir / ".zenodo.json", json.dumps(upload_metadata(), indent=1) + "\n")
    return archive, manifest


@contextlib.contextmanager
def terminate_as_exit():
    """Within the block, SIGTERM raises SystemExit(143), so ``finally`` clauses remove
    temporary files (a part file is kept on purpose: git-ignored, resumed by the next run).

    The exit status is 143 wherever the signal lands: Python may wrap the handler's
    SystemExit in another error (a RuntimeError when it lands in a class body's
    ``__set_name__``, as during an import), and that error is turned back into the exit.
    The previous handler is restored afterwards; outside the main thread (where Python
    cannot set handlers) nothing changes.
    """
    received: list[int] = []

    def _exit(signum, frame):
        received.append(signum)
        raise SystemExit(128 + signum)

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _exit)
    try:
        yield
    except Exception as exc:
        if received:
            raise SystemExit(128 + received[0]) from exc
        raise
    finally:
        signal.signal(signal.SIGTERM, previous)


def _logging() -> None:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")


def fetch_command(argv: list[str]) -> int:
    """``windswarm fetch``: download wind files and check them against the committed manifest."""
    import argparse

    from windswarm.cli import command_help

    parser = argparse.ArgumentParser(**command_help("fetch"))
    parser.add_argument("--ids", type=int, nargs="+", help="field ids (default: all listed)")
    parser.add_argument("--split", choices=["train", "test"], help="only this split")
    parser.add_argument("--sums-sha256", help="sha256 the server's SHA256SUMS must have "
                        "(default: the release's)")  # fmt: skip
    parser.add_argument("--url", help="base URL of the release folder (default: wind.url)")
    parser.add_argument("--dest", type=Path, help="destination folder (default: wind_dir)")
    parser.add_argument("--manifest", type=Path,
                        help="trusted checksum manifest (default: DEST/SHA256SUMS, else "
                             "the server's, checked against the release's sha256)")  # fmt: skip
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
        with terminate_as_exit():
            files = fetch(url, dest, ids=args.ids, manifest=args.manifest, retries=args.retries,
                          timeout=args.timeout, split=args.split,
                          sums_sha256=args.sums_sha256)  # fmt: skip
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
