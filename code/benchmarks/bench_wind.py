"""Benchmark of the wind stage: simulation cost, dataset size and sampler throughput.

    python code/benchmarks/bench_wind.py [--config config/default.yaml] [--sim-seconds 5]
        [--only {all,sim,sampler,fetch}] [--fetch-from DIR]

Prints wall seconds per simulated second at the profile's grid, the projected time of
the whole dataset on 2 cores, its size on disk (measured on ``wind_dir`` when the files
are there, else projected from one short file) and sampler queries per second.
``--fetch-from DIR`` (with ``--only fetch``) serves the wind files of DIR (and its
``SHA256SUMS``) from a local HTTP server on 127.0.0.1, times ``windswarm fetch`` of all of
them into a temporary folder, a second fetch that finds them in place, and shows the
refusal of a file corrupted on the server.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import io
import os
import platform
import shutil
import tempfile
import threading
import time
from dataclasses import replace
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np
import torch

from windswarm.config import load_config, section
from windswarm.wind import WindBank, WindField
from windswarm.wind.config import WindConfig
from windswarm.wind.dataset import field_path, write_field
from windswarm.wind.generate import simulate_field


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} logical cores, torch threads {torch.get_num_threads()}"


class _Quiet(SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


def bench_fetch(folder: Path) -> None:
    """Time ``windswarm fetch`` of every wind file of ``folder`` from a local HTTP server."""
    from windswarm.cli import main as cli

    with tempfile.TemporaryDirectory() as tmp:
        served = Path(tmp) / "served"
        shutil.copytree(folder, served, ignore=shutil.ignore_patterns(".*"))
        handler = functools.partial(_Quiet, directory=str(served))
        httpd = ThreadingHTTPServer(("127.0.0.1", 0), handler)
        threading.Thread(target=httpd.serve_forever, daemon=True).start()
        url = f"http://127.0.0.1:{httpd.server_address[1]}"
        names = sorted(p.name for p in served.glob("wind_*.nc"))
        size = sum((served / n).stat().st_size for n in names)
        dest = Path(tmp) / "dest"
        dest.mkdir()
        manifest = str(folder / "SHA256SUMS")
        args = ["fetch", "--url", url, "--dest", str(dest), "--manifest", manifest]
        for label in ("fetch", "again (files in place)"):
            start = time.perf_counter()
            assert cli(args) == 0
            seconds = time.perf_counter() - start
            rate = size / 1e6 / seconds
            print(f"fetch from {url}, {label}: {len(names)} files, {size / 1e6:.1f} MB in "
                  f"{seconds:.2f} s ({rate:.1f} MB/s, incl. sha256 checks)")  # fmt: skip
        victim = served / names[len(names) // 2]
        data = bytearray(victim.read_bytes())
        data[len(data) // 2] ^= 0x01
        victim.write_bytes(bytes(data))
        (dest / victim.name).unlink()
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            code = cli(args)
        print(f"one byte flipped in the served {victim.name}: exit {code}")
        print(err.getvalue().strip())
        print(f"left in dest: {sorted(p.name for p in dest.glob('*.nc'))}")
        httpd.shutdown()
        httpd.server_close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--config", default="config/default.yaml")
    parser.add_argument("--sim-seconds", type=float, default=5.0)
    parser.add_argument("--only", choices=["all", "sim", "sampler", "fetch"], default="all")
    parser.add_argument("--fetch-from", type=Path, help="folder of wind files and SHA256SUMS")
    args = parser.parse_args()
    config = load_config(args.config)
    cfg = section(config, "wind", WindConfig)
    print(f"machine: {machine()}; load average {os.getloadavg()[0]:.1f}")
    if args.only == "fetch":
        if args.fetch_from is None:
            parser.error("--only fetch needs --fetch-from DIR")
        bench_fetch(args.fetch_from)
        return
    if args.only in ("all", "sim"):
        bench_simulation(args, config, cfg)
    if args.only in ("all", "sampler"):
        bench_sampler(cfg)


def bench_simulation(args, config, cfg) -> None:

    short = replace(cfg, spinup=1.0, window=args.sim_seconds - 1.0, margin=0.0, max_speed=1e3)
    result = simulate_field(short, 0)
    per_sim_second = result.wall_seconds / (short.spinup + short.window)
    sim_seconds = cfg.spinup + cfg.window + cfg.margin
    total = per_sim_second * sim_seconds * cfg.n_fields / 2
    print(f"simulation {cfg.sim_grid}^2 -> {cfg.store_grid}^2: "
          f"{per_sim_second:.3f} wall s per simulated s (1 core)")  # fmt: skip
    print(f"projected dataset: {cfg.n_fields} fields x {sim_seconds:.1f} s = "
          f"{total / 60:.1f} min on 2 cores (without similarity re-runs)")  # fmt: skip

    files = [field_path(i, config["wind_dir"]) for i in range(cfg.n_fields)]
    if all(f.is_file() for f in files):
        size = sum(f.stat().st_size for f in files)
        print(f"dataset on disk ({config['wind_dir']}): {size / 1e9:.2f} GB, measured")
    else:
        with tempfile.TemporaryDirectory() as tmp:
            path = write_field(result, short, Path(tmp) / "wind_000.nc")
            per_frame = path.stat().st_size / short.n_frames
        size = per_frame * cfg.n_frames * cfg.n_fields
        print(f"dataset on disk: {size / 1e9:.2f} GB, projected from a {short.n_frames}-frame file")


def bench_sampler(cfg) -> None:
    rng = np.random.default_rng(0)
    data = rng.standard_normal((cfg.n_frames, 3, cfg.store_grid, cfg.store_grid)).astype("f4")
    field = WindField(data, 0.0, cfg.frame_period, cfg.domain_length, cfg.domain_length)
    n = 100_000
    t = rng.uniform(0, cfg.window, n)
    x, y = rng.uniform(0, cfg.domain_length, (2, n))
    start = time.perf_counter()
    for _ in range(5):
        field.sample(t, x, y)
    print(f"sampler, NumPy: {5 * n / (time.perf_counter() - start) / 1e6:.2f} M queries/s")
    bank = WindBank(data[None].repeat(4, 0), 0.0, cfg.frame_period, cfg.domain_length,
                    cfg.domain_length)  # fmt: skip
    E, robots = 64, 25
    index = torch.arange(E) % 4
    tt = torch.rand(E) * cfg.window
    xy = torch.rand(E, robots, 2) * cfg.domain_length
    for threads in (1, 2):
        torch.set_num_threads(threads)
        start = time.perf_counter()
        reps = 2000
        for _ in range(reps):
            bank.sample(index, tt, xy)
        rate = reps * E * robots / (time.perf_counter() - start)
        print(f"sampler, torch ({E} x {robots} batch, {threads} thread(s)): "
              f"{rate / 1e6:.2f} M queries/s")  # fmt: skip


if __name__ == "__main__":
    main()
