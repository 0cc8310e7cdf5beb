"""Progress lines, training curves and finiteness checks (:mod:`windswarm.training.progress`)
==========================================================================================

.. autosummary::

   Progress        rate (transitions/s, updates/s, node-samples/s) and ETA lines
   CurveWriter     the training-curve CSV, one row per log interval, rows kept for resuming
   check_finite    stop with an error naming the tensor and the step
"""

from __future__ import annotations

import csv
import math
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import torch

COLUMNS = (
    "global_step",
    "episodes",
    "charts/episode_return",
    "charts/eval_position_error",
    "losses/qf_loss",
    "losses/qf1_loss",
    "losses/qf2_loss",
    "losses/qf1_values",
    "losses/actor_loss",
    "losses/alpha",
    "losses/alpha_loss",
    "charts/sps",
    "charts/updates_per_s",
    "charts/node_samples_per_s",
)


def check_finite(name: str, tensor: torch.Tensor, step: int) -> None:
    """Raise ``FloatingPointError`` naming ``name`` and ``step`` if ``tensor`` has NaN or inf."""
    if not bool(torch.isfinite(tensor).all()):
        bad = tensor[~torch.isfinite(tensor)]
        raise FloatingPointError(
            f"non-finite {name} at global step {step}: {bad.numel()} value(s), "
            f"first {bad.flatten()[0].item()}; training stopped"
        )


class Progress:
    """Measures rates over each log interval and prints one line per interval.

    The ETA assumes the rate of the last interval (the random seed steps run faster).

    Parameters
    ----------
    total : int
        Transitions of the whole run.
    start_step, start_updates : int
        Transitions and updates already done (resume).
    n, batch_size : int
        Robots per graph and graphs per update: node-samples per update = n * batch_size.
    log : callable
        Where lines go (``print`` to stderr in the CLI).
    """

    def __init__(
        self, total: int, start_step: int, start_updates: int, n: int, batch_size: int, log
    ) -> None:
        self.total, self.n, self.batch_size, self.log = total, n, batch_size, log
        self._last = (time.perf_counter(), start_step, start_updates)

    def rates(self, step: int, updates: int) -> dict[str, float]:
        """Transitions/s, updates/s and node-samples/s over the last log interval."""
        t_last, step_last, updates_last = self._last
        now = time.perf_counter()
        elapsed = max(now - t_last, 1e-9)
        ups = (updates - updates_last) / elapsed
        self._last = (now, step, updates)
        return {
            "charts/sps": (step - step_last) / elapsed,
            "charts/updates_per_s": ups,
            "charts/node_samples_per_s": ups * self.batch_size * self.n,
        }

    def line(self, step: int, episodes: int, row: dict[str, float]) -> None:
        sps = row.get("charts/sps", 0.0)
        eta = (self.total - step) / sps if sps > 0 else math.inf
        parts = [f"step {step}/{self.total} ({100 * step / self.total:.1f}%)", f"ep {episodes}"]
        for key, fmt in (
            ("charts/episode_return", ".3g"),
            ("charts/eval_position_error", ".3f"),
            ("losses/qf_loss", ".3g"),
            ("losses/actor_loss", ".3g"),
            ("losses/alpha", ".3g"),
        ):
            if key in row:
                parts.append(f"{key.split('/')[1]} {row[key]:{fmt}}")
        parts.append(
            f"{sps:.0f} steps/s, {row.get('charts/updates_per_s', 0):.1f} upd/s, "
            f"{row.get('charts/node_samples_per_s', 0) / 1e3:.1f}k node-samples/s"
        )
        parts.append(f"ETA {_duration(eta)}")
        self.log(" | ".join(parts))


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    s = int(seconds)
    if s >= 3600:
        return f"{s // 3600}h{s % 3600 // 60:02d}m{s % 60:02d}s"
    return f"{s // 60}m{s % 60:02d}s"


class CurveWriter:
    """The training-curve CSV, one row per log interval, rewritable from saved rows.

    The rows written so far are kept in :attr:`rows`; the trainer saves them in its resume
    state, so a resumed run rewrites the whole file from them (temporary file + rename)
    and then appends. The curves therefore survive whatever the resume state survives: a
    kill, or a workflow manager deleting the CSV of a killed job.

    Parameters
    ----------
    path : path
        The CSV, ``results/train/{model}__seed{seed}.csv``.
    rows : list of dict, optional
        The rows to start with (the resume state's); None: none, or see ``truncate_after``.
    truncate_after : int
        Without ``rows`` (a resume state saved before the rows were kept in it), keep the
        existing file's rows with ``global_step <= truncate_after`` (0: start afresh).
    """

    def __init__(
        self,
        path: str | Path,
        truncate_after: int = 0,
        rows: list[dict[str, Any]] | None = None,
    ) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if rows is None:
            rows = []
            if truncate_after > 0 and self.path.is_file():
                with self.path.open(newline="") as f:
                    rows = [r for r in csv.DictReader(f) if int(r["global_step"]) <= truncate_after]
        self.rows: list[dict[str, Any]] = [dict(r) for r in rows]
        fd, tmp = tempfile.mkstemp(
            dir=self.path.parent, prefix=f".{self.path.name}.", suffix=".tmp"
        )
        try:
            with os.fdopen(fd, "w", newline="") as f:
                writer = csv.DictWriter(f, fieldnames=COLUMNS, restval="")
                writer.writeheader()
                writer.writerows(self.rows)
            os.replace(tmp, self.path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        self._file = self.path.open("a", newline="")
        self._writer = csv.DictWriter(self._file, fieldnames=COLUMNS, restval="")

    def write(self, step: int, episodes: int, row: dict[str, float]) -> None:
        """Append the row of global step ``step`` (values as ``%.6g``)."""
        out: dict[str, Any] = {"global_step": step, "episodes": episodes}
        out.update({key: f"{value:.6g}" for key, value in row.items() if key in COLUMNS})
        self.rows.append(out)
        self._writer.writerow(out)
        self._file.flush()

    def close(self) -> None:
        self._file.close()
