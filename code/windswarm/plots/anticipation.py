"""``runs/default/figures/anticipation.pdf``: does a neighbour's past hold a robot's future?

The drag two station-keeping robots feel, correlated against the time lag and their
separation along and across the local mean wind, on the validation fields
(:mod:`windswarm.evaluation.anticipation`). (a) The drag correlation against lag for
upwind (solid) and downwind (dashed) neighbours; (b) the same for the one-step drag
increments, the part an observer extrapolating its own past misses; (c) the correlation
against separation at lag 0 and at the one-step lag (the freshest a neighbour's estimate
can be); (d) the lag of each upwind pair's peak against the advection time s / |U|.

Writes the figure, ``anticipation.csv`` (mean curves) and ``anticipation_peaks.csv``
(one row per anchor and neighbour) beside it::

    python -m windswarm.plots.anticipation --config config/default.yaml \\
        --out runs/default/figures/anticipation.pdf
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from windswarm.config import load_config, section
from windswarm.evaluation.anticipation import AnticipationConfig, anticipation, summarize
from windswarm.plots import _methods, _style
from windswarm.swarm.config import SwarmConfig
from windswarm.swarm.winds import load_wind_split

SHOWN = (0.8, 1.6, 2.4)  # separations drawn in (a) and (b), m


def _curves(ax, table: pd.DataFrame, column: str, dt: float) -> None:
    own = table[table.direction == "self"]
    ax.plot(own.lag_s, own[column], color="black", label="own (s = 0)")
    colors = ("tab:blue", "tab:orange", "tab:green")
    for s, color in zip(SHOWN, colors, strict=True):
        for sign, style in ((1, "-"), (-1, "--")):
            rows = table[(table.direction == "along") & np.isclose(table.separation_m, sign * s)]
            label = f"{s:g} m upwind" if sign > 0 else f"{s:g} m downwind"
            ax.plot(rows.lag_s, rows[column], color=color, ls=style, label=label)
    ax.axvline(dt, color="0.4", lw=0.6, ls=":")  # the freshest estimate: one step old
    ax.set(xlabel="lag tau (s): neighbour's past -> robot's present")


def plot(table: pd.DataFrame, peaks: pd.DataFrame, dt: float, out: str | Path) -> Path:
    """Draw the four panels from :func:`summarize`'s table and the peaks; save to ``out``."""
    fig, axes = _style.figure(_style.TEXT_WIDTH, aspect=0.62, nrows=2, ncols=2)
    fig.subplots_adjust(hspace=0.45, wspace=0.3)
    (a, b), (c, d) = axes
    _curves(a, table, "corr_drag", dt)
    a.set(ylabel="corr. of drag")
    a.legend(fontsize=5.5, ncol=2, loc="lower center")
    _curves(b, table, "corr_increment", dt)
    b.set(ylabel="corr. of drag increment")

    step = int(round(dt / np.diff(np.unique(table.lag_s))[0])) if len(table) else 1
    for direction, color in (("along", "tab:blue"), ("across", "tab:red")):
        rows = table[(table.direction == direction) & (table.separation_m > 0)]
        for lag, style, what in ((0, "-", "lag 0"), (step, "--", "lag 1 step")):
            at = rows[rows.lag_steps == lag].sort_values("separation_m")
            label = f"{direction} ({'upwind' if direction == 'along' else '+'}), {what}"
            c.plot(
                at.separation_m, at.corr_drag, color=color, ls=style, marker="o", ms=2, label=label
            )
            c.plot(
                at.separation_m,
                at.corr_increment,
                color=color,
                ls=style,
                marker="s",
                ms=2,
                alpha=0.5,
            )
    c.axhline(0, color="0.6", lw=0.5)
    c.set(xlabel="separation s (m)", ylabel="corr. (o drag, s increment)")
    c.legend(fontsize=5.5)

    for s, color in zip(SHOWN, ("tab:blue", "tab:orange", "tab:green"), strict=True):
        up = peaks[(peaks.direction == "along") & np.isclose(peaks.separation_m, s)]
        up = up[np.isfinite(up.advection_s) & (up.advection_s < 3.0)]
        d.scatter(up.advection_s, up.lag_peak_s, s=3, color=color, label=f"{s:g} m upwind")
    d.plot([0, 3], [0, 3], color="0.3", lw=0.6, ls="--", label="tau = s / |U| (frozen flow)")
    d.set(xlabel="advection time s / |U| (s)", ylabel="lag of the peak (s)")
    d.legend(fontsize=5.5, loc="upper left")
    for ax, tag in zip((a, b, c, d), "abcd", strict=True):
        _methods.panel_tag(ax, f"({tag})")
    return _style.save(fig, out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", required=True, help="profile YAML (swarm, train, wind_dir)")
    parser.add_argument("--out", required=True, help="figure path (.pdf; a .png is written too)")
    parser.add_argument("--data-dir", type=Path, help="wind dataset (default: the profile's)")
    parser.add_argument("--split", default="val", help="wind split (default: val)")
    parser.add_argument("--anchors", type=int, default=16, help="anchor robots per field")
    args = parser.parse_args(argv)

    config = load_config(args.config)
    swarm = section(config, "swarm", SwarmConfig)
    val_fields = int(config.get("train", {}).get("val_fields", 5))
    data_dir = args.data_dir or Path(config["wind_dir"])
    winds = load_wind_split(data_dir, args.split, "cpu", val_fields, int(config.get("seed", 0)))
    cfg = AnticipationConfig(
        anchors=args.anchors,
        dt=swarm.dt,
        duration=swarm.episode_steps * swarm.dt,
        drag_factor=swarm.drag_factor,
        seed=int(config.get("seed", 0)),
    )
    pairs, peaks = anticipation(winds, cfg)
    table = summarize(pairs)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = {**dataclasses.asdict(cfg), "split": args.split, "field_ids": list(winds.ids)}
    for path, frame in (
        (out.with_suffix(".csv"), table),
        (out.with_name(out.stem + "_peaks.csv"), peaks),
    ):
        tmp = path.with_name(f".{path.name}.tmp")
        with tmp.open("w") as f:
            f.write("".join(f"# {k}: {v}\n" for k, v in meta.items()))
            frame.to_csv(f, index=False, float_format="%.6g")
        tmp.replace(path)
    plot(table, peaks, cfg.dt, out)
    print(f"wrote {out}, {out.with_suffix('.csv')}, {out.with_name(out.stem + '_peaks.csv')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
