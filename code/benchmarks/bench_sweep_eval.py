"""The team-size sweep's evaluations: one process per test size against one process for all.

    python code/benchmarks/bench_sweep_eval.py    # about 4 min on free cores

``evaluate_sensitivity_n`` evaluates each trained team size at every test size
(``evaluation.n_values``). It ran one ``windswarm evaluate --n N`` process per pair; it now
runs one ``windswarm evaluate --n 9 16 ... 100`` process per trained size, which imports
torch and loads the test winds once. This times both ways on the real test winds and a
shipped checkpoint, in the job's own settings (``OMP_NUM_THREADS=1``), alternating the
two ``--repeats`` times, and prints the medians: wall clock and the CPU seconds of the
child processes (what the jobs cost two busy cores). It then checks that both ways wrote
the same numbers, bit for bit.

Needs ``wind_data/`` (the 10 test fields) and ``checkpoints/full_n<N>/seed0.pt``.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def _run(commands: list[list[str]]) -> tuple[float, float]:
    """Wall seconds and children's CPU seconds of running ``commands`` one after another."""
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    for cmd in commands:
        subprocess.run(cmd, check=True, cwd=REPO, env=env, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default="config/default.yaml")
    p.add_argument("--train-n", type=int, default=49, help="the trained team size")
    p.add_argument("--repeats", type=int, default=1)
    args = p.parse_args()

    sys.path.insert(0, str(REPO / "code"))
    from windswarm.config import load_config, section
    from windswarm.evaluation.protocol import EvalConfig

    sizes = list(section(load_config(REPO / args.config), "evaluation", EvalConfig).n_values)
    ckpt = REPO / f"checkpoints/full_n{args.train_n}/seed0.pt"
    tmp = Path(tempfile.mkdtemp(prefix="bench_sweep_eval_"))
    base = [sys.executable, "-m", "windswarm", "evaluate", "--config", args.config]
    base += ["--method", "full", "--checkpoint", str(ckpt), "--variables", "position_error"]

    def name(n: int) -> str:
        return f"train{args.train_n}_test{n}"

    each = [
        [*base, "--n", str(n), "--name", name(n), "--out", str(tmp / f"each_{n}.nc")] for n in sizes
    ]
    one = [*base, "--n", *map(str, sizes), "--name", *map(name, sizes)]
    one += ["--out", *(str(tmp / f"one_{n}.nc") for n in sizes)]

    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"checkpoint {ckpt.relative_to(REPO)}, test sizes {sizes}, {os.cpu_count()} cores")
    times: dict[str, list[tuple[float, float]]] = {"each": [], "one": []}
    for _ in range(args.repeats):
        times["each"].append(_run(each))
        times["one"].append(_run([one]))
    wall = {k: statistics.median(w for w, _ in v) for k, v in times.items()}
    cpu = {k: statistics.median(c for _, c in v) for k, v in times.items()}
    print(
        f"medians of {args.repeats}; seconds for the {len(sizes)} evaluations of one trained size"
    )
    print(f"{'':28s} {'wall':>8s} {'CPU':>8s}")
    print(f"{'one process per test size':28s} {wall['each']:8.1f} {cpu['each']:8.1f}")
    print(f"{'one process for all':28s} {wall['one']:8.1f} {cpu['one']:8.1f}")
    print(f"{'ratio':28s} {wall['each'] / wall['one']:7.2f}x {cpu['each'] / cpu['one']:7.2f}x")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")

    import numpy as np
    import xarray as xr

    for n in sizes:
        with xr.open_dataset(tmp / f"each_{n}.nc") as a, xr.open_dataset(tmp / f"one_{n}.nc") as b:
            same = all(np.array_equal(a[v].values, b[v].values) for v in a.data_vars)
            if not same or a.attrs["name"] != b.attrs["name"]:
                raise SystemExit(f"test size {n}: the two ways wrote different numbers")
    print(f"the {len(sizes)} files of both ways hold the same numbers, bit for bit")


if __name__ == "__main__":
    main()
