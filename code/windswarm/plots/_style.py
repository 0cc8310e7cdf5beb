"""One figure style for every windswarm plot (:mod:`windswarm.plots._style`).

Sized for the paper's column (IEEE, 3.5 in) with 8 pt serif text; colours are fixed
per method so that a method looks the same in every figure.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLUMN_WIDTH = 3.5  # in, IEEE single column
TEXT_WIDTH = 7.16  # in, IEEE double column

METHOD_COLORS = {
    "full": "tab:blue",
    "tracking": "tab:green",
    "no_relpos": "tab:orange",
    "mlp_base": "tab:red",
    "mlp_wider": "tab:purple",
    "mlp_deeper": "tab:brown",
    "dob": "tab:gray",
    "oracle": "black",
}

plt.rcParams.update(
    {
        "font.family": "serif",
        "font.size": 8,
        "axes.labelsize": 8,
        "axes.titlesize": 8,
        "legend.fontsize": 7,
        "xtick.labelsize": 7,
        "ytick.labelsize": 7,
        "lines.linewidth": 1.0,
        "axes.grid": True,
        "grid.alpha": 0.3,
        "savefig.bbox": "tight",
        "savefig.pad_inches": 0.02,
        "pdf.fonttype": 42,
        # fixed metadata so that the same data give the same PDF bytes
        "svg.hashsalt": "windswarm",
    }
)


def figure(width: float = COLUMN_WIDTH, aspect: float = 0.62, **kwargs):
    """A figure of the given width (in) and height = aspect * width."""
    return plt.subplots(figsize=(width, aspect * width), **kwargs)


def save(fig, path: str | Path) -> Path:
    """Save a PDF without a creation date, and a PNG beside it for quick looks."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, metadata={"CreationDate": None, "Creator": "windswarm"})
    fig.savefig(path.with_suffix(".png"), dpi=200)
    plt.close(fig)
    return path
