"""Fixtures of the wind tests that need no simulator: synthetic fields written as real files.

The light reader's tests (``tests/wind/test_light_reader.py``) run in a venv with numpy,
xarray and netCDF4 only, so their fields come from a closed-form flow, not fluidsim: a few
Fourier modes of vorticity with moving phases, velocity and pressure derived spectrally,
written by the same ``write_field`` and indexed by the same ``write_index`` as real fields.
"""

from __future__ import annotations

import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np
import pytest

from windswarm.wind.config import WindConfig

SYNTHETIC = WindConfig(
    seed=3, n_fields=4, n_test=1, sim_grid=16, store_grid=16, spinup=1.0, window=2.0, margin=0.5
)


def synthetic_result(cfg: WindConfig, field_id: int):
    """A divergence-free field of a few moving Fourier modes (a FieldResult, float32)."""
    from windswarm.wind import spectral
    from windswarm.wind.generate import SOURCE_KEYS, FieldResult

    n, length = cfg.store_grid, cfg.domain_length
    rng = np.random.default_rng([cfg.seed, field_id])
    x = np.arange(n) * (length / n)
    xx, yy = np.meshgrid(x, x)
    time_s = np.round(np.arange(cfg.n_frames) * cfg.frame_period, 10)
    k = 2 * np.pi / length
    w = np.zeros((time_s.size, n, n))
    for _ in range(3):
        kx, ky = rng.integers(1, 4, size=2)
        amp, speed, phase = rng.normal(2.0, 0.5), rng.normal(0, 1), rng.uniform(0, 2 * np.pi)
        w += amp * np.sin(
            k * (kx * xx[None] + ky * yy[None]) + phase + speed * time_s[:, None, None]
        )
    u, v = spectral.velocity_from_vorticity(w, length)
    p = spectral.pressure_from_velocity(u, v, length, 1.184)
    speed = np.sqrt(u**2 + v**2)
    reynolds = 1.184 * speed.mean(axis=(-2, -1)) * length / 1.81e-5
    f32 = np.float32
    return FieldResult(
        field_id=field_id, seed=cfg.field_seed(field_id), time=time_s, u=u.astype(f32),
        v=v.astype(f32), p=p.astype(f32), vorticity=w.astype(f32),
        reynolds_number=reynolds.astype(f32), scale=1.0,
        params={k: v for k, v in cfg.__dict__.items() if k not in SOURCE_KEYS},
    )  # fmt: skip


def write_synthetic(data_dir: Path, cfg: WindConfig = SYNTHETIC) -> Path:
    """A wind folder of ``cfg.n_fields`` synthetic fields with index, fingerprints, sums."""
    from windswarm.wind.dataset import field_path, write_field, write_index

    paths = [
        write_field(synthetic_result(cfg, i), cfg, field_path(i, data_dir))
        for i in range(cfg.n_fields)
    ]
    write_index(paths, data_dir)
    return data_dir


@pytest.fixture(scope="session")
def synthetic_dir(tmp_path_factory) -> Path:
    """4 synthetic fields (16 x 16, 26 frames), 1 test field; never modify it (copy it)."""
    return write_synthetic(tmp_path_factory.mktemp("synthetic"))


class Mirror:
    """What a local HTTP mirror serves and how: files, an HTML page, a slow link."""

    def __init__(self, folder: Path) -> None:
        self.files = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
        self.html = False  # every wind file answered by a 200 HTML page
        self.bytes_per_s: float | None = None  # a slow link (for signals mid-transfer)
        self.requests: list[str] = []

    PAGE = b"<!DOCTYPE html><html><head><title>Sign in</title></head><body>Sign in</body></html>"


def _handler(mirror: Mirror):
    class Handler(BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.1"

        def log_message(self, *args):  # keep pytest output clean
            pass

        def do_GET(self):
            name = self.path.rsplit("/", 1)[-1]
            mirror.requests.append(name)
            data, kind = mirror.files.get(name), "application/octet-stream"
            if data is None:
                self.send_error(404)
                return
            if mirror.html and name.endswith(".nc"):
                data, kind = Mirror.PAGE, "text/html; charset=utf-8"
            start = 0
            if self.headers.get("Range") and not mirror.html:
                start = int(self.headers["Range"].split("=")[1].split("-")[0])
                self.send_response(206)
                self.send_header("Content-Range", f"bytes {start}-{len(data) - 1}/{len(data)}")
            else:
                self.send_response(200)
            self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(data) - start))
            self.end_headers()
            body = data[start:]
            if mirror.bytes_per_s is None:
                self.wfile.write(body)
                return
            for i in range(0, len(body), 1024):
                self.wfile.write(body[i : i + 1024])
                self.wfile.flush()
                time.sleep(1024 / mirror.bytes_per_s)

    return Handler


@pytest.fixture
def mirror(synthetic_dir):
    """A real HTTP server on 127.0.0.1 serving the synthetic release: (base URL, Mirror)."""
    state = Mirror(synthetic_dir)
    httpd = ThreadingHTTPServer(("127.0.0.1", 0), _handler(state))
    httpd.daemon_threads = True
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/v2", state
    httpd.shutdown()
    httpd.server_close()
