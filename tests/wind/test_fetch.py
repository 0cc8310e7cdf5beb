"""Fetching wind files from a real local HTTP server: verified, resumed, corruption refused."""

from __future__ import annotations

import shutil
import socket
import subprocess
import sys
import tarfile
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest
import yaml

from windswarm.cli import main as cli
from windswarm.config import PROJECT_ROOT
from windswarm.integrity import file_sha256, read_sums
from windswarm.wind.fetch import FetchError, fetch, pack, part_path
from windswarm.wind.verify import verify_wind


class Release:
    """What the server serves and does: files, faults, and a log of the requests."""

    def __init__(self, folder: Path) -> None:
        self.files = {p.name: p.read_bytes() for p in folder.glob("wind_*.nc")}
        self.corrupt: set[str] = set()  # served with one byte flipped
        self.cut: dict[str, int] = {}  # name -> bytes sent before the connection drops (once)
        self.requests: list[tuple[str, str | None]] = []  # (name, Range header)


def _handler(release: Release):
    class Handler(BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.1"

        def log_message(self, *args):  # keep pytest output clean
            pass

        def do_HEAD(self):
            self.do_GET(body=False)

        def do_GET(self, body=True):
            name = self.path.rsplit("/", 1)[-1]
            release.requests.append((name, self.headers.get("Range")))
            data = release.files.get(name)
            if data is None:
                self.send_error(404)
                return
            if name in release.corrupt:
                data = data[:1000] + bytes([data[1000] ^ 0xFF]) + data[1001:]
            start = 0
            if self.headers.get("Range"):
                start = int(self.headers["Range"].split("=")[1].split("-")[0])
                self.send_response(206)
                self.send_header("Content-Range", f"bytes {start}-{len(data) - 1}/{len(data)}")
            else:
                self.send_response(200)
            self.send_header("Content-Length", str(len(data) - start))
            self.send_header("Accept-Ranges", "bytes")
            self.end_headers()
            if not body:
                return
            cut = release.cut.pop(name, None)
            if cut is not None:  # the connection drops midway, as a flaky network does
                self.wfile.write(data[start:cut])
                self.wfile.flush()
                self.connection.shutdown(socket.SHUT_RDWR)
                self.close_connection = True
                return
            self.wfile.write(data[start:])

    return Handler


def _range_start(header: str | None) -> int:
    assert header and header.startswith("bytes=") and header.endswith("-"), header
    return int(header[6:-1])


@pytest.fixture
def server(small_wind_dir):
    release = Release(small_wind_dir)
    httpd = ThreadingHTTPServer(("127.0.0.1", 0), _handler(release))
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/release", release
    httpd.shutdown()
    httpd.server_close()


@pytest.fixture
def clone(small_wind_dir, tmp_path):
    """A data folder as in a clean clone: the committed manifests, no wind files."""
    return shutil.copytree(small_wind_dir, tmp_path / "wind", ignore=shutil.ignore_patterns("*.nc"))


def test_fetch_downloads_files_that_verify(server, clone):
    url, release = server
    files = fetch(url, clone)
    assert [f.name for f in files] == ["wind_000.nc", "wind_001.nc", "wind_002.nc"]
    assert verify_wind(clone).all_problems() == []
    # a second fetch finds the files in place and transfers nothing
    before = len([r for r in release.requests if r[0].endswith(".nc")])
    fetch(url, clone)
    assert len([r for r in release.requests if r[0].endswith(".nc")]) == before


def test_fetch_resumes_an_interrupted_transfer(server, clone):
    url, release = server
    size = len(release.files["wind_001.nc"])
    release.cut["wind_001.nc"] = size // 2
    fetch(url, clone, ids=[1], retries=1)
    assert file_sha256(clone / "wind_001.nc") == read_sums(clone / "SHA256SUMS")["wind_001.nc"]
    (first, none), (second, ranged) = [r for r in release.requests if r[0] == "wind_001.nc"]
    # the second request asks only for what the first did not deliver (whole blocks kept)
    assert none is None and 0 < _range_start(ranged) <= size // 2
    assert not part_path(clone / "wind_001.nc").exists()


def test_a_broken_run_keeps_its_part_and_the_next_run_resumes_it(server, clone, capsys):
    url, release = server
    size = len(release.files["wind_002.nc"])
    release.cut["wind_002.nc"] = size // 3
    args = ["fetch", "--ids", "2", "--url", url, "--dest", str(clone), "--retries", "0"]
    assert cli(args) == 1
    err = capsys.readouterr().err
    assert f"{clone / 'wind_002.nc'}: transfer from {url}/wind_002.nc broken" in err
    kept = part_path(clone / "wind_002.nc").stat().st_size
    assert 0 < kept <= size // 3
    assert f"{kept} bytes kept" in err and "run fetch again to resume" in err
    assert not (clone / "wind_002.nc").exists()
    assert cli(args) == 0
    assert ("wind_002.nc", f"bytes={kept}-") in release.requests
    assert verify_wind(clone, ids=[2]).all_problems() == []


def test_a_corrupted_file_is_refused_named_and_not_kept(server, clone, capsys):
    url, release = server
    release.corrupt.add("wind_001.nc")
    assert cli(["fetch", "--url", url, "--dest", str(clone)]) == 1
    err = capsys.readouterr().err
    size = len(release.files["wind_001.nc"])
    assert f"{clone / 'wind_001.nc'}: refused, sha256 of the {size} bytes downloaded from " in err
    assert f"from {url}/wind_001.nc differs" in err
    assert "nothing was kept" in err
    assert not (clone / "wind_001.nc").exists() and not part_path(clone / "wind_001.nc").exists()
    assert sorted(p.name for p in clone.glob("*.nc")) == ["wind_000.nc"]  # the good one stays
    assert not [p for p in clone.iterdir() if p.name.startswith((".", "tmp"))]
    assert verify_wind(clone, ids=[0]).all_problems() == []


def test_a_corrupted_local_file_is_replaced_by_the_verified_download(server, clone):
    url, _ = server
    fetch(url, clone, ids=[0])
    data = bytearray((clone / "wind_000.nc").read_bytes())
    data[500] ^= 0xFF
    (clone / "wind_000.nc").write_bytes(bytes(data))
    fetch(url, clone, ids=[0])
    assert verify_wind(clone, ids=[0]).all_problems() == []


def test_without_a_url_fetch_says_the_release_is_not_published(clone, capsys):
    assert cli(["fetch", "--dest", str(clone)]) == 1
    assert "the canonical wind release is not published yet" in capsys.readouterr().err


def test_an_id_outside_the_manifest_is_named(server, clone):
    url, _ = server
    with pytest.raises(FetchError, match=r"SHA256SUMS: no field with id\(s\) \[7\]"):
        fetch(url, clone, ids=[1, 7])


def test_pack_builds_a_reproducible_archive_and_refuses_a_corrupted_file(
    small_wind_dir, tmp_path, capsys
):
    data = shutil.copytree(small_wind_dir, tmp_path / "wind")
    shutil.copy(PROJECT_ROOT / "wind_data" / "README.md", data / "README.md")
    archive, manifest = pack(data, tmp_path / "dist", name="release")
    first = archive.read_bytes()
    assert manifest.read_text() == f"{file_sha256(archive)}  release.tar\n"
    with tarfile.open(archive) as tar:
        names = tar.getnames()
        expected = {"index.csv", "SHA256SUMS", "README.md", *read_sums(data / "SHA256SUMS")}
        assert sorted(names) == sorted(f"release/{n}" for n in expected)
        tar.extractall(tmp_path / "x", filter="data")
    assert verify_wind(tmp_path / "x" / "release").all_problems() == []
    pack(data, tmp_path / "dist", name="release")
    assert archive.read_bytes() == first  # same files, same bytes
    bad = bytearray((data / "wind_002.nc").read_bytes())
    bad[-100] ^= 0xFF
    (data / "wind_002.nc").write_bytes(bytes(bad))
    assert cli(["pack", str(data), "--out", str(tmp_path / "dist"), "--name", "release"]) == 1
    assert f"{data / 'wind_002.nc'}: sha256 differs" in capsys.readouterr().err
    assert archive.read_bytes() == first  # the published archive is untouched


def test_the_wind_stage_fetches_instead_of_generating(server, clone, tmp_path):
    url, release = server
    profile = yaml.safe_load((PROJECT_ROOT / "config" / "smoke.yaml").read_text())
    profile.update(wind_dir=str(clone), results_dir=str(tmp_path / "results"))
    profile["wind"].update(n_fields=3, n_test=1, source="fetch", url=url)
    path = tmp_path / "profile.yaml"
    path.write_text(yaml.safe_dump(profile))
    target = str(tmp_path / "results" / "verified" / "wind_001.ok")
    cmd = [sys.executable, "-m", "snakemake", "--cores", "1", "--snakefile",
           str(PROJECT_ROOT / "Snakefile"), "--directory", str(tmp_path),
           f"--configfile={path}", target]  # fmt: skip
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    log = out.stdout + out.stderr
    assert "rule fetch_wind" in log and "rule generate_wind" not in log
    assert "rule verify_wind_field" in log
    assert ("wind_001.nc", None) in release.requests
    assert verify_wind(clone, ids=[1]).all_problems() == []


def test_a_fetch_profile_without_url_or_manifest_is_refused(tmp_path):
    from windswarm.config import ConfigError
    from windswarm.wind.config import WindConfig

    with pytest.raises(ConfigError, match="wind.source: fetch needs wind.url"):
        WindConfig(source="fetch")
    with pytest.raises(ConfigError, match="wind.source: 'download' is neither"):
        WindConfig(source="download", url="http://127.0.0.1:1")
    # the workflow refuses fetch where there is no committed manifest to check against
    profile = yaml.safe_load((PROJECT_ROOT / "config" / "smoke.yaml").read_text())
    profile.update(wind_dir=str(tmp_path / "empty"), results_dir=str(tmp_path / "results"))
    profile["wind"].update(source="fetch", url="http://127.0.0.1:1")
    path = tmp_path / "profile.yaml"
    path.write_text(yaml.safe_dump(profile))
    cmd = [sys.executable, "-m", "snakemake", "-n", "--snakefile", str(PROJECT_ROOT / "Snakefile"),
           "--directory", str(tmp_path), f"--configfile={path}", "all"]  # fmt: skip
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert out.returncode != 0
    message = f"wind.source: fetch needs the committed {tmp_path / 'empty'}/index.csv"
    assert message in out.stdout + out.stderr
