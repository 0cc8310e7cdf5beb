"""Wind fields of a split (:mod:`windswarm.swarm.winds`)
====================================================

The dataset index ``index.csv`` records the ``split`` (``train`` or ``test``) of every
field; the files ``wind_{id:03d}.nc`` lie beside it.
"""

from __future__ import annotations

from pathlib import Path

import torch

from windswarm.wind.dataset import field_path, split_ids
from windswarm.wind.sampler import WindBank

SPLITS = ("train", "test")


def load_wind_split(
    data_dir: str | Path, split: str, device: str | torch.device = "cpu"
) -> WindBank:
    """A :class:`WindBank` of all fields of ``split``, in increasing id order.

    Parameters
    ----------
    data_dir : path
        Folder with ``index.csv`` and the wind files.
    split : {"train", "test"}
    device : torch device
        Where the bank lives (the simulation runs there).
    """
    if split not in SPLITS:
        raise ValueError(f"split {split!r}: choose one of {', '.join(SPLITS)}")
    ids = sorted(split_ids(data_dir, split))
    return WindBank.from_files([field_path(i, data_dir) for i in ids], device=device)
