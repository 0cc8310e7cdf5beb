"""Batched torch sampling of a stack of wind fields (:mod:`windswarm.wind.bank`)
=============================================================================

:class:`WindBank` holds F fields on one grid and samples them for E environments at once,
in torch (any device) or, on the host, in a compiled numba kernel with the same rounding.
It is the simulator's sampler; torch and numba are imported here only, so that the NumPy
reader (:mod:`windswarm.wind.sampler`) needs neither. Import it as
``from windswarm.wind import WindBank`` (or from :mod:`windswarm.wind.sampler`, which
forwards it).

.. autosummary::

   WindBank
"""

from __future__ import annotations

import math
from pathlib import Path

import numba
import numpy as np
import torch

from windswarm.wind.sampler import (
    WindField,
    WindGridError,
    WindQueryError,
    _check_window,
    _close,
    _first_bad,
    _window_eps,
)


@numba.njit(cache=True)
def _interpolate(
    nodes, field_index, frame_size, k0, wt, xy, dx, dy, nx, ny, row, plane, zero, out
):  # pragma: no cover (compiled)
    # WindBank.sample's arithmetic robot by robot, each operation rounding as the torch op
    # it replaces (numba contracts no multiply-add): float64 weights, cast to the nodes'
    # dtype, times the 8 corners, summed one after the other from +0 (``zero``, of that
    # dtype) as torch's small-matrix bmm does. False for a field index outside the bank or
    # a position off the grid (non-finite).
    num_fields = nodes.shape[0] // frame_size
    wt_lo, wt_hi = 1 - wt, wt
    w = np.empty(8, dtype=nodes.dtype)
    for e in range(xy.shape[1]):
        if not 0 <= field_index[e] < num_fields:
            return False
        frame = field_index[e] * frame_size + k0 * plane
        for i in range(xy.shape[2]):
            gx, gy = xy[0, e, i] / dx, xy[1, e, i] / dy
            if not (math.isfinite(gx) and math.isfinite(gy)):
                return False
            ix, iy = math.floor(gx), math.floor(gy)
            wx, wy = gx - ix, gy - iy
            px0, py0 = 1 - wx, 1 - wy
            w_space = (py0 * px0, py0 * wx, wy * px0, wy * wx)
            for j in range(4):
                w[j] = wt_lo * w_space[j]
                w[j + 4] = wt_hi * w_space[j]
            node = frame + int(ix) % nx + (int(iy) % ny) * row  # Python's floor modulo
            corners = (node, node + 1, node + row, node + row + 1)
            for v in range(3):
                acc = zero
                for dk in range(2):
                    for j in range(4):
                        acc += w[4 * dk + j] * nodes[corners[j] + dk * plane, v]
                out[v, e, i] = acc
    return True


class WindBank:
    """A stack of F wind fields on one grid, sampled in batches (torch, or host arrays).

    Parameters
    ----------
    data : array-like, shape (F, T, 3, ny, nx)
        ``u``, ``v`` (m s-1) and ``p`` (Pa) of each field on frames ``t0 + k dt``.
    t0 : float
        Time of frame 0, s.
    dt : float
        Frame period, s.
    lx, ly : float
        Domain size, m. Grid spacing is ``lx / nx``, ``ly / ny``; node 0 sits at 0.
    ids : sequence of int, optional
        Dataset ids of the fields, for messages and records.
    device, dtype
        Where the stack lives.
    """

    def __init__(
        self,
        data: np.ndarray | torch.Tensor,
        t0: float,
        dt: float,
        lx: float,
        ly: float,
        ids: list[int] | None = None,
        device: str | torch.device = "cpu",
        dtype: torch.dtype = torch.float32,
    ) -> None:
        data = torch.as_tensor(data, dtype=dtype, device=device)
        if data.ndim != 5 or data.shape[2] != 3:
            raise ValueError(f"WindBank data must have shape (F, T, 3, ny, nx), got {data.shape}")
        if data.shape[1] < 2:
            raise ValueError("WindBank needs at least two frames to interpolate in time")
        self.data = data.contiguous()
        self.num_fields, self.num_frames, _, self.ny, self.nx = data.shape
        self.t0, self.dt, self.lx, self.ly = float(t0), float(dt), float(lx), float(ly)
        self.ids = list(ids) if ids is not None else list(range(self.num_fields))
        # (F*T*(ny+1)*(nx+1), 3): every node's (u, v, p) in one row, with row 0 and column 0
        # repeated after the last ones, so that a cell's four corners sit at fixed offsets
        # from its lower-left node and need no periodic wrap of their own
        F, T, ny, nx = self.num_fields, self.num_frames, self.ny, self.nx
        padded = torch.empty(F, T, ny + 1, nx + 1, 3, dtype=data.dtype, device=data.device)
        nodes = self.data.permute(0, 1, 3, 4, 2)  # (F, T, ny, nx, 3) view
        padded[:, :, :ny, :nx] = nodes
        padded[:, :, :ny, nx] = nodes[:, :, :, 0]
        padded[:, :, ny] = padded[:, :, 0]
        self._flat = padded.view(-1, 3)
        self._row = self.nx + 1  # rows of the padded frame: (ny + 1) x (nx + 1) nodes
        self._plane = (self.ny + 1) * self._row
        # offsets of the 8 corners (2 frames x 4 nodes) from the lower-left node of frame k0,
        # in the order of the weights below
        corners = [
            dk * self._plane + node for dk in (0, 1) for node in (0, 1, self._row, self._row + 1)
        ]
        self._corner_offsets = torch.tensor(corners, device=self.device)
        self._cells: dict[torch.dtype, torch.Tensor] = {}  # grid spacing (dx, dy) per dtype
        self._wrap = torch.tensor([self.nx, self.ny], device=self.device)
        self._host_flat: np.ndarray | None = None  # _flat in host memory, for sample_host
        self.used_files: list[dict[str, object]] = []
        """Files :meth:`from_files` loaded, checked against their index (file, bytes, sha256)."""

    @property
    def t_end(self) -> float:
        """Time of the last frame, s."""
        return self.t0 + (self.num_frames - 1) * self.dt

    @property
    def device(self) -> torch.device:
        return self.data.device

    def to(self, device: str | torch.device) -> WindBank:
        bank = WindBank(self.data, self.t0, self.dt, self.lx, self.ly, self.ids, device)
        bank.used_files = self.used_files
        return bank

    @classmethod
    def from_files(
        cls,
        paths: list[str | Path],
        device: str | torch.device = "cpu",
        domain_length: float | None = None,
    ) -> WindBank:
        """Load whole fields from ``wind_*.nc`` files on one periodic grid and one set of frames.

        Parameters
        ----------
        paths : list of str or Path
            Wind files (at least one).
        device
            Where the stack lives.
        domain_length : float, optional
            Side of the domain the caller expects, m; a file on another domain is refused.

        Raises
        ------
        WindGridError
            Naming the file: no file given, a file whose coordinates are not the periodic
            grid of its recorded domain, whose grid, domain or frames differ from the first
            file's, or that holds non-finite values (naming the variable and frame).
        WindFileError
            A file that is missing, unreadable, lacks a variable, is in other units
            (:class:`~windswarm.wind.dataset.WindUnitsError`) or, beside an ``index.csv``,
            is not the recorded file (size and sha256, :func:`.dataset.check_against_index`).
        """
        from windswarm.wind.dataset import check_against_index

        paths = list(paths)
        if not paths:
            raise WindGridError("WindBank.from_files: no wind file given (empty list)")
        fields = [WindField.open(p) for p in paths]  # units checked: named first
        # a file beside an index must be the recorded one (its size and sha256), so that a
        # copied-in or altered file is refused before it is simulated in
        used = check_against_index(paths)
        ref, ref_path = fields[0], paths[0]
        for f, p in zip(fields, paths, strict=True):
            if domain_length is not None and not _close(f.lx, domain_length):
                raise WindGridError(
                    f"{p}: domain {f.lx:g} m x {f.ly:g} m, expected {domain_length:g} m"
                )
            problems = ref.differences(f)
            if problems:
                raise WindGridError(f"{p}: {'; '.join(problems)} (first file {ref_path})")
            f.check_finite(str(p))
        data = np.stack([f.data for f in fields])
        ids = [f.field_id for f in fields]
        bank = cls(data, ref.t0, ref.dt, ref.lx, ref.ly, ids=ids, device=device)
        bank.used_files = used
        return bank

    def sample(self, field_index: torch.Tensor, t: torch.Tensor, xy: torch.Tensor) -> torch.Tensor:
        """Interpolate u, v, p at robot positions.

        Parameters
        ----------
        field_index : LongTensor, shape (E,)
            Field of each environment, in ``range(num_fields)``.
        t : Tensor, shape (E,), or float
            Time of each environment, s; must lie in ``[t0, t_end]``. A Python float with
            float64 positions takes a path with fewer tensor ops and the same result, on the
            CPU the compiled one of :meth:`sample_host`.
        xy : Tensor, shape (E, n, 2)
            Positions, m; wrapped periodically into the domain.

        Returns
        -------
        Tensor, shape (E, n, 3)
            ``u``, ``v`` in m s-1 and ``p`` in Pa.
        """
        if xy.ndim != 3 or xy.shape[-1] != 2:
            raise WindQueryError(
                f"WindBank.sample: xy must have shape (E, n, 2), got {tuple(xy.shape)}"
            )
        E, n, _ = xy.shape
        field_index = torch.as_tensor(field_index, device=xy.device).long().expand(E)
        if isinstance(t, (int, float)) and xy.dtype == torch.float64 and xy.device.type == "cpu":
            # the host path does the same operations in the same order, with less overhead
            out = self.sample_host(field_index.numpy(), t, xy.detach().numpy().transpose(2, 0, 1))
            return torch.from_numpy(np.ascontiguousarray(out.transpose(1, 2, 0)))
        t, w_time, frame = self._frame_weights(field_index, t, xy)
        self._check_query(field_index, t, xy)
        return self._trilinear(frame, w_time, xy)

    def _frame_weights(
        self, field_index: torch.Tensor, t: torch.Tensor | float, xy: torch.Tensor
    ) -> tuple[torch.Tensor | float, torch.Tensor, torch.Tensor]:
        """The query's time checked, its two frames' weights and first flat node index.

        Returns ``t`` (a float, or a tensor of shape (E,)), the weights of the frames
        before and after it (shape (2,), or (2, E n) per robot) and the index of the
        earlier frame's first node in the flat store (shape (E,)).
        """
        E, n, _ = xy.shape
        eps = _window_eps(self.t_end)
        if isinstance(t, (int, float)) and xy.dtype == torch.float64:
            # one time for all environments (what the env asks): the frame and its weight in
            # Python floats, which round as the float64 tensor ops of the general path do
            t = float(t)
            if not (math.isfinite(t) and self.t0 - eps <= t <= self.t_end + eps):
                self._raise_bad_query(field_index, t, xy)
            s = min(max((t - self.t0) / self.dt, 0.0), self.num_frames - 1.0)
            k0 = min(math.floor(s), self.num_frames - 2)
            wt = s - k0
            w_time = torch.tensor([1 - wt, wt], dtype=xy.dtype, device=xy.device)
            frame = field_index * (self.num_frames * self._plane) + k0 * self._plane  # (E,)
        else:
            t = torch.as_tensor(t, dtype=xy.dtype, device=xy.device).expand(E)
            t_lo, t_hi = torch.aminmax(t)
            t_min, t_max = torch.stack([t_lo, t_hi]).tolist()
            if not (self.t0 - eps <= t_min and t_max <= self.t_end + eps):  # False for NaN
                self._raise_bad_query(field_index, t, xy)
            s = ((t - self.t0) / self.dt).clamp(0, self.num_frames - 1)
            k0 = s.floor().long().clamp(max=self.num_frames - 2)
            wt = s - k0
            w_time = torch.stack([1 - wt, wt]).repeat_interleave(n, dim=1)  # (2, E n)
            frame = (field_index * self.num_frames + k0) * self._plane
        return t, w_time, frame

    def _check_query(
        self, field_index: torch.Tensor, t: torch.Tensor | float, xy: torch.Tensor
    ) -> None:
        """Raise :class:`WindQueryError` naming the fault for a non-finite or bad-field query."""
        # NaN or inf in xy make the sum non-finite, and the slow path names the fault; one host
        # sync (a GPU run pays it once per call), on the CPU with the field range from NumPy,
        # which is cheaper than torch for a few indices
        if xy.device.type == "cpu":
            fi = field_index.numpy()
            f_min, f_max = fi.min(), fi.max()
            xy_sum = xy.sum().item()
        else:
            f_lo, f_hi = torch.aminmax(field_index)
            stats = torch.stack([xy.sum(), f_lo.to(xy.dtype), f_hi.to(xy.dtype)])
            xy_sum, f_min, f_max = stats.tolist()
        if not (math.isfinite(xy_sum) and 0 <= f_min and f_max < self.num_fields):
            self._raise_bad_query(field_index, t, xy)

    def _trilinear(
        self, frame: torch.Tensor, w_time: torch.Tensor, xy: torch.Tensor
    ) -> torch.Tensor:
        """Trilinear interpolation (two frames, four nodes each) at ``xy``: (E, n, 3)."""
        E, n, _ = xy.shape
        cell = self._cells.get(xy.dtype)
        if cell is None:
            cell = torch.tensor([self.lx / self.nx, self.ly / self.ny], dtype=xy.dtype)
            cell = self._cells.setdefault(xy.dtype, cell.to(xy.device))
        # axis-major (2, E n): the small dimensions outermost, so that every op below runs
        # over contiguous robots instead of broadcasting along a short innermost dimension
        g = xy.reshape(E * n, 2).t().contiguous() / cell[:, None]  # (2, E n) grid cells
        i0 = g.floor()
        w = g - i0  # (2, E n) weights of the right / upper nodes
        i0 = i0.long().remainder(self._wrap[:, None])
        node = i0[0] + i0[1] * self._row  # (E n,) lower-left node in the padded frame
        base = (node.view(E, n) + frame[:, None]).view(E * n, 1)
        flat = base + self._corner_offsets  # (E n, 8)
        corners = self._flat.index_select(0, flat.view(-1)).view(E * n, 8, 3)
        # bilinear weights (1 - wx)(1 - wy), wx (1 - wy), (1 - wx) wy, wx wy, then times the
        # frame weights (1 - wt), wt: (2, 4, E n) -> (8, E n), the order of the corners
        pair_x, pair_y = torch.stack([1 - w, w], dim=1)  # (2, E n) each: (1 - w, w)
        w_space = (pair_y[:, None] * pair_x[None, :]).view(1, 4, E * n)
        weights = (w_time.view(2, 1, -1) * w_space).view(8, E * n).to(corners.dtype)
        # the contraction einsum("enc,encv->env") did before, as the same batched product
        return torch.bmm(weights.t().unsqueeze(1), corners).view(E, n, 3)

    def sample_host(self, field_index: np.ndarray, t: float, xy: np.ndarray) -> np.ndarray:
        """:meth:`sample` on the host in NumPy arrays stored component first, for one time.

        The same floating-point operations in the same order as the torch path, so the same
        bits (a compiled kernel; the 8 corners summed one after the other, as
        torch's small-matrix ``bmm`` does). A bank on another device keeps one host copy of
        its nodes.

        Parameters
        ----------
        field_index : ndarray of int, shape (E,)
            Field of each environment, in ``range(num_fields)``.
        t : float
            Time of every environment, s, in ``[t0, t_end]``.
        xy : ndarray of float64, shape (2, E, n)
            Positions, x then y, m; wrapped periodically into the domain.

        Returns
        -------
        ndarray, shape (3, E, n), of the bank's dtype
            ``u``, ``v`` in m s-1 and ``p`` in Pa.
        """
        _, E, n = xy.shape
        t = float(t)
        fi = np.asarray(field_index, dtype=np.int64)
        if fi.shape != (E,):
            fi = np.broadcast_to(fi, (E,))
        if self._host_flat is None:
            self._host_flat = self._flat.cpu().numpy()
        out = np.empty((3, E, n), dtype=self._host_flat.dtype)  # u, v and p planes
        eps = _window_eps(self.t_end)
        if math.isfinite(t) and self.t0 - eps <= t <= self.t_end + eps:
            s = min(max((t - self.t0) / self.dt, 0.0), self.num_frames - 1.0)
            k0 = min(math.floor(s), self.num_frames - 2)
            frame_size, cell = self.num_frames * self._plane, (self.lx / self.nx, self.ly / self.ny)
            args = (fi, frame_size, k0, s - k0, xy, *cell, self.nx, self.ny, self._row)
            zero = self._host_flat.dtype.type(0)
            if _interpolate(self._host_flat, *args, self._plane, zero, out):
                return out
        xy_t = torch.from_numpy(xy.transpose(1, 2, 0))
        self._raise_bad_query(torch.from_numpy(np.array(fi)), t, xy_t)
        raise WindQueryError(
            f"WindBank.sample: positions xy overflow the {self.nx} x {self.ny} grid"
        )

    def _raise_bad_query(
        self, field_index: torch.Tensor, t: torch.Tensor | float, xy: torch.Tensor
    ) -> None:
        name = "WindBank.sample"
        t = torch.as_tensor(t, dtype=xy.dtype).expand(xy.shape[0])  # t may be a float
        t_np = t.detach().cpu().double().numpy()
        if not np.isfinite(t_np).all():
            raise WindQueryError(f"{name}: time t has {_first_bad(t_np)}")
        xy_np = xy.detach().cpu().double().numpy()
        if not np.isfinite(xy_np).all():
            raise WindQueryError(f"{name}: positions xy have {_first_bad(xy_np)}")
        fi = field_index.detach().cpu().numpy()
        bad = np.flatnonzero((fi < 0) | (fi >= self.num_fields))
        if bad.size:
            raise WindQueryError(
                f"{name}: field_index {int(fi[bad[0]])} (environment {int(bad[0])}) is outside "
                f"0 .. {self.num_fields - 1}, the {self.num_fields} field(s) of the bank"
            )
        _check_window(float(t_np.min()), float(t_np.max()), self.t0, self.t_end, name)
        # only a finite sum that overflowed gets here: the positions are all finite
