"""Faults during ``windswarm train``, done for real on smoke-sized runs.

Each run is a ``windswarm train`` subprocess on the real fluidsim fields of
``tests/conftest.py`` (4 robots, 20-step episodes): one whose actor weights turn NaN at
its last update, and runs stopped by SIGINT (Ctrl-C), SIGTERM and SIGKILL right after a
periodic save and run again, with their curve CSV deleted as Snakemake deletes the
outputs of a killed job.
"""

from __future__ import annotations

import csv
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from windswarm.training import checkpoint as ckpt

INJECT = Path(__file__).with_name("inject.py")
# columns measured with the wall clock: they differ between any two runs
RATES = {"charts/sps", "charts/updates_per_s", "charts/node_samples_per_s"}


def _profile(tmp_path, wind_dir, **train) -> Path:
    profile = {
        "profile": "faults",
        "seed": 0,
        "wind_dir": str(wind_dir),
        "results_dir": str(tmp_path / "results"),
        "swarm": {"n": 4, "k": 3, "episode_steps": 20},  # 80 transitions per episode
        "train": {
            "num_envs": 4,
            "learning_starts": 80,
            "batch_size": 8,
            "log_every": 80,
            "val_fields": 1,  # of the 2 recorded train fields
            **train,
        },
    }
    path = tmp_path / "profile.yaml"
    path.write_text(yaml.safe_dump(profile))
    return path


def _train(config, out, *extra, inject=()):
    head = [sys.executable, str(INJECT), *inject, "--"] if inject else [
        sys.executable, "-m", "windswarm"
    ]  # fmt: skip
    return [*head, "train", "--config", str(config), "--model", "full", "--out", str(out),
            "--curves", str(out.with_suffix(".csv")), *extra]  # fmt: skip


def _rows(path):
    with open(path, newline="") as f:
        return [{k: v for k, v in r.items() if k not in RATES} for r in csv.DictReader(f)]


def test_nan_weights_at_the_last_update_are_not_saved_and_the_resume_state_is_kept(
    tmp_path, small_wind_dir
):
    config = _profile(tmp_path, small_wind_dir, total_timesteps=160, checkpoint_every=80,
                      eval_every=0)  # fmt: skip
    out = tmp_path / "full" / "seed0.pt"
    # learning from step 80 at 4 updates per step: update 84 is the last
    run = subprocess.run(_train(config, out, inject=["nan-actor-at", "84"]),
                         capture_output=True, text=True)  # fmt: skip
    assert "inject: actor weights set to NaN after update 84" in run.stderr
    assert run.returncode == 1, run.stderr
    assert f"{out}: not saved: 10 tensor(s) of the training state at global step 160" in run.stderr
    assert "actor.encoder.layers.0.linear.weight (1024 of 1024 non-finite)" in run.stderr
    assert not out.exists() and not ckpt.sidecar_path(out).exists()
    # nothing is lost: the periodic save of step 80 is there and the run resumes from it
    assert ckpt.resume_paths(out)[0].exists()
    rerun = subprocess.run(_train(config, out), capture_output=True, text=True)
    assert rerun.returncode == 0, rerun.stderr
    assert "at global step 80" in rerun.stderr and ckpt.load_controller(out).name == "full"


@pytest.fixture(scope="module")
def interrupted_runs(tmp_path_factory, small_wind_dir):
    """A profile whose run saves every episode, and its uninterrupted run."""
    tmp = tmp_path_factory.mktemp("interrupted")
    # long enough after the first save (step 80) that the signal always lands mid-run
    config = _profile(tmp, small_wind_dir, total_timesteps=960, checkpoint_every=80,
                      update_ratio=0.25, eval_every=160, eval_envs=2)  # fmt: skip
    reference = tmp / "reference" / "seed0.pt"
    subprocess.run(_train(config, reference), check=True, capture_output=True)
    return config, reference


@pytest.mark.parametrize(
    "sig, delete_curves",
    [(signal.SIGINT, True), (signal.SIGKILL, True), (signal.SIGTERM, False)],
    ids=["SIGINT-curves-deleted", "SIGKILL-curves-deleted", "SIGTERM"],
)
def test_a_run_stopped_after_a_save_resumes_to_the_same_checkpoint_and_curves(
    interrupted_runs, tmp_path, sig, delete_curves
):
    config, reference = interrupted_runs
    out = tmp_path / "full" / "seed0.pt"
    curves = out.with_suffix(".csv")
    # a job started in the background (nohup ... &) inherits an ignored SIGINT: restore it
    restore = lambda: signal.signal(signal.SIGINT, signal.SIG_DFL)  # noqa: E731
    proc = subprocess.Popen(_train(config, out), stderr=subprocess.PIPE, text=True,
                            preexec_fn=restore)  # fmt: skip
    for line in proc.stderr:
        if line.startswith("saved"):  # the first periodic save, at global step 80
            proc.send_signal(sig)
            break
    rest = proc.stderr.read()
    code = proc.wait()
    assert not out.exists(), "the run ended before the signal: nothing was interrupted"
    assert ckpt.resume_paths(out)[0].exists()
    if sig == signal.SIGINT:
        assert code == 130
        assert f"interrupted before {out} was written; its last periodic save" in rest
    else:
        assert code == -sig
    if delete_curves:  # what snakemake does with the outputs of a killed job
        curves.unlink()
    rerun = subprocess.run(_train(config, out), capture_output=True, text=True)
    assert rerun.returncode == 0, rerun.stderr
    assert "resumed" in rerun.stderr
    assert ckpt.sha256_file(out) == ckpt.sha256_file(reference)
    expected = _rows(reference.with_suffix(".csv"))
    assert [int(r["global_step"]) for r in expected] == list(range(80, 961, 80))
    assert _rows(curves) == expected  # every row, every column but the wall-clock rates
