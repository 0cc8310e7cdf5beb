"""A crafted checkpoint never runs its code: on every path that loads a checkpoint.

Each ``.pt`` below is a real ``torch.save`` of a windswarm-shaped checkpoint whose state
holds an object with a ``__reduce__`` that writes a marker file when it is unpickled (what
an attacker's file would do with ``os.system``). It is planted where each command looks
for a checkpoint, and the command is run for real:

- ``windswarm evaluate --method full --checkpoint`` (also the way the studies evaluate
  their checkpoints, snapshots included: ``rules/studies.smk``; the studies' own Python
  reads only the JSON sidecars), with no sidecar and with a sidecar forged to match;
- ``windswarm train`` with the file as its existing ``--out``, as its resume state
  (``<name>.resume.pt``), and as the replay file of an old-style resume state
  (``<name>.resume.replay.pt`` beside a genuine resume state without a replay);
- ``windswarm evaluate --factory`` with the factory of ``docs/custom_controller.md``.

The marker must never appear, and each command must exit non-zero naming the file.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from windswarm.cli import main as cli
from windswarm.config import CONFIG_DIR, PROJECT_ROOT
from windswarm.training import checkpoint as ckpt

SHIPPED = PROJECT_ROOT / "checkpoints" / "full"
# the trainings below: 960 transitions, the resume state saved every 80 (one test kills
# the run after its first save)
TRAIN = {"total_timesteps": 960, "checkpoint_every": 80, "update_ratio": 0.25}


class Payload:
    """Unpickling this writes ``marker``: code that runs on ``torch.load(weights_only=False)``."""

    def __init__(self, marker: Path):
        self.marker = str(marker)

    def __reduce__(self):
        return (exec, (f"open({self.marker!r}, 'w').write('the payload ran')",))


def _plant(path: Path, marker: Path, *, sidecar: str | None) -> Path:
    """A windswarm-shaped ``.pt`` at ``path`` with the payload in its state.

    ``sidecar``: None (no sidecar), or ``"forged"``: the shipped seed-0 sidecar with
    ``weights_sha256`` set to the planted file's, as an attacker would write it.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": ckpt.FORMAT,
        "arch": json.loads((SHIPPED / "seed0.json").read_text())["arch"],
        "global_step": 1,
        "complete": True,
        "state": {"actor": Payload(marker)},
    }
    torch.save(payload, path)
    if sidecar == "forged":
        side = json.loads((SHIPPED / "seed0.json").read_text())
        side["weights_sha256"] = ckpt.sha256_file(path)
        ckpt.sidecar_path(path).write_text(json.dumps(side))
    return path


def test_the_payload_runs_when_unpickled_without_weights_only(tmp_path):
    # the test's own check: the planted file is armed, so its absence below means something
    marker = tmp_path / "ran"
    evil = _plant(tmp_path / "evil.pt", marker, sidecar=None)
    torch.load(evil, weights_only=False)
    assert marker.read_text() == "the payload ran"


def _evaluate(capsys, checkpoint: Path, *extra: str) -> tuple[int, str]:
    out = checkpoint.parent / "eval.nc"
    argv = ["evaluate", "--config", str(CONFIG_DIR / "default.yaml"), "--out", str(out)]
    code = cli([*argv, "--checkpoint", str(checkpoint), *extra])
    assert not out.exists()
    return code, capsys.readouterr().err


@pytest.mark.parametrize("name", ["seed0.pt", "seed0.step172800.pt"], ids=["final", "snapshot"])
@pytest.mark.parametrize("sidecar", [None, "forged"], ids=["no-sidecar", "forged-sidecar"])
def test_evaluate_never_runs_a_planted_payload(tmp_path, capsys, name, sidecar):
    marker = tmp_path / "ran"
    evil = _plant(tmp_path / "full" / name, marker, sidecar=sidecar)
    code, message = _evaluate(capsys, evil, "--method", "full")
    assert not marker.exists(), "the checkpoint's pickled code ran"
    assert code == 2 and str(evil) in message
    if sidecar is None:
        assert f"its sidecar {ckpt.sidecar_path(evil)} is missing" in message
        assert "not unpickled" in message
    else:
        assert "holds objects other than tensors" in message


def test_a_factory_checkpoint_with_a_payload_never_runs_it(tmp_path, capsys, monkeypatch):
    # the factory of docs/custom_controller.md: torch.load with its default (weights_only)
    (tmp_path / "my_factory.py").write_text(
        "import torch\n\n\ndef build(checkpoint):\n    return torch.load(checkpoint)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    marker = tmp_path / "ran"
    evil = _plant(tmp_path / "mine.pt", marker, sidecar=None)
    code, message = _evaluate(capsys, evil, "--factory", "my_factory:build")
    assert not marker.exists(), "the checkpoint's pickled code ran"
    assert code == 2 and f"--factory my_factory:build({evil}) failed" in message


def test_a_wind_file_given_as_a_checkpoint_is_named_as_one(small_wind_dir, tmp_path, capsys):
    wind = tmp_path / "wind_000.nc"
    shutil.copy(small_wind_dir / "wind_000.nc", wind)
    code, message = _evaluate(capsys, wind, "--method", "full")
    assert code == 2
    assert f"{wind}: not a windswarm checkpoint: an HDF5 / netCDF-4 file (a wind field" in message
    assert "invalid load key" not in message


def _train(config: Path, out: Path) -> list[str]:
    return [sys.executable, "-m", "windswarm", "train", "--config", str(config), "--model",
            "full", "--out", str(out), "--curves", str(out.with_suffix(".csv"))]  # fmt: skip


@pytest.mark.parametrize("where", ["out", "resume"])
def test_train_never_runs_a_planted_payload(tmp_path, tiny_profile, where):
    config = tiny_profile(**TRAIN)
    out = tmp_path / "full" / "seed0.pt"
    marker = tmp_path / "ran"
    target = out if where == "out" else ckpt.resume_paths(out)[0]
    _plant(target, marker, sidecar="forged")
    run = subprocess.run(_train(config, out), capture_output=True, text=True, timeout=300)
    assert not marker.exists(), "the checkpoint's pickled code ran"
    assert run.returncode == 1, run.stderr
    assert f"{target}: holds objects other than tensors" in run.stderr
    assert not (out.exists() and where == "resume")


def test_an_old_style_replay_file_with_a_payload_never_runs_it(tmp_path, tiny_profile):
    config = tiny_profile(**TRAIN)
    out = tmp_path / "full" / "seed0.pt"
    resume, replay = ckpt.resume_paths(out)
    # a genuine resume state: the run is killed right after its first periodic save
    proc = subprocess.Popen(_train(config, out), stderr=subprocess.PIPE, text=True)
    for line in proc.stderr:
        if line.startswith("saved"):
            proc.kill()
            break
    proc.wait(timeout=60)
    assert resume.exists() and not out.exists()
    # as a windswarm of before the replay moved into the resume file wrote it: the state
    # without the replay (saved through save_checkpoint, so its sidecar is genuine) ...
    payload = ckpt.load_checkpoint(resume)
    del payload["state"]["replay"]
    meta = json.loads(ckpt.sidecar_path(resume).read_text())
    for key in ("checkpoint", "format", "arch", "global_step", "complete", "weights_sha256"):
        meta.pop(key)
    meta.pop("previous_weights_sha256", None)
    ckpt.save_checkpoint(resume, arch=payload["arch"], state=payload["state"],
                         global_step=payload["global_step"], complete=False, meta=meta)  # fmt: skip
    # ... and the replay beside it, which has no sidecar: here, the payload
    marker = tmp_path / "ran"
    torch.save({"obs": Payload(marker)}, replay)
    run = subprocess.run(_train(config, out), capture_output=True, text=True, timeout=300)
    assert not marker.exists(), "the replay file's pickled code ran"
    assert run.returncode == 1, run.stderr
    assert f"{replay}: holds objects other than tensors" in run.stderr
