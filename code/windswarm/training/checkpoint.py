"""Checkpoints and their sidecars (:mod:`windswarm.training.checkpoint`)
=====================================================================

A training run named ``checkpoints/<model>/<name>.pt`` writes

- ``<name>.pt``: ``torch.save`` of ``{"format", "arch", "global_step", "complete", "state"}``
  where ``state`` holds the networks, the optimisers, ``log_alpha`` and the RNG states
  (everything needed to resume). It carries no wall-clock value, so the same seed gives
  the same bytes.
- ``<name>.json``: the sidecar: model, architecture, full configuration, git commit,
  sha256 of ``wind_data/index.csv``, steps, wall time and the sha256 of ``<name>.pt``.

While training, the periodic saves go to ``<name>.resume.pt`` (+ ``.resume.json`` and the
replay buffer ``<name>.resume.replay.pt``) and the final save to ``<name>.pt``, after
which the resume files are removed: a workflow manager that deletes the declared
output of a killed job cannot delete the state to resume from.

Every file is written to a temporary file in the same folder, then ``os.replace``-d,
so a kill leaves either the old file or the new one.

.. autosummary::

   save_checkpoint    atomic .pt + .json
   load_checkpoint    load and check the architecture (clear error otherwise)
   load_actor         the deterministic policy of a checkpoint, for evaluation
   CheckpointError
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import torch

from windswarm.config import PROJECT_ROOT

if TYPE_CHECKING:
    from windswarm.agents.controller import LearnedController
    from windswarm.agents.policy import Actor

FORMAT = "windswarm-sac-1"


class CheckpointError(RuntimeError):
    """A checkpoint that cannot be used here; the message names the file and the reason."""


def sidecar_path(path: str | Path) -> Path:
    """``x/seed0.pt`` -> ``x/seed0.json``."""
    return Path(path).with_suffix(".json")


def resume_paths(out: str | Path) -> tuple[Path, Path]:
    """``(checkpoint, replay)`` paths of the periodic saves of a run whose final file is ``out``."""
    out = Path(out)
    return out.with_suffix(".resume.pt"), out.with_suffix(".resume.replay.pt")


def sha256_file(path: str | Path) -> str | None:
    """Hex sha256 of a file, or None if it does not exist."""
    path = Path(path)
    if not path.is_file():
        return None
    h = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def git_commit(root: Path = PROJECT_ROOT) -> str:
    """``git rev-parse HEAD`` of the project, ``+dirty`` if the tree has changes, else "unknown"."""
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=root,
            capture_output=True,
            text=True,
            check=True,
            timeout=10,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout
        return head + ("+dirty" if dirty.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _atomic_write(path: Path, write) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def save_torch(path: str | Path, obj: Any) -> None:
    """``torch.save`` atomically."""
    _atomic_write(Path(path), lambda f: torch.save(obj, f))


def save_checkpoint(
    path: str | Path,
    *,
    arch: dict[str, Any],
    state: dict[str, Any],
    global_step: int,
    complete: bool,
    meta: dict[str, Any],
) -> str:
    """Write ``path`` and its JSON sidecar, each atomically.

    Parameters
    ----------
    path : path
        The ``.pt`` file.
    arch : dict
        :func:`windswarm.agents.registry.architecture` of the model.
    state : dict
        State dicts of networks and optimisers, RNG states, counters.
    global_step : int
        Transitions (team graphs) collected so far.
    complete : bool
        Whether training reached its budget.
    meta : dict
        Goes to the sidecar as is (config, wall time, ...); must be JSON-serialisable.

    Returns
    -------
    str
        sha256 of the written ``.pt``.
    """
    path = Path(path)
    payload = {
        "format": FORMAT,
        "arch": arch,
        "global_step": int(global_step),
        "complete": bool(complete),
        "state": state,
    }
    save_torch(path, payload)
    digest = sha256_file(path)
    sidecar = {
        "checkpoint": path.name,
        "format": FORMAT,
        "arch": arch,
        "global_step": int(global_step),
        "complete": bool(complete),
        "weights_sha256": digest,
        **meta,
    }
    text = json.dumps(sidecar, indent=2, sort_keys=True, default=str) + "\n"
    _atomic_write(sidecar_path(path), lambda f: f.write(text.encode()))
    return digest


def architecture_diff(found: dict[str, Any], expected: dict[str, Any]) -> list[str]:
    """Human-readable differences ``key: found X, expected Y``."""
    keys = sorted(set(found) | set(expected))
    return [
        f"{k}: checkpoint has {found.get(k)!r}, expected {expected.get(k)!r}"
        for k in keys
        if found.get(k) != expected.get(k)
    ]


def load_checkpoint(path: str | Path, arch: dict[str, Any] | None = None) -> dict[str, Any]:
    """Load a checkpoint written by :func:`save_checkpoint`.

    Parameters
    ----------
    path : path
    arch : dict, optional
        The architecture the caller will load the weights into; if given and the
        checkpoint's differs, a :class:`CheckpointError` lists every difference.

    Raises
    ------
    CheckpointError
        Missing file, not a windswarm checkpoint, or another architecture.
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: checkpoint not found")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as exc:  # noqa: BLE001 - any unpickling failure is reported the same way
        raise CheckpointError(f"{path}: not a readable torch checkpoint ({exc})") from exc
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not a windswarm SAC checkpoint (format {FORMAT!r})")
    if arch is not None and payload["arch"] != arch:
        diff = "\n  ".join(architecture_diff(payload["arch"], arch))
        raise CheckpointError(
            f"{path}: checkpoint is of model {payload['arch'].get('name')!r}, which does not "
            f"match the requested model {arch.get('name')!r}:\n  {diff}"
        )
    return payload


def training_state(nets: dict[str, Any], optimizers: dict[str, Any]) -> dict[str, Any]:
    """State dicts of named modules and optimisers, in one flat dict."""
    state = {name: module.state_dict() for name, module in nets.items()}
    state.update({name: opt.state_dict() for name, opt in optimizers.items()})
    return state


# settings a run may change between a save and its resumption
RESUMABLE_CHANGES = frozenset(
    {"total_timesteps", "log_every", "checkpoint_every", "eval_every", "num_threads", "device"}
)


def load_training_state(
    path: str | Path,
    arch: dict[str, Any],
    nets: dict[str, Any],
    optimizers: dict[str, Any],
    config: dict[str, Any],
) -> tuple[dict[str, Any], float]:
    """Load a resumable checkpoint into ``nets`` and ``optimizers`` (in place).

    ``config`` is the run's training config; a save made under other settings (other
    than :data:`RESUMABLE_CHANGES`) is refused with a :class:`CheckpointError`.

    Returns
    -------
    state : dict
        The whole saved state (RNG states, counters, ...).
    wall_time_s : float
        Training wall time before the save, from the sidecar (0 if unknown), s.
    """
    state = load_checkpoint(path, arch)["state"]
    saved = state.get("config", {})
    diff = [
        key
        for key in sorted(set(saved) | set(config))
        if key not in RESUMABLE_CHANGES and saved.get(key) != config.get(key)
    ]
    if diff:
        lines = "\n  ".join(f"{k}: saved {saved.get(k)!r}, now {config.get(k)!r}" for k in diff)
        raise CheckpointError(
            f"{path}: saved under other training settings; delete it (or pass --fresh) to "
            f"start over:\n  {lines}"
        )
    for name, obj in {**nets, **optimizers}.items():
        obj.load_state_dict(state[name])
    try:
        wall = float(json.loads(sidecar_path(path).read_text())["wall_time_s"])
    except (OSError, KeyError, ValueError):
        wall = 0.0
    return state, wall


def load_actor(
    path: str | Path, arch: dict[str, Any] | None = None
) -> tuple[Actor, dict[str, Any]]:
    """The actor of a checkpoint (in eval mode), and the checkpoint's architecture.

    Returns
    -------
    actor : windswarm.agents.policy.Actor
    arch : dict
    """
    from windswarm.agents.registry import build_actor

    payload = load_checkpoint(path, arch)
    actor = build_actor(payload["arch"])
    try:
        actor.load_state_dict(payload["state"]["actor"])
    except RuntimeError as exc:
        raise CheckpointError(f"{path}: actor weights do not fit its architecture: {exc}") from exc
    return actor.eval(), payload["arch"]


def load_controller(path: str | Path, deterministic: bool = True) -> LearnedController:
    """A compensation controller of the actor saved in ``checkpoints/<model>/<name>.pt``."""
    from windswarm.agents.controller import LearnedController

    actor, arch = load_actor(path)
    return LearnedController(actor, arch["name"], deterministic)
