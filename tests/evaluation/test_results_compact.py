"""Compact per-episode results of the studies (``windswarm export-results``): keyed by the
study's dimensions, read back by ``load_compact``, and holding the headline statistic."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from windswarm.config import PROJECT_ROOT
from windswarm.evaluation import metrics, results
from windswarm.evaluation.commands import evaluate, export_results
from windswarm.studies.scores import field_scores, instants

SHIPPED = PROJECT_ROOT / "runs" / "default" / "results"
EFFORT = ["control_magnitude", "tracking_magnitude", "compensation_magnitude"]


@pytest.fixture(scope="module")
def study_files(eval_profile, checkpoints, eval_files, tmp_path_factory):
    """Records laid out as the studies write them, from the smoke-trained checkpoints."""
    root = tmp_path_factory.mktemp("study_records")
    base = ["--config", eval_profile, "--method", "full", "--variables", "position_error"]
    out: dict[str, list[Path]] = {"k": [], "n": []}
    for k in (2, 4):  # the checkpoint was trained with k = 4
        path = root / f"k{k}.nc"
        ckpt = ["--checkpoint", str(checkpoints["full", 0]), "--k", str(k), "--name", f"k{k}"]
        assert evaluate([*base, *ckpt, "--out", str(path)]) == 0
        out["k"].append(path)
    for seed in (0, 1):  # trained with n = 9, tested with 4 and 9
        paths = [root / f"n{n}_seed{seed}.nc" for n in (4, 9)]
        names = ["--name", "train9_test4", "train9_test9"]
        ckpt = ["--checkpoint", str(checkpoints["full", seed]), "--n", "4", "9", *names]
        assert evaluate([*base, *ckpt, "--out", *map(str, paths)]) == 0
        out["n"] += paths
    # the budget names each snapshot x<multiple>, whatever its model
    out["budget"] = []
    for model, seed in (("full", 0), ("full", 1), ("mlp_base", 0)):
        path = root / "budget" / model / f"seed{seed}.nc"
        ckpt = ["--checkpoint", str(checkpoints[model, seed]), "--name", "x1"]
        argv = ["--config", eval_profile, "--method", model, *ckpt, "--out", str(path)]
        assert evaluate(argv) == 0
        out["budget"].append((model, path))
    return out


def _export(tmp_path, name: str, *argv: str) -> dict:
    folder = tmp_path / name
    assert export_results([*argv, "--out-dir", str(folder)]) == 0
    return results.load_compact(folder)


def _headline(ds) -> np.ndarray:
    """(seeds, fields) headline scores of a compact method, as studies.scores computes them."""
    rows = [results.time_index(ds["time"].values, t) for t in instants(ds.attrs)]
    x = ds["position_error"].transpose("seed", "episode", "time").values[:, :, rows]
    return metrics.cluster_means(x.mean(axis=2), ds["field_id"].values)


def _csv(folder: Path, variable: str = "position_error") -> list[dict[str, str]]:
    with open(folder / f"{variable}.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_sensitivity_exports_are_keyed_and_give_the_headline_of_the_records(study_files, tmp_path):
    keys = ["--key-attr", "train_k=train_k", "test_k=k"]
    k = _export(tmp_path, "k", "--results", *map(str, study_files["k"]), *keys)
    assert list(k) == ["k2", "k4"]
    assert [k[n].attrs["keys"] for n in k] == [
        {"train_k": "4", "test_k": "2"},
        {"train_k": "4", "test_k": "4"},
    ]
    lines = _csv(tmp_path / "k")
    assert list(lines[0])[:5] == ["name", "train_k", "test_k", "seed", "episode"]
    assert {(r["name"], r["test_k"]) for r in lines} == {("k2", "2"), ("k4", "4")}
    for path, name in zip(study_files["k"], k, strict=True):
        scores, _, _ = field_scores(path)
        np.testing.assert_array_equal(_headline(k[name]), scores)

    keys = ["--key-attr", "train_n=train_n", "test_n=n"]
    n = _export(tmp_path, "n", "--results", *map(str, study_files["n"]), *keys)
    assert list(n) == ["train9_test4", "train9_test9"]
    assert n["train9_test4"].attrs["keys"] == {"train_n": "9", "test_n": "4"}
    assert n["train9_test4"].sizes["seed"] == 2  # the seeds of a cell are stacked
    for seed, name in ((0, "train9_test4"), (0, "train9_test9"), (1, "train9_test9")):
        path = study_files["n"][2 * seed + (name == "train9_test9")]
        scores, _, _ = field_scores(path)
        np.testing.assert_array_equal(_headline(n[name])[[seed]], scores)
    # what a reader does with the CSV alone, in float64
    df = pd.read_csv(tmp_path / "n" / "position_error.csv")
    cols = [f"position_error_{t:g}s" for t in instants(n["train9_test9"].attrs)]
    df["score"] = df[cols].mean(axis=1)
    cell = df[(df.train_n == 9) & (df.test_n == 9)].groupby(["seed", "field_id"])["score"]
    np.testing.assert_allclose(
        cell.mean().unstack().values, _headline(n["train9_test9"]), rtol=1e-6
    )


def test_budget_export_keys_the_records_by_model_and_multiple(study_files, eval_files, tmp_path):
    paths = [str(p) for _, p in study_files["budget"]]
    # the same name x1 for two models: as methods of their own names they cannot be stacked
    assert export_results(["--results", *paths, "--out-dir", str(tmp_path / "bad")]) == 2
    records = [f"{model}:1:{path}" for model, path in study_files["budget"]]
    records.append(f"tracking:0:{eval_files['tracking', 0]}")
    keys = ["--record-keys", "model", "multiple"]
    budget = _export(tmp_path, "budget", "--record", *records, *keys)
    assert list(budget) == ["full/1", "mlp_base/1", "tracking/0"]
    assert budget["full/1"].sizes["seed"] == 2
    assert budget["mlp_base/1"].attrs["keys"] == {"model": "mlp_base", "multiple": "1"}
    assert budget["mlp_base/1"].attrs["name"] == "x1"  # the record's own name is kept
    for (model, path), seed in zip(study_files["budget"], (0, 1, 0), strict=True):
        scores, _, _ = field_scores(path)
        np.testing.assert_array_equal(_headline(budget[f"{model}/1"])[[seed]], scores)
    lines = _csv(tmp_path / "budget")
    assert {(r["model"], r["multiple"], r["seed"]) for r in lines} == {
        ("full", "1", "0"),
        ("full", "1", "1"),
        ("mlp_base", "1", "0"),
        ("tracking", "0", "0"),
    }
    assert "`model`, `multiple`" in (tmp_path / "budget" / "README.md").read_text()
    bad = ["--record", records[0], "--out-dir", str(tmp_path / "bad")]
    assert export_results(bad) == 2  # keys without their names
    assert export_results([*bad, "--record-keys", "model", "multiple", "x"]) == 2


def test_condition_export_scores_the_interior_robots_and_keeps_the_control_effort(
    eval_files, tmp_path
):
    records = [f"ours:full:{eval_files['full', s]}" for s in (0, 1)]
    records.append(f"ours:tracking:{eval_files['tracking', 0]}")
    argv = ["--record", *records, "--record-keys", "condition", "model", "--robots", "interior"]
    cond = _export(tmp_path, "interior", *argv, "--variables", "position_error", *EFFORT)
    assert list(cond) == ["ours/full", "ours/tracking"]
    for seed in (0, 1):
        scores, _, _ = field_scores(eval_files["full", seed], robots="interior")
        np.testing.assert_array_equal(_headline(cond["ours/full"])[[seed]], scores)
        everyone, _, _ = field_scores(eval_files["full", seed])
        assert not np.allclose(scores, everyone)  # the interior robots are another mean
    # the control effort (N) of the records, at the table times and over each episode
    for variable in EFFORT:
        assert (tmp_path / "interior" / f"{variable}.csv").is_file()
        assert cond["ours/full"][variable].attrs["units"] == "N"
    assert np.all(cond["ours/tracking"]["compensation_magnitude"].values == 0)
    assert np.all(cond["ours/full"]["compensation_magnitude"].values[:, :, 1:] > 0)
    both = [str(eval_files["full", 0]), str(eval_files["full", 1])]
    effort = _export(
        tmp_path, "effort", "--results", *both, "--variables", "position_error", *EFFORT
    )
    full = results.load_results([eval_files["full", 0], eval_files["full", 1]], EFFORT)["full"]
    rows = [results.time_index(full["time"].values, t) for t in effort["full"]["time"].values]
    for variable in EFFORT:
        record = full[variable].transpose("seed", "episode", "time").values
        compact = effort["full"][variable].transpose("seed", "episode", "time").values
        np.testing.assert_array_equal(compact, record[:, :, rows])
        means = effort["full"][f"{variable}_episode_mean"].transpose("seed", "episode").values
        np.testing.assert_array_equal(means, record.mean(axis=2))
    # interior-robot results do not join results of every robot
    with pytest.raises(results.ResultsError, match="robots"):
        results.combine(cond, results.load_results([eval_files["observer", 0]]))


def test_study_export_reads_back_and_rewrites_byte_for_byte(eval_files, tmp_path):
    records = [f"ours:full:{eval_files['full', 0]}", f"ours:tracking:{eval_files['tracking', 0]}"]
    argv = ["--record", *records, "--record-keys", "condition", "model"]
    folder = tmp_path / "first"
    argv += ["--variables", "position_error", *EFFORT, "--out-dir", str(folder)]
    assert export_results(argv) == 0
    again = tmp_path / "again"
    results.write_compact(results.load_compact(folder), again, extra=EFFORT)
    for name in ["episodes.csv", "README.md", "position_error.csv", *(f"{v}.csv" for v in EFFORT)]:
        assert (again / name).read_bytes() == (folder / name).read_bytes(), name


def test_default_export_keeps_the_ablation_layout(eval_files, tmp_path):
    files = [str(p) for p in eval_files.values()]
    folder = tmp_path / "ablation"
    assert export_results(["--results", *files, "--out-dir", str(folder)]) == 0
    assert sorted(p.name for p in folder.iterdir()) == sorted(results.COMPACT_FILES)
    shipped = (SHIPPED / "position_error.csv").read_text().splitlines()[0].split(",")
    header = (folder / "position_error.csv").read_text().splitlines()[0].split(",")
    assert header[:4] == shipped[:4] == ["name", "seed", "episode", "field_id"]
    assert header[-1] == shipped[-1] == "position_error_episode_mean"
    names = ", ".join(f"`{n}`" for n in results.load_compact(folder))
    assert (folder / "README.md").read_text() == results.COMPACT_README.format(methods=names)
    meta = (folder / "protocol.json").read_text()
    assert '"keys"' not in meta and "extra_variables" not in meta and '"robots"' not in meta


@pytest.mark.skipif(not (SHIPPED / "protocol.json").is_file(), reason="no committed results")
def test_committed_ablation_results_are_rewritten_byte_for_byte(tmp_path):
    # the committed files, read back and written by the current writer, give the same bytes
    written = results.write_compact(results.load_compact(SHIPPED), tmp_path)
    for path in written:
        if path.name != "protocol.json":  # its file list names the folder read
            assert path.read_bytes() == (SHIPPED / path.name).read_bytes(), path.name
