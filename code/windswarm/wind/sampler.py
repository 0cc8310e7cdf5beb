"""Sampling wind fields at robot positions (:mod:`windswarm.wind.sampler`)
========================================================================

The stored fields live on a periodic grid ``x_i = i dx``, ``y_j = j dy`` of a
``lx`` x ``ly`` domain and on frames ``t_k = t0 + k dt``. A query at time ``t`` and
point ``(x, y)`` is interpolated bilinearly in space, with periodic wrap-around,
and linearly in time. Both samplers are exact at grid nodes and for fields that
are linear between nodes.

.. autosummary::

   interp_periodic  the same interpolation on a plain ``xarray.Dataset`` (any variables)
   WindField        one field; NumPy and torch queries of any shape
   WindBank         a stack of fields on one grid; batched torch queries for E environments
                    (:mod:`.bank`; torch and numba are imported only when it is used)

This module needs NumPy only: :class:`WindField` and :func:`interp_periodic` work in a
light install without torch or numba.

Bad queries are refused, never answered with NaN: a non-finite time or position, a time
outside the stored window or a field index outside the bank raises
:class:`WindQueryError`, in the NumPy and the torch path alike, naming the argument and
its first offending element. Files that do not share one periodic grid, domain and set of
frames raise :class:`WindGridError` naming the file.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # torch only for annotations: the NumPy path must not import it
    import torch

    from windswarm.wind.bank import WindBank

VARIABLES = ("u", "v", "p")
GRID_RTOL = 1e-6  # relative tolerance of coordinate, domain and frame checks (float32 files)


class WindQueryError(ValueError):
    """A query the sampler refuses: non-finite or out-of-window time, non-finite position,
    or a field index outside the bank. The message names the argument and the first
    offending element."""


class WindGridError(ValueError):
    """Wind files the sampler cannot use: none, not one periodic grid, domain and set of
    frames, or non-finite values. The message names the file."""


def _window_eps(t_end: float) -> float:
    # small slack so that t_end itself, reached by summing float steps, is accepted
    return 1e-6 * max(1.0, abs(t_end))


def _check_window(t_min: float, t_max: float, t0: float, t_end: float, name: str) -> None:
    eps = _window_eps(t_end)
    if t_min < t0 - eps or t_max > t_end + eps:
        raise WindQueryError(
            f"{name}: query time(s) in [{t_min:.6g}, {t_max:.6g}] s fall outside the stored "
            f"window [{t0:.6g}, {t_end:.6g}] s"
        )


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= GRID_RTOL * max(1.0, abs(a), abs(b))


def _first_bad(values: np.ndarray) -> str:
    """Index and value of the first non-finite element of ``values``, for messages."""
    where = np.argwhere(~np.isfinite(values))[0]
    index = tuple(int(i) for i in where)
    return (
        f"{int((~np.isfinite(values)).sum())} non-finite value(s), first {values[index]} at {index}"
    )


def _seconds(ds) -> np.ndarray:
    """Frame times in s: ``time`` as windswarm opens it, or ``time_s`` when xarray decoded
    ``time`` into datetimes (plain ``xarray.open_dataset``)."""
    time = ds["time"].values
    if np.issubdtype(time.dtype, np.datetime64) and "time_s" in ds.coords:
        time = ds["time_s"].values
    elif np.issubdtype(time.dtype, np.datetime64):
        time = (time - time[0]) / np.timedelta64(1, "s")
    return np.asarray(time, dtype=np.float64)


def _grid(ds) -> tuple[str, float, float, float, float]:
    """(source, t0, dt, lx, ly) of one field, its grid and frames checked."""
    source = ds.encoding.get("source", "<dataset>")
    missing = [a for a in ("domain_length_x_m", "domain_length_y_m") if a not in ds.attrs]
    if missing:
        raise WindGridError(f"{source}: attribute(s) {', '.join(missing)} missing")
    lx, ly = float(ds.attrs["domain_length_x_m"]), float(ds.attrs["domain_length_y_m"])
    for axis, length in (("x", lx), ("y", ly)):
        coord = ds[axis].values.astype(np.float64)
        n = coord.size
        periodic = np.arange(n) * (length / n)
        if not np.allclose(coord, periodic, rtol=0, atol=GRID_RTOL * length):
            raise WindGridError(
                f"{source}: {axis} coordinate [{coord[0]:g} .. {coord[-1]:g}] m ({n} nodes) "
                f"is not the periodic grid of the recorded {length:g} m domain "
                f"[0 .. {periodic[-1]:g}] m (node i at i * {length / n:g} m)"
            )
    time = _seconds(ds)
    if time.size < 2:
        raise WindGridError(f"{source}: {time.size} frame(s); the sampler needs two or more")
    dt = float(ds.attrs.get("frame_period_s", time[1] - time[0]))
    steps = np.diff(time)
    if not np.allclose(steps, dt, rtol=0, atol=GRID_RTOL * max(1.0, abs(time[-1]))):
        k = int(np.argmax(np.abs(steps - dt)))
        raise WindGridError(
            f"{source}: frames are not every {dt:g} s (frame {k} to {k + 1}: {steps[k]:g} s)"
        )
    return source, float(time[0]), dt, lx, ly


def _check_query(t, x, y, t0: float, t_end: float, name: str) -> None:
    """WindQueryError naming a non-finite time or position, or a time outside the window."""
    t, x, y = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (t, x, y)))
    for label, values in (("time t", t), ("position x", x), ("position y", y)):
        if not np.isfinite(values).all():
            raise WindQueryError(f"{name}: {label} has {_first_bad(values)}")
    _check_window(float(t.min()), float(t.max()), t0, t_end, name)


def periodic_interp(values, t0: float, dt: float, lx: float, ly: float, t, x, y) -> np.ndarray:
    """Bilinear (periodic) in space and linear in time interpolation of one variable.

    The arithmetic of :meth:`WindField.sample`, which calls it: the same bits.

    Parameters
    ----------
    values : ndarray, shape (T, ny, nx)
        One variable on frames ``t0 + k dt`` and nodes ``x_i = i lx / nx``, ``y_j = j ly / ny``.
    t0, dt : float
        Time of frame 0 and frame period, s.
    lx, ly : float
        Domain size, m; positions wrap periodically.
    t, x, y : array-like
        Query times (s, inside the stored window, checked by the callers) and positions
        (m), broadcast together.

    Returns
    -------
    ndarray
        float64 values in the broadcast shape, in the variable's units.
    """
    t, x, y = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (t, x, y)))
    T, ny, nx = values.shape
    s = np.clip((t - t0) / dt, 0, T - 1)
    k0 = np.minimum(np.floor(s).astype(np.int64), T - 2)
    wt = s - k0
    gx, gy = x / (lx / nx), y / (ly / ny)
    ix0, iy0 = np.floor(gx), np.floor(gy)
    wx, wy = gx - ix0, gy - iy0
    ix0 = ix0.astype(np.int64) % nx
    iy0 = iy0.astype(np.int64) % ny
    ix1, iy1 = (ix0 + 1) % nx, (iy0 + 1) % ny
    val = 0.0
    for dk, w_t in ((0, 1.0 - wt), (1, wt)):
        k = k0 + dk
        bottom = values[k, iy0, ix0] + wx * (values[k, iy0, ix1] - values[k, iy0, ix0])
        top = values[k, iy1, ix0] + wx * (values[k, iy1, ix1] - values[k, iy1, ix0])
        val = val + w_t * (bottom + wy * (top - bottom))
    return np.asarray(val)


def interp_periodic(ds, t, x, y, variables=VARIABLES) -> dict[str, np.ndarray]:
    """Sample a wind file opened with plain xarray (or :func:`~windswarm.wind.open_field`).

    ``xarray.Dataset.interp`` does not wrap around the periodic domain; this does, with the
    sampler's arithmetic (bit-identical to :meth:`WindField.sample`).

    Parameters
    ----------
    ds : xarray.Dataset
        One field: variables on (time, y, x), the ``domain_length_x_m`` /
        ``domain_length_y_m`` attributes, time in s (``time_s`` is used when ``time`` is
        decoded as datetimes).
    t, x, y : array-like
        Times (s, from the episode start) and positions (m), broadcast together.
    variables : sequence of str
        Variables to sample (default ``u``, ``v``, ``p``).

    Returns
    -------
    dict of str to ndarray
        Each variable in the broadcast shape, float64, in its units.

    Raises
    ------
    WindGridError, WindQueryError
        As :meth:`WindField.from_dataset` and :meth:`WindField.sample`.
    """
    source, t0, dt, lx, ly = _grid(ds)
    t_end = t0 + (ds.sizes["time"] - 1) * dt
    _check_query(t, x, y, t0, t_end, source)
    return {name: periodic_interp(ds[name].values, t0, dt, lx, ly, t, x, y) for name in variables}


class WindField:
    """One wind field, sampled with NumPy or torch at arbitrary times and points.

    Parameters
    ----------
    data : ndarray, shape (T, 3, ny, nx)
        ``u``, ``v`` (m s-1) and ``p`` (Pa) on frames ``t0 + k dt``.
    t0, dt : float
        Time of frame 0 and frame period, s.
    lx, ly : float
        Domain size, m.
    field_id : int
        Dataset id, for messages.
    """

    def __init__(
        self, data: np.ndarray, t0: float, dt: float, lx: float, ly: float, field_id: int = -1
    ) -> None:
        data = np.asarray(data)
        if data.ndim != 4 or data.shape[1] != 3:
            raise ValueError(f"WindField data must have shape (T, 3, ny, nx), got {data.shape}")
        self.data = data
        self.t0, self.dt, self.lx, self.ly = float(t0), float(dt), float(lx), float(ly)
        self.field_id = int(field_id)
        self._bank: WindBank | None = None

    @property
    def t_end(self) -> float:
        """Time of the last frame, s."""
        return self.t0 + (self.data.shape[0] - 1) * self.dt

    @classmethod
    def from_dataset(cls, ds) -> WindField:  # ds: xarray.Dataset
        """Build from a dataset opened with :func:`windswarm.wind.open_field` (loads it).

        Raises
        ------
        WindGridError
            Naming the file when its coordinates are not the periodic grid ``x_i = i lx / nx``
            (node 0 at 0, no repeated seam node) of its recorded domain, or its frames are
            not evenly ``frame_period_s`` apart.
        """
        source, t0, dt, lx, ly = _grid(ds)
        data = np.stack([ds[name].values for name in VARIABLES], axis=1)
        return cls(data, t0=t0, dt=dt, lx=lx, ly=ly, field_id=int(ds.attrs.get("field_id", -1)))

    def differences(self, other: WindField) -> list[str]:
        """What differs between this field's grid, domain and frames and ``other``'s."""
        T, _, ny, nx = self.data.shape
        To, _, nyo, nxo = other.data.shape
        problems = []
        if (ny, nx) != (nyo, nxo):
            problems.append(f"grid {nxo} x {nyo} instead of {nx} x {ny}")
        if not (_close(self.lx, other.lx) and _close(self.ly, other.ly)):
            problems.append(
                f"domain {other.lx:g} m x {other.ly:g} m instead of {self.lx:g} m x {self.ly:g} m"
            )
        if T != To or not _close(self.t0, other.t0) or not _close(self.dt, other.dt):
            problems.append(
                f"frames ({To} from {other.t0:g} s every {other.dt:g} s) instead of "
                f"({T} from {self.t0:g} s every {self.dt:g} s)"
            )
        return problems

    def check_finite(self, source: str) -> None:
        """Raise WindGridError naming ``source``, the variable and the first non-finite frame."""
        finite = np.isfinite(self.data).all(axis=(2, 3))  # (T, 3)
        if not finite.all():
            k, c = (int(i) for i in np.argwhere(~finite)[0])
            raise WindGridError(
                f"{source}: variable {VARIABLES[c]} has non-finite values at frame {k} "
                f"(t = {self.t0 + k * self.dt:g} s)"
            )

    @classmethod
    def open(cls, path_or_id: str | Path | int, data_dir: str | Path | None = None) -> WindField:
        """Open ``wind_{id:03d}.nc`` (or a path) and load it whole."""
        from windswarm.wind.dataset import open_field

        with open_field(path_or_id, data_dir=data_dir) as ds:
            return cls.from_dataset(ds)

    def sample(self, t, x, y) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """NumPy query; ``t`` (s), ``x``, ``y`` (m) broadcast together.

        Returns
        -------
        u, v, p : ndarray
            Wind components in m s-1 and pressure in Pa, in the broadcast shape.
        """
        _check_query(t, x, y, self.t0, self.t_end, f"field {self.field_id}")
        args = (self.t0, self.dt, self.lx, self.ly, t, x, y)
        u, v, p = (periodic_interp(self.data[:, c], *args) for c in range(3))
        return u, v, p

    def sample_torch(self, t: torch.Tensor, xy: torch.Tensor) -> torch.Tensor:
        """Torch query: ``t`` scalar (s), ``xy`` (..., 2) in m; returns (..., 3) = u, v, p."""
        import torch

        from windswarm.wind.bank import WindBank

        if self._bank is None or self._bank.device != xy.device:
            self._bank = WindBank(
                self.data[None],
                self.t0,
                self.dt,
                self.lx,
                self.ly,
                ids=[self.field_id],
                device=xy.device,
            )
        if not bool(torch.isfinite(xy).all()):  # named in the caller's shape, not the flat one
            bad = _first_bad(xy.detach().cpu().double().numpy())
            raise WindQueryError(f"field {self.field_id}: positions xy have {bad}")
        flat = xy.reshape(1, -1, 2)
        out = self._bank.sample(torch.zeros(1, dtype=torch.long), torch.as_tensor(t), flat)
        return out.reshape(*xy.shape[:-1], 3)


def __getattr__(name: str):
    # WindBank lives in .bank (torch, numba); forwarded here for the simulator's imports
    if name == "WindBank":
        from windswarm.wind.bank import WindBank

        return WindBank
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
