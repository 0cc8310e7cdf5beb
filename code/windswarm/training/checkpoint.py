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

Nothing non-finite is saved and nothing untrusted is unpickled: :func:`save_checkpoint`
refuses NaN or inf in any tensor of the state, naming each, and :func:`load_checkpoint`
checks the file's bytes against its sidecar's ``weights_sha256`` before it deserialises
anything, then loads it with ``torch.load(weights_only=True)`` (tensors and plain
containers: a pickled object that would run code is refused), and refuses a ``.pt`` and
sidecar of different runs or non-finite tensors. :func:`output_lock` keeps one writer per
output path. :func:`train_mismatch` lists the training settings of a sidecar that
differ from a profile's (:data:`UNTRAINED_KEYS` are left out: they do not change the
weights).

.. autosummary::

   save_checkpoint    atomic .pt + .json, refusing non-finite tensors
   load_checkpoint    load, check bytes, finiteness and architecture (clear error otherwise)
   load_actor         the deterministic policy of a checkpoint, for evaluation
   nonfinite_tensors  names of the tensors of a state with NaN or inf
   output_lock        one writer per output path (a second run names the holder's pid)
   train_mismatch     training settings of a sidecar that differ from a profile's
   CheckpointError
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import pickle
import re
import subprocess
import tempfile
from collections.abc import Iterator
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


class OutputBusyError(CheckpointError):
    """Another process holds the lock of an output path; the message names its pid."""


@contextlib.contextmanager
def output_lock(path: str | Path) -> Iterator[Path]:
    """Hold ``<path>.lock`` for as long as this process writes ``path``.

    One writer per output: a second run to the same path (``windswarm train`` or
    ``windswarm evaluate --out``) stops at once, naming the holder's pid, instead of both
    writing and one result silently replacing the other. The lock is an ``flock`` on the
    file, so a killed holder releases it; the file (git-ignored, ``*.lock``) is removed
    when the holder ends normally.

    Raises
    ------
    OutputBusyError
        The path is being written by another process.
    """
    lock = Path(path).with_name(Path(path).name + ".lock")
    lock.parent.mkdir(parents=True, exist_ok=True)
    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            raise OutputBusyError(
                f"{path}: another run is writing it (pid {holder}, lock {lock}); wait for it "
                "to end, or write to another path"
            ) from None
        try:  # the holder that just ended may have removed the file we opened: open anew
            same = os.fstat(fd).st_ino == os.stat(lock).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield lock
    finally:
        lock.unlink(missing_ok=True)  # while held: nobody else holds this file
        os.close(fd)


def _write_temp(path: Path, write) -> Path:
    """Write a temporary file beside ``path`` (fsync-ed) and return its path.

    Raises
    ------
    CheckpointError
        The write failed (a full disk, a file-size limit): names ``path`` and the cause;
        the temporary file is removed and an earlier ``path`` is kept.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
    except (OSError, RuntimeError) as exc:
        # torch.save reports a short write as "unexpected pos N vs M": name the file and
        # the likely causes instead
        Path(tmp).unlink(missing_ok=True)
        raise CheckpointError(
            f"{path}: not written: writing it failed ({_reason(exc)}); the disk may be full "
            "or a file-size limit (ulimit -f) reached"
            + (f"; {path} is kept as it was" if path.exists() else "")
        ) from exc
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return Path(tmp)


def _reason(exc: BaseException) -> str:
    """One line for a write error: the errno's text, else the message's last line."""
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    return lines[-1] if lines else type(exc).__name__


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


# the first bytes of the files a checkpoint could be confused with; reading them is not
# deserialisation, so a wind field given as a checkpoint is named before anything else
_MAGIC = {
    b"PK\x03\x04": "torch",  # torch.save's zip archive
    b"\x89HDF": "an HDF5 / netCDF-4 file (a wind field or an evaluation record?)",
    b"CDF\x01": "a netCDF-3 file (a wind field or an evaluation record?)",
    b"CDF\x02": "a netCDF-3 file (a wind field or an evaluation record?)",
    b"\x80\x02": "a bare pickle (torch.save(..., _use_new_zipfile_serialization=False))",
}


def _kind(path: Path) -> str:
    """``"torch"`` for a torch zip archive, else a description of what the file is."""
    with path.open("rb") as f:
        head = f.read(4)
    for magic, kind in _MAGIC.items():
        if head.startswith(magic):
            return kind
    return f"not a torch checkpoint (it starts with {head!r})"


def check_bytes(path: str | Path) -> dict[str, Any]:
    """Compare the sha256 of ``path`` with its sidecar's ``weights_sha256``.

    Reads the file's bytes and its JSON sidecar only: nothing is unpickled.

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
            f"{path}: its sidecar {side} is missing, so its bytes cannot be checked and the "
            "file is not unpickled; restore the sidecar beside it (git checkout, "
            "checkpoints/SHA256SUMS), or train it again into another path"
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
            "checkpoints/SHA256SUMS) or train it again into another path"
        )
    return sidecar


def _check_pair(path: Path, payload: dict[str, Any], sidecar: dict[str, Any]) -> None:
    """Refuse a ``.pt`` whose contents are not the run its sidecar describes.

    The bytes may be the sidecar's ``weights_sha256`` or, after a kill between the two
    renames of :func:`save_checkpoint`, its ``previous_weights_sha256``: an earlier save
    of the same run. Either way the run's training settings (seed included) and
    architecture must be the sidecar's, and only the current bytes may carry the
    sidecar's global step: two runs writing one path can no longer leave one run's
    weights under the other's sidecar.
    """
    current = sha256_file(path) == sidecar.get("weights_sha256")
    problems = []
    if "arch" in sidecar and payload.get("arch") != sidecar["arch"]:
        problems.append("architecture")
    saved = payload.get("state", {}).get("config")
    if saved is not None and "train" in sidecar:
        a, b = json.loads(json.dumps(saved, default=str)), sidecar["train"]
        # an earlier save of a resumed run may predate a change a resume allows
        free = frozenset() if current else RESUMABLE_CHANGES
        problems += [
            f"train.{k}: .pt {a.get(k)!r}, sidecar {b.get(k)!r}"
            for k in sorted(set(a) | set(b))
            if k not in free and a.get(k) != b.get(k)
        ]
    step = int(payload.get("global_step", -1))
    if current and step != int(sidecar.get("global_step", step)):
        problems.append(f"global step: .pt {step}, sidecar {sidecar.get('global_step')}")
    if not current and step > int(sidecar.get("global_step", step)):
        problems.append(
            f"global step: .pt {step}, after the sidecar's {sidecar.get('global_step')}"
        )
    if problems:
        raise CheckpointError(
            f"{path} and its sidecar {sidecar_path(path)} are not one run's (two runs wrote "
            "this path?): " + "; ".join(problems) + "; refusing the pair (train it again "
            "with --fresh, or restore both files)"
        )


def _unpickle(path: Path, map_location: str | torch.device = "cpu") -> Any:
    """``torch.load`` with ``weights_only=True``: tensors and plain containers, never code."""
    try:
        return torch.load(path, map_location=map_location, weights_only=True)
    except pickle.UnpicklingError as exc:
        # torch's message advises weights_only=False; only its reason is passed on
        found = re.search(r"WeightsUnpickler error: ([^.]*)", str(exc))
        lines = str(exc).strip().splitlines()
        why = found[1] if found else (lines[0] if lines else type(exc).__name__)
        raise CheckpointError(
            f"{path}: holds objects other than tensors and plain containers, which are never "
            f"unpickled here (torch.load weights_only=True refused it: {why})"
        ) from exc
    except Exception as exc:  # noqa: BLE001 - any reading failure is reported the same way
        raise CheckpointError(f"{path}: not a readable torch checkpoint ({exc})") from exc


def load_checkpoint(path: str | Path, arch: dict[str, Any] | None = None) -> dict[str, Any]:
    """Load a checkpoint written by :func:`save_checkpoint`, checked.

    Nothing is unpickled before it is trusted: the file's type is read from its first
    bytes, its sha256 is compared with its sidecar's (a missing sidecar is named), and
    only then is it loaded, with ``torch.load(weights_only=True)`` (tensors and plain
    containers; a pickled object that would run code is refused).

    Parameters
    ----------
    path : path
    arch : dict, optional
        The architecture the caller will load the weights into; if given and the
        checkpoint's differs, a :class:`CheckpointError` lists every difference.

    Raises
    ------
    CheckpointError
        Missing file; not a torch file (a wind field given as a checkpoint is named as
        one); no sidecar; bytes that differ from the sidecar's ``weights_sha256``; objects
        other than tensors and containers; weights and sidecar of different runs; not a
        windswarm checkpoint; another architecture; or NaN or inf in a tensor of the state
        (each named).
    """
    path = Path(path)
    if not path.is_file():
        what = "a folder, not a file" if path.is_dir() else "not found"
        raise CheckpointError(f"{path}: checkpoint {what}")
    kind = _kind(path)
    if kind != "torch":
        raise CheckpointError(f"{path}: not a windswarm checkpoint: {kind}")
    sidecar = check_bytes(path)  # before unpickling: damaged or foreign bytes stay bytes
    payload = _unpickle(path)
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not a windswarm SAC checkpoint (format {FORMAT!r})")
    _check_pair(path, payload, sidecar)
    if arch is not None and payload["arch"] != arch:
        diff = "\n  ".join(architecture_diff(payload["arch"], arch))
        raise CheckpointError(
            f"{path}: checkpoint is of model {payload['arch'].get('name')!r}, which does not "
            f"match the requested model {arch.get('name')!r}:\n  {diff}"
        )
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
    replay = Path(path).with_suffix(".replay.pt")  # x.resume.pt -> x.resume.replay.pt
    if "replay" not in state and replay.is_file():
        # a resume state saved before the replay moved into it: its replay file has no
        # sidecar, so it is loaded here, as tensors only (the caller never unpickles it)
        state["replay"] = _unpickle(replay)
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
