"""Wind fields of a split (:mod:`windswarm.swarm.winds`)
====================================================

The dataset index ``wind_data/index.csv`` lists every field with its ``id``, ``seed``
and ``split`` (``train`` or ``test``); the files are ``wind_{id:03d}.nc`` beside it.
"""

from __future__ import annotations

import csv
from pathlib import Path

import torch

from windswarm.wind.sampler import WindBank

SPLITS = ("train", "test")


def split_ids(index_csv: str | Path, split: str) -> list[int]:
    """Ids of the fields of ``split`` in an index file, in increasing order."""
    if split not in SPLITS:
        raise ValueError(f"split {split!r}: choose one of {', '.join(SPLITS)}")
    with open(index_csv, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if rows and not {"id", "split"} <= set(rows[0]):
        raise ValueError(f"{index_csv}: needs columns 'id' and 'split'")
    ids = sorted(int(row["id"]) for row in rows if row["split"] == split)
    if not ids:
        raise ValueError(f"{index_csv}: no field of split {split!r}")
    return ids


def load_wind_split(
    data_dir: str | Path, split: str, device: str | torch.device = "cpu"
) -> WindBank:
    """A :class:`WindBank` of all fields of ``split``, read from ``data_dir``.

    Parameters
    ----------
    data_dir : path
        Folder with ``index.csv`` and the ``wind_{id:03d}.nc`` files.
    split : {"train", "test"}
    device : torch device
        Where the bank lives (the simulation runs there).
    """
    data_dir = Path(data_dir)
    ids = split_ids(data_dir / "index.csv", split)
    return WindBank.from_files([data_dir / f"wind_{i:03d}.nc" for i in ids], device=device)
