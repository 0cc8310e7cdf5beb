"""Frame windows of the wind fields as a PyTorch dataset (:mod:`windswarm.wind.frames`)
=====================================================================================

For learned models of the flow (super-resolution, forecasting, surrogates): every window of
``frames`` consecutive stored frames of every field of a split, as a tensor laid out
``(T, C, H, W)`` (time, variable, y, x), like The Well's and xbatcher's batches. A
:class:`torch.utils.data.DataLoader` stacks them to ``(B, T, C, H, W)``.

Windows start every ``stride`` frames; within a window, frames are ``step`` stored frames
apart (``step = 2``: 0.2 s). Values are read from the netCDF files on access (one window
at a time, never the whole split), in the files' units (m s-1, Pa, s-1). Each worker
process opens its own file handles.

.. autosummary::

   WindFrames
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import Dataset

from windswarm.wind.catalog import select_ids
from windswarm.wind.dataset import field_path, open_field


class WindFrames(Dataset):
    """Windows of ``frames`` frames of the fields of one split, each a ``(T, C, H, W)`` tensor.

    Parameters
    ----------
    data_dir : str or Path
        Folder with ``index.csv`` and the wind files.
    split : {"train", "test"}, optional
        Fields of this split of the index (default: all; ``ids`` overrides it).
    frames : int
        Frames per window, ``T``.
    stride : int
        Stored frames between the starts of consecutive windows of a field.
    step : int
        Stored frames between the frames of one window (1: every 0.1 s).
    variables : sequence of str
        Channels ``C``, in order (default ``u``, ``v``, ``p``).
    ids : list of int, optional
        These fields only.
    dtype : torch.dtype
        Dtype of the tensors (the files hold float32).

    Raises
    ------
    ValueError
        A window longer than the stored frames, a non-positive ``frames``, ``stride`` or
        ``step``, or an unknown variable (naming the file).
    WindFileError
        As :func:`windswarm.wind.open_dataset` (missing index, file or split).
    """

    def __init__(
        self,
        data_dir: str | Path = "wind_data",
        split: str | None = None,
        frames: int = 4,
        stride: int = 1,
        step: int = 1,
        variables: tuple[str, ...] = ("u", "v", "p"),
        ids: list[int] | None = None,
        dtype: torch.dtype = torch.float32,
    ) -> None:
        for name, value in (("frames", frames), ("stride", stride), ("step", step)):
            if int(value) != value or value < 1:
                raise ValueError(f"WindFrames: {name} must be a positive integer, got {value!r}")
        self.ids = select_ids(data_dir, split=split, ids=ids)
        self.paths = [field_path(i, data_dir) for i in self.ids]
        self.frames, self.stride, self.step = int(frames), int(stride), int(step)
        self.variables, self.dtype = tuple(variables), dtype
        with open_field(self.paths[0]) as ds:
            missing = [v for v in self.variables if v not in ds.variables]
            if missing:
                raise ValueError(f"{self.paths[0]}: no variable(s) {missing}")
            self.n_stored = ds.sizes["time"]
            self.time = ds["time"].values.astype(np.float64)  # s, from the episode start
        span = (self.frames - 1) * self.step + 1
        if span > self.n_stored:
            raise ValueError(
                f"WindFrames: a window of {self.frames} frames {self.step} apart spans {span} "
                f"stored frames; {self.paths[0]} has {self.n_stored}"
            )
        self.per_field = (self.n_stored - span) // self.stride + 1
        self._open: dict[int, object] = {}
        self._pid = os.getpid()

    def __len__(self) -> int:
        return len(self.ids) * self.per_field

    def window(self, index: int) -> tuple[int, np.ndarray]:
        """Field id and stored frame indices of window ``index``."""
        if not 0 <= index < len(self):
            raise IndexError(f"WindFrames: window {index} outside 0 .. {len(self) - 1}")
        field, k = divmod(index, self.per_field)
        start = k * self.stride
        return self.ids[field], np.arange(start, start + self.frames * self.step, self.step)

    def times(self, index: int) -> np.ndarray:
        """Times of the frames of window ``index``, s."""
        return self.time[self.window(index)[1]]

    def _dataset(self, position: int):
        if os.getpid() != self._pid:  # a DataLoader worker: handles are not shared
            self._open, self._pid = {}, os.getpid()
        if position not in self._open:
            self._open[position] = open_field(self.paths[position])
        return self._open[position]

    def __getitem__(self, index: int) -> torch.Tensor:
        field_id, frames = self.window(index)
        ds = self._dataset(self.ids.index(field_id))
        first, last = int(frames[0]), int(frames[-1]) + 1
        chunk = [ds[name][first : last : self.step].values for name in self.variables]  # (T, H, W)
        return torch.from_numpy(np.stack(chunk, axis=1)).to(self.dtype)  # (T, C, H, W)

    def close(self) -> None:
        """Close the open files."""
        for ds in self._open.values():
            ds.close()
        self._open = {}
