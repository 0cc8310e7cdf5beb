"""Wind fields of a split (:mod:`windswarm.swarm.winds`)
====================================================

The dataset index ``index.csv`` records the ``split`` (``train`` or ``test``) of every
field; the files ``wind_{id:03d}.nc`` lie beside it. A *validation* split is carved out of
the recorded train fields without touching the index: :func:`validation_ids` picks
``val_fields`` of them from the profile's seed. With ``val_fields > 0``, ``"train"`` means
the recorded train fields less the validation ones (what SAC trains on) and ``"val"`` the
validation fields (training curves and design choices); ``"test"`` is never touched by
either and serves the frozen evaluation only.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from windswarm.wind.dataset import field_path, split_ids
from windswarm.wind.sampler import WindBank

SPLITS = ("train", "val", "test")
VAL_STREAM = 2**21  # keeps the validation draw apart from the test draw (2**20, WindConfig)


def validation_ids(train_ids: list[int], val_fields: int, seed: int) -> list[int]:
    """The validation fields: ``val_fields`` of the recorded ``train_ids``, drawn from ``seed``.

    Deterministic: the same ids, seed and count give the same fields, whatever the
    training seed (every model of a profile is validated on the same fields).

    Parameters
    ----------
    train_ids : list of int
        Ids of the recorded train split (``index.csv``).
    val_fields : int
        How many to hold out, count; 0 gives none.
    seed : int
        The profile's root seed.
    """
    train_ids = sorted(int(i) for i in train_ids)
    if not 0 <= val_fields < len(train_ids):
        raise ValueError(
            f"train.val_fields = {val_fields}: must be in [0, {len(train_ids)}) "
            f"(the recorded train split has {len(train_ids)} fields; some must remain to train on)"
        )
    rng = np.random.default_rng(np.random.SeedSequence([seed, VAL_STREAM]))
    return sorted(int(i) for i in rng.choice(train_ids, val_fields, replace=False))


def split_field_ids(data_dir: str | Path, split: str, val_fields: int = 0, seed: int = 0):
    """Ids of the fields of ``split`` (see the module docstring), in increasing order."""
    if split not in SPLITS:
        raise ValueError(f"split {split!r}: choose one of {', '.join(SPLITS)}")
    if split == "test":
        return sorted(split_ids(data_dir, "test"))
    train = sorted(split_ids(data_dir, "train"))
    val = validation_ids(train, val_fields, seed)
    if split == "val":
        if not val:
            raise ValueError("split 'val' is empty: set train.val_fields > 0 in the profile")
        return val
    return [i for i in train if i not in val]


def load_wind_split(
    data_dir: str | Path,
    split: str,
    device: str | torch.device = "cpu",
    val_fields: int = 0,
    seed: int = 0,
) -> WindBank:
    """A :class:`WindBank` of all fields of ``split``, in increasing id order.

    Parameters
    ----------
    data_dir : path
        Folder with ``index.csv`` and the wind files.
    split : {"train", "val", "test"}
    device : torch device
        Where the bank lives (the simulation runs there).
    val_fields, seed : int
        The validation split (:func:`validation_ids`); ``val_fields = 0``: none, and
        ``"train"`` is the whole recorded train split.
    """
    ids = split_field_ids(data_dir, split, val_fields, seed)
    return WindBank.from_files([field_path(i, data_dir) for i in ids], device=device)
