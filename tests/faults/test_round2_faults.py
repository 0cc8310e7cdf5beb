"""The second fault probe (issue 26), each fault done for real.

Two real processes writing one output, a swapped checkpoint pair, a controller that
returns an infinite force or a NumPy array, ``--out`` naming a folder, writes stopped by
a file-size limit (``ulimit -f``: ``RLIMIT_FSIZE`` in the child process) and a smoke
checkpoint evaluated with the default profile. The runs use the real fluidsim fields of
``tests/conftest.py`` and copies of the shipped checkpoints (never the committed files).
"""

from __future__ import annotations

import dataclasses
import json
import os
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
import xarray as xr

from windswarm.cli import main as cli
from windswarm.config import CONFIG_DIR, PROJECT_ROOT, load_config, section
from windswarm.training import checkpoint as ckpt
from windswarm.training.sac import SACConfig

SHIPPED = PROJECT_ROOT / "checkpoints" / "full"


def _windswarm(*argv: str) -> list[str]:
    return [sys.executable, "-m", "windswarm", *argv]


def _train(config: Path, out: Path, seed: int = 0) -> list[str]:
    return _windswarm("train", "--config", str(config), "--model", "full", "--seed", str(seed),
                      "--out", str(out), "--curves", str(out.with_suffix(".csv")))  # fmt: skip


# ---- 3. one writer per output


def test_a_second_training_to_the_same_out_refuses_naming_the_first(tmp_path, tiny_profile):
    # before: seeds 0 and 1 to one --out both exited 0; seed 1's result was lost
    config = tiny_profile(total_timesteps=320, checkpoint_every=80)
    out = tmp_path / "full" / "seed.pt"
    first = subprocess.Popen(_train(config, out, seed=0), stderr=subprocess.PIPE, text=True)
    for line in first.stderr:  # the first run holds the lock from before this line on
        if "->" in line:
            break
    second = subprocess.run(_train(config, out, seed=1), capture_output=True, text=True,
                            timeout=120)  # fmt: skip
    rest = first.stderr.read()
    assert first.wait(timeout=300) == 0, rest
    assert second.returncode == 1, second.stderr
    assert f"{out}: another run is writing it (pid {first.pid}" in second.stderr
    sidecar = json.loads(ckpt.sidecar_path(out).read_text())
    assert sidecar["train"]["seed"] == 0 and ckpt.load_controller(out).name == "full"
    assert not out.with_name(out.name + ".lock").exists()  # removed by the holder at its end


def test_a_second_evaluation_to_the_same_out_refuses_naming_the_holder(tmp_path, tiny_profile):
    config = tiny_profile()
    out = tmp_path / "tracking.nc"
    argv = _windswarm("evaluate", "--config", str(config), "--method", "tracking", "--out",
                      str(out))  # fmt: skip
    with ckpt.output_lock(out):  # this process holds the lock, the command is another
        run = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert run.returncode == 1 and not out.exists()
    assert f"{out}: another run is writing it (pid {os.getpid()}" in run.stderr
    # the lock of a killed holder is free: a later run takes it
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time\n"
                               "from windswarm.training.checkpoint import output_lock\n"
                               f"with output_lock({str(out)!r}):\n"
                               "    print('held', flush=True); time.sleep(60)"],
                              stdout=subprocess.PIPE, text=True)  # fmt: skip
    assert holder.stdout.readline().strip() == "held"
    holder.kill()
    holder.wait()
    assert out.with_name(out.name + ".lock").exists()  # left by the kill (git-ignored)
    run = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert out.is_file() and not out.with_name(out.name + ".lock").exists()


def test_a_swapped_pair_of_weights_and_sidecar_is_refused(tmp_path, capsys):
    # the state two concurrent runs left: seed-1 bytes under the seed-0 sidecar, which
    # records the seed-1 sha256 as "previous"; before, it was evaluated as seed 0, exit 0
    pt = tmp_path / "seed0.pt"
    shutil.copy(SHIPPED / "seed1.pt", pt)
    sidecar = json.loads((SHIPPED / "seed0.json").read_text())
    sidecar["previous_weights_sha256"] = ckpt.sha256_file(pt)
    ckpt.sidecar_path(pt).write_text(json.dumps(sidecar))
    with pytest.raises(ckpt.CheckpointError, match="are not one run's") as err:
        ckpt.load_checkpoint(pt)
    assert "train.seed: .pt 1, sidecar 0" in str(err.value)
    out = tmp_path / "eval.nc"
    argv = ["evaluate", "--config", str(CONFIG_DIR / "default.yaml"), "--method", "full"]
    assert cli([*argv, "--checkpoint", str(pt), "--out", str(out)]) == 2 and not out.exists()
    assert f"{pt} and its sidecar {ckpt.sidecar_path(pt)} are not one run's" in (
        capsys.readouterr().err
    )


# ---- 4. non-finite compensation, and a controller returning a NumPy array

CONTROLLERS = """
import numpy as np
import torch

from windswarm.swarm import CompensationController


class Constant(CompensationController):
    name, label, learned = "constant_force", "A constant force", False
    value = 0.0

    def __call__(self, obs):
        force = torch.zeros(obs.features.shape[:-1] + (2,), dtype=torch.float64)
        force[..., 0] = self.value
        return force


class PlusInf(Constant):
    name, value = "plus_inf", float("inf")


class MinusInf(Constant):
    name, value = "minus_inf", float("-inf")


class NaN(Constant):
    name, value = "nan_force", float("nan")


class NumPyZero(Constant):
    name = "numpy_zero"

    def __call__(self, obs):
        return np.zeros(tuple(obs.features.shape[:-1]) + (2,))


class Nothing(Constant):
    name = "returns_none"

    def __call__(self, obs):
        return None
"""


@pytest.fixture(scope="module")
def controllers(tmp_path_factory):
    path = tmp_path_factory.mktemp("controllers") / "forces.py"
    path.write_text(CONTROLLERS)
    return path


@pytest.mark.parametrize("cls, kind", [("PlusInf", "+inf"), ("MinusInf", "-inf"), ("NaN", "NaN")])
def test_a_non_finite_force_is_refused_naming_the_controller_and_the_step(
    tmp_path, tiny_profile, controllers, capsys, cls, kind
):
    # before: +inf was clipped to the force bound and the run exited 0; NaN was refused
    config = tiny_profile()
    out = tmp_path / "x.nc"
    method = f"{controllers}:{cls}"
    assert cli(["evaluate", "--config", str(config), "--method", method, "--out", str(out)]) == 1
    message = capsys.readouterr().err
    assert not out.exists()
    name = {"PlusInf": "plus_inf", "MinusInf": "minus_inf", "NaN": "nan_force"}[cls]
    assert f"controller {name!r} ({method}): SwarmEnv.step (step 1 of 20)" in message
    assert f"the compensation force has 8 non-finite value(s), first at environment 0, robot 0: " \
           f"the controller made them (8 {kind}" in message  # fmt: skip


def test_a_controller_returning_a_numpy_array_is_accepted(
    tmp_path, tiny_profile, controllers, capsys
):
    # before: 'numpy.ndarray' object has no attribute 'detach'
    config = tiny_profile()
    runs = {}
    for method in (f"{controllers}:NumPyZero", f"{controllers}:Constant"):
        out = tmp_path / f"{method.rsplit(':', 1)[1]}.nc"
        assert (
            cli(["evaluate", "--config", str(config), "--method", method, "--out", str(out)]) == 0
        )
        with xr.open_dataset(out) as ds:
            runs[method] = ds["position_error"].values
    numpy_run, torch_run = runs.values()
    assert numpy_run.shape == torch_run.shape and (numpy_run == torch_run).all()
    out = tmp_path / "none.nc"
    method = f"{controllers}:Nothing"
    assert cli(["evaluate", "--config", str(config), "--method", method, "--out", str(out)]) == 1
    message = capsys.readouterr().err
    assert "must be a torch.Tensor or a NumPy array" in message
    assert "the controller returned NoneType" in message and "'returns_none'" in message


# ---- 7. messages that name the cause


def test_out_naming_a_folder_fails_before_the_evaluation_runs(tmp_path, tiny_profile, capsys):
    # before: it failed only after the whole evaluation had run; here the profile's winds
    # do not even exist, so anything past the check would fail differently
    folder = tmp_path / "results"
    folder.mkdir()
    config = tiny_profile(tmp_path / "no winds here")
    argv = ["evaluate", "--config", str(config), "--method", "tracking", "--out", str(folder)]
    started = time.perf_counter()
    assert cli(argv) == 2
    assert time.perf_counter() - started < 5
    assert f"--out {folder}: is a folder; give the netCDF file to write" in (
        capsys.readouterr().err
    )


def _limited(max_bytes: int):
    def limit():  # in the child: what `ulimit -f` sets
        resource.setrlimit(resource.RLIMIT_FSIZE, (max_bytes, max_bytes))

    return limit


def test_a_training_write_stopped_by_a_file_size_limit_names_the_file(tmp_path, tiny_profile):
    # before: a raw traceback whose last line was "unexpected pos 397888 vs 397780"
    config = tiny_profile(total_timesteps=160, checkpoint_every=80)
    out = tmp_path / "full" / "seed0.pt"
    run = subprocess.run(_train(config, out), capture_output=True, text=True, timeout=300,
                         preexec_fn=_limited(64 * 1024))  # fmt: skip
    assert run.returncode == 1, run.stderr
    last = run.stderr.strip().splitlines()[-1]
    resume = ckpt.resume_paths(out)[0]
    assert last.startswith(f"windswarm train: {resume}: not written: writing it failed"), last
    assert "file-size limit (ulimit -f)" in last and "Traceback" not in run.stderr
    assert not resume.exists() and not out.exists()
    assert not [p.name for p in out.parent.iterdir() if ".tmp" in p.name]  # no partial file


def test_an_evaluation_write_stopped_by_a_file_size_limit_names_the_file(tmp_path, tiny_profile):
    config = tiny_profile()
    out = tmp_path / "tracking.nc"
    argv = _windswarm("evaluate", "--config", str(config), "--method", "tracking", "--out",
                      str(out))  # fmt: skip
    run = subprocess.run(argv, capture_output=True, text=True, timeout=300,
                         preexec_fn=_limited(16 * 1024))  # fmt: skip
    assert run.returncode == 1, run.stderr
    last = run.stderr.strip().splitlines()[-1]
    assert last.startswith(f"windswarm evaluate: {out}: not written: writing it failed"), last
    assert "Traceback" not in run.stderr and not out.exists()
    assert not [p.name for p in tmp_path.iterdir() if ".tmp" in p.name]


def test_a_smoke_checkpoint_under_the_default_profile_names_the_profiles(tmp_path, capsys):
    # before: "is stale ... retrain it (delete it, ...)": advice that deletes committed work
    shipped = ckpt.load_checkpoint(SHIPPED / "seed0.pt")
    sidecar = json.loads((SHIPPED / "seed0.json").read_text())
    smoke = load_config(CONFIG_DIR / "smoke.yaml")
    smoke_train = dataclasses.asdict(section(smoke, "train", SACConfig))
    state = {**shipped["state"], "config": smoke_train}
    meta = {"model": "full", "profile": smoke, "train": smoke_train, "swarm": sidecar["swarm"]}
    pt = tmp_path / "full" / "seed0.pt"
    ckpt.save_checkpoint(pt, arch=shipped["arch"], state=state,
                         global_step=shipped["global_step"], complete=True, meta=meta)  # fmt: skip
    out = tmp_path / "eval.nc"
    argv = ["evaluate", "--config", str(CONFIG_DIR / "default.yaml"), "--method", "full"]
    assert cli([*argv, "--checkpoint", str(pt), "--out", str(out)]) == 2 and not out.exists()
    message = capsys.readouterr().err
    assert f"{pt} was trained with profile 'smoke'" in message
    assert "is profile 'default', whose train section differs" in message
    assert "train.total_timesteps: trained 1800, profile 43200" in message
    assert "delete" not in message and "--fresh" not in message and "stale" not in message
    assert "--allow-train-mismatch" in message


def test_a_controller_file_at_a_path_with_a_space_is_evaluated(tmp_path, tiny_profile, capsys):
    # before: "--method = '/abs path/with space/ctrls.py:Class': unknown, choose one of ..."
    folder = tmp_path / "my controllers é"
    folder.mkdir()
    shutil.copy(PROJECT_ROOT / "code" / "examples" / "custom_controller.py", folder / "c.py")
    config = tiny_profile()
    out = tmp_path / "half.nc"
    method = f"{folder / 'c.py'}:HalfObserver"
    code = cli(["evaluate", "--config", str(config), "--method", method, "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    with xr.open_dataset(out) as ds:
        assert ds.attrs["name"] == "half_observer" and ds.attrs["controller"] == method
