"""The winds-only route: ``snakemake winds`` plans the fields, their index and verification."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

from windswarm.config import PROJECT_ROOT


def _plan(workdir: Path, profile: Path) -> dict[str, int]:
    cmd = [sys.executable, "-m", "snakemake", "-n", "--snakefile", str(PROJECT_ROOT / "Snakefile"),
           "--directory", str(workdir), f"--configfile={profile}", "winds"]  # fmt: skip
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=1200)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    table = out.stdout.split("Job stats:", 1)[1].split("\n\n", 1)[0]
    return {m[1]: int(m[2]) for m in re.finditer(r"^(\w+)\s+(\d+)$", table, re.M)}


def test_winds_builds_indexes_and_verifies_a_new_profile_and_nothing_else(tmp_path):
    jobs = _plan(tmp_path, PROJECT_ROOT / "config" / "smoke.yaml")
    assert jobs == {"generate_wind": 6, "index_wind": 1, "verify_wind": 1, "winds": 1, "total": 9}


def test_winds_checks_regenerated_release_files_against_the_committed_index(tmp_path):
    (tmp_path / "wind_data").mkdir()
    for name in ("index.csv", "SHA256SUMS"):
        shutil.copy(PROJECT_ROOT / "wind_data" / name, tmp_path / "wind_data" / name)
    jobs = _plan(tmp_path, PROJECT_ROOT / "config" / "default.yaml")
    assert jobs == {"generate_wind": 60, "check_wind_index": 1, "verify_wind": 1, "winds": 1,
                    "total": 63}  # fmt: skip
