"""Reading evaluation files, the ablation table and the comparison with the paper."""

import csv
import json

import numpy as np
import pytest
import xarray as xr
from conftest import write_profile

from windswarm.evaluation import results as res
from windswarm.evaluation import table
from windswarm.evaluation.commands import evaluate


def test_load_results_groups_seeds_and_averages_robots(eval_files):
    results = res.load_results(list(eval_files.values()), ["position_error", "velocity_error"])
    assert list(results) == ["tracking", "observer", "oracle", "full", "mlp_base"]
    assert results["full"].sizes["seed"] == 2 and list(results["full"]["seed"]) == [0, 1]
    assert results["full"]["position_error"].dims == ("seed", "episode", "time")
    with xr.open_dataset(eval_files["full", 1]) as raw:
        expected = raw["position_error"].isel(method=0, seed=0).mean("robot")
    np.testing.assert_array_equal(results["full"]["position_error"].isel(seed=1), expected)


def test_files_of_another_protocol_are_refused(eval_files, eval_wind_dir, tmp_path):
    other = write_profile(tmp_path / "other.yaml", eval_wind_dir, seed=6)  # other episodes
    out = tmp_path / "tracking_seed6.nc"
    assert evaluate(["--config", other, "--method", "oracle", "--out", str(out)]) == 0
    with pytest.raises(res.ResultsError, match="episode_seed"):
        res.load_results([eval_files["tracking", 0], out])
    with pytest.raises(res.ResultsError, match="training seed given twice"):
        res.load_results([eval_files["full", 0], eval_files["full", 0]])


def test_time_index_reads_the_last_step_for_the_episode_end():
    time = np.arange(900) / 15
    assert res.time_index(time, 10.0) == 150 and res.time_index(time, 60.0) == 899
    with pytest.raises(res.ResultsError, match="outside the evaluated episodes"):
        res.time_index(time, 61.0)


def test_table_files_blocks_and_bold(eval_files, tmp_path):
    paths = [str(p) for p in eval_files.values()]
    assert table.main(["--results", *paths, "--out-dir", str(tmp_path)]) == 0
    rows = list(csv.DictReader(open(tmp_path / "ablation_table.csv")))
    assert len(rows) == 5 * 4  # 5 methods x (3 table times + the episode mean)
    order = list(dict.fromkeys((r["block"], r["method"]) for r in rows))
    assert order == [
        ("paper", "mlp_base"),
        ("paper", "tracking"),
        ("paper", "full"),
        ("classical", "observer"),
        ("classical", "oracle"),
    ]
    for r in rows:
        assert float(r["ci_low"]) <= float(r["point"]) <= float(r["ci_high"])
        if r["method"] == "oracle" or r["column"] == "0 s":  # floor, and a column of ties
            assert r["bold"] == "0"
    est = {(r["method"], r["column"]): r for r in rows}
    assert est["full", "1 s"]["ci_method"] == "bootstrap" and est["full", "1 s"]["n_seeds"] == "2"
    assert est["tracking", "1 s"]["ci_method"] == "t" and est["tracking", "1 s"]["estimator"] == (
        "mean"  # evaluation.estimator: mean, for every row
    )
    assert est["tracking", "1 s"]["n_units"] == "2"  # the CI unit is the field: 2 test fields
    assert sum(r["bold"] == "1" for r in rows if r["column"] == "1 s") == 1
    md = (tmp_path / "ablation_table.md").read_text()
    assert md.index("Methods of the paper") < md.index("Only trajectory tracking")
    assert md.index("Ours - full model") < md.index("Classical controllers") < md.index("Oracle")
    assert "*mean Re*" in md
    assert "the CI unit is the wind field" in md and "2 wind fields x 2 starts" in md
    assert "Student t over the 2 fields" in md and "Mean over seeds and fields" in md
    tex = (tmp_path / "ablation_table.tex").read_text()
    assert "\\toprule" in tex and "\\emph{Classical controllers (not in the paper)}" in tex
    assert "$\\pm$" in tex and "10^{6}" in tex
    comparison = (tmp_path / "paper_comparison.md").read_text()
    assert "0.000 / 0.282" in comparison  # tracking only at 0 s, ours / paper


def _synthetic(levels: dict[str, float], seeds: dict[str, int]) -> dict[str, xr.Dataset]:
    """Results as load_results returns them: constant errors over 60 s episodes."""
    time = np.arange(900) / 15
    stats = {"confidence": 0.95, "bootstrap_reps": 200, "iqm_min_seeds": 3, "seed": 0}
    stats["estimator"] = "auto"
    swarm = {"noise_position": 0.001, "noise_velocity": 0.001, "noise_pressure": 0.1}
    swarm.update(pressure_model="static", force_bound_wind=15.0)
    out = {}
    for name, level in levels.items():
        ramp = np.where(time > 0, level, 0.0)
        values = np.broadcast_to(ramp, (seeds.get(name, 1), 20, 900)).copy()
        ds = xr.Dataset(
            {
                "position_error": (("seed", "episode", "time"), values),
                "reynolds": (("episode", "time"), np.full((20, 900), 2e6)),
                "field_id": (("episode",), np.arange(20) % 10),
            },
            coords={"time": time},
        )
        ds.attrs = dict(
            method=name, learned=int(name in seeds), n=25, k=12, episodes=20, split="test",
            stats={**stats, "ci_unit": "episode"}, swarm_config=json.dumps(swarm),
        )  # fmt: skip
        out[name] = ds
    return out


def test_comparison_has_exact_ratios_next_to_the_papers(tmp_path):
    results = _synthetic({"tracking": 1.0, "full": 0.25}, {"full": 3})
    table.write_comparison(results, tmp_path / "c.md")
    text = (tmp_path / "c.md").read_text()
    assert "| Ours - full model | 3 | 0.000 / 0.128 | 0.250 / 0.194 |" in text
    # ratio to tracking only, with its (here degenerate) CI, next to the paper's 0.194 / 0.803
    assert "0.25 [0.25, 0.25] / 0.24" in text
    assert "2.0e6 / 6.6e6" in text  # mean Re at 60 s, ours / paper
    built = table.build_table(results, [0.0, 30.0, 60.0])
    assert built.estimator == "iqm"  # every learned method has 3 seeds
    assert built.columns == ["0 s", "30 s", "60 s", "episode"]
    assert built.times[-1] == pytest.approx(899 / 15)
    assert list(built.bold["full"]) == [False, True, True, True]


def test_table_refuses_a_nan_in_a_results_file_naming_it(eval_files, tmp_path, capsys):
    # a real evaluation file with one episode's error turned NaN, written back to disk
    bad = tmp_path / "full_seed1_nan.nc"
    with xr.open_dataset(eval_files["full", 1]) as ds:
        broken = ds.load()
    broken["position_error"][0, 0, 1, 3, 5] = np.nan
    broken.to_netcdf(bad)
    paths = [str(eval_files["tracking", 0]), str(eval_files["full", 0]), str(bad)]
    out = tmp_path / "table"
    assert table.main(["--results", *paths, "--out-dir", str(out)]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "1 non-finite value(s) of position_error" in err
    assert "episode 1" in err and "time 5" in err
    assert not (out / "ablation_table.md").exists()  # nothing half-written


def test_comparison_pairs_fields_and_says_so(eval_files, tmp_path):
    results = res.load_results([eval_files["tracking", 0], eval_files["full", 0]])
    table.write_comparison(results, tmp_path / "c.md")
    text = (tmp_path / "c.md").read_text()
    assert "paired over the shared fields" in text and "not the whole-episode mean" in text
