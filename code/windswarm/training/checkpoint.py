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

The resume file holds the replay buffer and the training-curve rows too, so one file is
the whole state to resume from and the curves survive whatever the checkpoint survives.

Every file is written to a temporary file in the same folder, then ``os.replace``-d,
so a kill leaves either the old file or the new one. A ``.pt`` is renamed into place
only after its sidecar (which records the new sha256 and, as ``previous_weights_sha256``,
the one of the file it replaces), so a kill between the two leaves a pair that still
checks.

Nothing non-finite is saved and nothing unchecked is loaded: :func:`save_checkpoint`
refuses NaN or inf in any tensor of the state, naming each, and :func:`load_checkpoint`
refuses a file whose bytes differ from its sidecar's ``weights_sha256`` or whose tensors
are non-finite. :func:`train_mismatch` lists the training settings of a sidecar that
differ from a profile's (:data:`UNTRAINED_KEYS` are left out: they do not change the
weights).

.. autosummary::

   save_checkpoint    atomic .pt + .json, refusing non-finite tensors
   load_checkpoint    load, check bytes, finiteness and architecture (clear error otherwise)
   load_actor         the deterministic policy of a checkpoint, for evaluation
   nonfinite_tensors  names of the tensors of a state with NaN or inf
   train_mismatch     training settings of a sidecar that differ from a profile's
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


def _write_temp(path: Path, write) -> Path:
    """Write a temporary file beside ``path`` (fsync-ed) and return its path."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return Path(tmp)


def _atomic_write(path: Path, write) -> None:
    tmp = _write_temp(path, write)
    try:
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def save_torch(path: str | Path, obj: Any) -> None:
    """``torch.save`` atomically."""
    _atomic_write(Path(path), lambda f: torch.save(obj, f))


# keys of a state whose tensors are not checked for finiteness: the replay buffer's
# rewards and features are checked as they are added (windswarm.training.sac)
UNCHECKED = frozenset({"replay"})


def nonfinite_tensors(obj: Any, prefix: str = "") -> list[str]:
    """Dotted names of the floating-point tensors in ``obj`` that hold NaN or inf.

    Parameters
    ----------
    obj : dict, list, tuple or Tensor
        A state (nested dicts of state dicts); keys in :data:`UNCHECKED` are skipped.
    prefix : str
        Name of ``obj`` itself.

    Returns
    -------
    list of str
        ``"actor.decoder.4.weight (128 of 128 non-finite)"``, in the state's order.
    """
    if isinstance(obj, torch.Tensor):
        if not (obj.is_floating_point() or obj.is_complex()):
            return []
        finite = torch.isfinite(obj)
        if bool(finite.all()):
            return []
        bad = int(finite.numel() - finite.sum())
        return [f"{prefix or 'tensor'} ({bad} of {obj.numel()} non-finite)"]
    if isinstance(obj, dict):
        items = ((k, v) for k, v in obj.items() if not (prefix == "" and k in UNCHECKED))
    elif isinstance(obj, list | tuple):
        items = enumerate(obj)
    else:
        return []
    return [
        bad for k, v in items for bad in nonfinite_tensors(v, f"{prefix}.{k}" if prefix else str(k))
    ]


def _shown(names: list[str], at_most: int = 6) -> str:
    more = f"\n  ... and {len(names) - at_most} more" if len(names) > at_most else ""
    return "\n  " + "\n  ".join(names[:at_most]) + more


def save_checkpoint(
    path: str | Path,
    *,
    arch: dict[str, Any],
    state: dict[str, Any],
    global_step: int,
    complete: bool,
    meta: dict[str, Any],
) -> str:
    """Write ``path`` and its JSON sidecar, each atomically; refuse non-finite tensors.

    The ``.pt`` goes to a temporary file, the sidecar (with its sha256) is written, then
    the ``.pt`` is renamed into place: whenever the process dies, the ``.pt`` on disk
    matches its sidecar's ``weights_sha256`` or ``previous_weights_sha256``.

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

    Raises
    ------
    CheckpointError
        A tensor of ``state`` is NaN or inf (each is named); nothing is written and an
        earlier file at ``path`` is kept.
    """
    path = Path(path)
    bad = nonfinite_tensors(state)
    if bad:
        raise CheckpointError(
            f"{path}: not saved: {len(bad)} tensor(s) of the training state at global step "
            f"{global_step} are NaN or inf (training diverged):{_shown(bad)}"
            + (f"\n{path} is kept as it was" if path.exists() else "")
        )
    payload = {
        "format": FORMAT,
        "arch": arch,
        "global_step": int(global_step),
        "complete": bool(complete),
        "state": state,
    }
    tmp = _write_temp(path, lambda f: torch.save(payload, f))
    try:
        digest = sha256_file(tmp)
        sidecar = {
            "checkpoint": path.name,
            "format": FORMAT,
            "arch": arch,
            "global_step": int(global_step),
            "complete": bool(complete),
            "weights_sha256": digest,
            **meta,
        }
        previous = sha256_file(path)
        if previous is not None:
            sidecar["previous_weights_sha256"] = previous
        text = json.dumps(sidecar, indent=2, sort_keys=True, default=str) + "\n"
        _atomic_write(sidecar_path(path), lambda f: f.write(text.encode()))
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return digest


def architecture_diff(found: dict[str, Any], expected: dict[str, Any]) -> list[str]:
    """Human-readable differences ``key: found X, expected Y``."""
    keys = sorted(set(found) | set(expected))
    return [
        f"{k}: checkpoint has {found.get(k)!r}, expected {expected.get(k)!r}"
        for k in keys
        if found.get(k) != expected.get(k)
    ]


def check_bytes(path: str | Path) -> dict[str, Any]:
    """Compare the sha256 of ``path`` with its sidecar's ``weights_sha256``.

    Returns
    -------
    dict
        The sidecar.

    Raises
    ------
    CheckpointError
        The sidecar is missing or unreadable, or the bytes differ (a damaged, truncated
        or edited file), naming both files and digests.
    """
    path = Path(path)
    side = sidecar_path(path)
    try:
        sidecar = json.loads(side.read_text())
        expected = sidecar["weights_sha256"]
    except FileNotFoundError:
        raise CheckpointError(
            f"{path}: its sidecar {side} is missing, so its bytes cannot be checked"
        ) from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise CheckpointError(
            f"{side}: not a readable sidecar with weights_sha256 ({exc!r})"
        ) from exc
    found = sha256_file(path)
    if found not in (expected, sidecar.get("previous_weights_sha256")):
        raise CheckpointError(
            f"{path}: the file is damaged or was changed: its sha256 is {found}, its sidecar "
            f"{side} records weights_sha256 {expected}; restore it (git checkout, "
            "checkpoints/SHA256SUMS) or delete it to train it again"
        )
    return sidecar


def load_checkpoint(path: str | Path, arch: dict[str, Any] | None = None) -> dict[str, Any]:
    """Load a checkpoint written by :func:`save_checkpoint`, checked.

    Parameters
    ----------
    path : path
    arch : dict, optional
        The architecture the caller will load the weights into; if given and the
        checkpoint's differs, a :class:`CheckpointError` lists every difference.

    Raises
    ------
    CheckpointError
        Missing file; bytes that differ from the sidecar's ``weights_sha256`` (or no
        sidecar); not a windswarm checkpoint; another architecture; or NaN or inf in a
        tensor of the state (each named).
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: checkpoint not found")
    has_sidecar = sidecar_path(path).is_file()
    if has_sidecar:  # before unpickling: damaged bytes can load as wrong numbers
        check_bytes(path)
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
    if not has_sidecar:
        check_bytes(path)  # raises: the missing sidecar is named
    bad = nonfinite_tensors(payload.get("state", {}))
    if bad:
        raise CheckpointError(
            f"{path}: {len(bad)} tensor(s) of the checkpoint are NaN or inf; refusing to use "
            f"it:{_shown(bad)}"
        )
    return payload


# SACConfig keys that do not change the trained weights, left out of train_mismatch:
# where and how fast it runs (device, threads: the last bits of the arithmetic at most),
# the curves' cadence and the held-out evaluation (which draws from no training stream),
# and the resume cadence (a resumed run is byte-identical to an uninterrupted one)
UNTRAINED_KEYS = frozenset(
    {
        "device",
        "num_threads",
        "log_every",
        "checkpoint_every",
        "eval_every",
        "eval_envs",
        "eval_split",
        "snapshots",
    }
)
# the value a key had in every run whose sidecar predates it
RECORDED_BEFORE: dict[str, Any] = {"val_fields": 0, "graph_layers": 2}
# the same for the sidecar's swarm section
SWARM_RECORDED_BEFORE: dict[str, Any] = {"prediction_state": "measured", "reward_scale": 1.0}


def train_mismatch(
    trained: dict[str, Any], profile: dict[str, Any], ignore: frozenset[str] = frozenset()
) -> list[str]:
    """Training settings of a sidecar that differ from a profile's ``train`` section.

    Parameters
    ----------
    trained : dict
        The sidecar's ``train`` (``asdict(SACConfig)`` of the run).
    profile : dict
        ``asdict(SACConfig)`` of the profile's ``train`` section.
    ignore : set of str
        Further keys to leave out (the evaluation leaves out ``seed``: the workflow
        trains several).

    Returns
    -------
    list of str
        ``"train.gamma: trained 0.95, profile 0.99"`` for each key that changes the
        trained weights (all but :data:`UNTRAINED_KEYS`) and differs.
    """
    # JSON round trip so that tuples and lists compare equal
    a, b = json.loads(json.dumps(trained)), json.loads(json.dumps(profile))
    keys = sorted((set(a) | set(b)) - UNTRAINED_KEYS - set(ignore))
    missing = object()
    out = []
    for k in keys:
        found, want = a.get(k, RECORDED_BEFORE.get(k, missing)), b.get(k, missing)
        if found != want:
            show = lambda v: "(not recorded)" if v is missing else repr(v)  # noqa: E731
            out.append(f"train.{k}: trained {show(found)}, profile {show(want)}")
    return out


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
