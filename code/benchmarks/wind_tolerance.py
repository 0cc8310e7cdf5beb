"""Measure the fingerprint tolerance (``python code/benchmarks/wind_tolerance.py``).

Regenerates one field of a profile under a perturbation and prints, against the recorded
file, the fingerprint deviation (:func:`windswarm.wind.fingerprint.deviation`) over time:

- ``hardware``: FFTW planned with FFTW_UNALIGNED added to FFTW_ESTIMATE (no SIMD codelets,
  as on a CPU with other vector units); this must be accepted;
- ``perturbed``: initial vorticity plus an independent random field of the same spectrum
  with 1e-3 of its rms; must be refused;
- ``forcing``: forcing rate changed by +1 %; must be refused;
- ``seed``: another field's file (another seed) against this field's reference; refused.

Each case runs in its own process (``--case NAME --out FILE``) so that FFTW plans and
wisdom of one case cannot leak into another. ``--report`` prints the table of all
cases found in ``--work``::

    python code/benchmarks/wind_tolerance.py --config config/default.yaml --id 5 \\
        --case hardware --out /tmp/tol/hardware.nc
    python code/benchmarks/wind_tolerance.py --config config/default.yaml --id 5 \\
        --report --work /tmp/tol --other 6
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from windswarm.config import load_config, section
from windswarm.wind import generate
from windswarm.wind.config import WindConfig
from windswarm.wind.dataset import field_path, open_field, write_field
from windswarm.wind.fingerprint import TOLERANCE, deviation, fingerprint

CASES = ("hardware", "perturbed", "forcing")
REPORT_TIMES = (0.0, 1.0, 6.0, 12.0, 24.0, 30.0, 45.0, 60.0)


def run_case(cfg: WindConfig, field_id: int, case: str, out: Path) -> None:
    if case == "hardware":
        os.environ[generate.FFTW_FLAGS_ENV] = "FFTW_UNALIGNED"
    elif case == "perturbed":
        original = generate.initial_vorticity

        def perturbed(cfg, seed, n):
            # independent field of the same spectrum and rms, 1e-3 of the original
            return original(cfg, seed, n) + 1e-3 * original(cfg, seed + 1, n)

        generate.initial_vorticity = perturbed
    elif case == "forcing":
        cfg = replace(cfg, forcing_rate=cfg.forcing_rate * 1.01)
    else:
        raise SystemExit(f"--case {case!r}: choose from {CASES}")
    started = time.perf_counter()
    result = generate.simulate_field(cfg, field_id)
    write_field(result, cfg, out)
    print(f"{case}: wrote {out} in {time.perf_counter() - started:.0f} s (scale {result.scale})")


def report(cfg: WindConfig, field_id: int, work: Path, data_dir: Path, other: int) -> None:
    with open_field(field_path(field_id, data_dir)) as ds:
        ref = fingerprint(ds.load())
    files = {case: work / f"{case}.nc" for case in CASES}
    files["seed"] = field_path(other, data_dir)
    times = ref["time"].values
    cols = [int(np.argmin(np.abs(times - t))) for t in REPORT_TIMES]
    header = "| case | " + " | ".join(f"{times[k]:.0f} s" for k in cols)
    print(f"field {field_id:03d} vs its recorded file; tolerance {TOLERANCE:.0e}")
    print(header + " | max (frame) | min over frames |")
    print("|---" * (len(cols) + 3) + "|")
    for case, path in files.items():
        if not path.is_file():
            print(f"| {case} | (no file {path}) |")
            continue
        with open_field(path) as ds:
            dev = deviation(fingerprint(ds.load()), ref)
        k = int(np.argmax(dev))
        cells = " | ".join(f"{dev[c]:.2g}" for c in cols)
        print(f"| {case} | {cells} | {dev[k]:.2g} ({k}) | {dev.min():.2g} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="config/default.yaml")
    parser.add_argument("--id", type=int, default=5)
    parser.add_argument("--case", choices=CASES)
    parser.add_argument("--out", type=Path)
    parser.add_argument("--report", action="store_true")
    parser.add_argument("--work", type=Path, default=Path("/tmp/wind_tolerance"))
    parser.add_argument("--other", type=int, default=6, help="field of the 'seed' case")
    args = parser.parse_args()
    profile = load_config(args.config)
    cfg = section(profile, "wind", WindConfig)
    if args.report:
        report(cfg, args.id, args.work, Path(profile["wind_dir"]), args.other)
    elif args.case:
        run_case(cfg, args.id, args.case, args.out or args.work / f"{args.case}.nc")
    else:
        parser.error("give --case NAME or --report")


if __name__ == "__main__":
    main()
