"""A fresh clone stays clean: set-up writes only ignored files (.ci/check_clean).

Clones the committed HEAD into a temporary folder, runs the set-up step that writes into
the source tree (setuptools' ``egg_info``, which ``pip install -e .`` runs: it rewrote the
tracked ``code/windswarm.egg-info/`` before that folder was untracked), and checks the
clone with the same script CI runs last.
"""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest

from windswarm.config import PROJECT_ROOT

CHECK = PROJECT_ROOT / ".ci" / "check_clean"

pytestmark = pytest.mark.skipif(
    shutil.which("git") is None or not (PROJECT_ROOT / ".git").exists(),
    reason="needs git and a git checkout of the project",
)


def _check(repo):
    return subprocess.run(["bash", str(CHECK), str(repo)], capture_output=True, text=True)


@pytest.fixture(scope="module")
def clone(tmp_path_factory):
    repo = tmp_path_factory.mktemp("clone") / "windswarm"
    subprocess.run(
        ["git", "clone", "--quiet", "--no-hardlinks", str(PROJECT_ROOT), str(repo)], check=True
    )
    return repo


def test_set_up_leaves_a_fresh_clone_clean(clone):
    assert _check(clone).returncode == 0
    # the metadata step of the editable install, in the clone's tree
    subprocess.run(
        [sys.executable, "-c", "from setuptools import setup; setup()", "-q", "egg_info"],
        cwd=clone,
        check=True,
        capture_output=True,
    )
    assert (clone / "code" / "windswarm.egg-info" / "PKG-INFO").is_file()
    result = _check(clone)
    assert result.returncode == 0, result.stderr


def test_check_clean_names_stray_and_changed_files(clone):
    stray = clone / "stray_output.txt"
    stray.write_text("written by a step that should not write here\n")
    readme = clone / "README.md"
    original = readme.read_bytes()
    readme.write_bytes(original + b"\n")
    try:
        result = _check(clone)
        assert result.returncode == 1
        assert "?? stray_output.txt" in result.stderr and " M README.md" in result.stderr
    finally:
        stray.unlink()
        readme.write_bytes(original)
    assert _check(clone).returncode == 0


def test_a_venv_and_a_left_lock_leave_the_clone_clean(clone):
    # before: `python -m venv .venv`, the usual first step, showed up as untracked
    venv = clone / ".venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    assert (venv / "pyvenv.cfg").is_file()
    # a run killed while it holds its output's lock leaves the lock file behind
    out = clone / "checkpoints" / "full" / "seed0.pt"
    hold = (
        "import time\nfrom windswarm.training.checkpoint import output_lock\n"
        f"with output_lock({str(out)!r}):\n    print('held', flush=True)\n    time.sleep(60)\n"
    )
    holder = subprocess.Popen([sys.executable, "-c", hold], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    holder.kill()
    holder.wait()
    assert out.with_name("seed0.pt.lock").is_file()
    try:
        result = _check(clone)
        assert result.returncode == 0, result.stderr
    finally:
        shutil.rmtree(venv)
        out.with_name("seed0.pt.lock").unlink()
