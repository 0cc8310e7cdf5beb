"""The frozen reference: written only on request, compared within a tolerance, never rewritten."""

import json
import shutil

import xarray as xr

from windswarm.cli import main as cli
from windswarm.evaluation import reference


def _learned(eval_files):
    return [str(p) for (name, _), p in eval_files.items() if name in ("full", "mlp_base")]


def _rewritten(src, dst, factor=1.0, checkpoint=None):
    """A real evaluation file with every position error scaled by ``factor`` and, given
    ``checkpoint``, that path recorded as its checkpoint (a copied folder), on disk."""
    with xr.open_dataset(src) as ds:
        changed = ds.load()
    changed["position_error"] = changed["position_error"] * factor
    if checkpoint is not None:
        changed.attrs["checkpoint"] = str(checkpoint)
    changed.to_netcdf(dst)
    return str(dst)


def test_reference_is_written_only_with_write_and_checked_within_tolerance(
    eval_files, checkpoints, tmp_path, capsys
):
    folder = checkpoints["full", 0].parents[1]
    evals = _learned(eval_files)
    ship = ["ship-checkpoints", "--checkpoint-dir", str(folder), "--results", *evals]
    assert cli(ship) == 2 and "pass --write" in capsys.readouterr().err
    assert not (folder / reference.REFERENCE_NAME).exists()
    assert cli([*ship, "--write"]) == 0
    written = (folder / reference.REFERENCE_NAME).read_bytes()
    assert set(json.loads(written)) == {"full/seed0.pt", "full/seed1.pt", "mlp_base/seed0.pt"}

    report = tmp_path / "check.md"
    check = ["check-reference", "--checkpoint-dir", str(folder), "--report", str(report)]
    assert cli([*check, "--results", *evals, "--strict"]) == 0
    assert "reference check OK: 3 checkpoints" in capsys.readouterr().out
    assert report.read_text().count("| equal |") == 3

    # a deviation of 1e-6 relative (other hardware's size) passes, 1 % does not
    full0 = str(eval_files["full", 0])
    small = _rewritten(full0, tmp_path / "small.nc", 1 + 1e-6)
    large = _rewritten(full0, tmp_path / "large.nc", 1.01)
    others = [p for p in evals if p != full0]
    assert cli([*check, "--results", small, *others, "--strict"]) == 0
    assert "| full/seed0.pt | within tolerance | largest deviation" in report.read_text()
    assert cli([*check, "--results", large, *others]) == 0  # warns, the workflow goes on
    out = capsys.readouterr().out
    assert "reference check WARNING: 1 of 3 checkpoints differ" in out and "MISMATCH" in out
    assert "| full/seed0.pt | MISMATCH | episode 0 (field" in report.read_text()
    assert cli([*check, "--results", large, *others, "--strict"]) == 1
    # an evaluation missing, and a retrained checkpoint, are named as such
    assert cli([*check, "--results", *others]) == 0
    assert "| full/seed0.pt | not evaluated |" in report.read_text()
    # a check of one part of the workflow leaves the other parts' entries out
    mlp = [p for p in evals if "mlp_base" in p]
    assert cli([*check, "--results", *mlp, "--only", "mlp_base/", "--strict"]) == 0
    assert "full/" not in report.read_text()
    assert cli([*check, "--results", *mlp, "--exclude", "full/", "--strict"]) == 0
    assert cli([*check, "--results", *mlp, "--exclude", "mlp_base/", "--strict"]) == 1
    assert "| full/seed0.pt | not evaluated |" in report.read_text()
    entry = json.loads(written)["full/seed1.pt"]
    retrained = reference.episode_errors(eval_files["full", 1])
    retrained["checkpoint_sha256"] = "0" * 64
    assert reference.compare_entry("full/seed1.pt", retrained, entry).status == (
        "checkpoint changed"
    )
    assert (folder / reference.REFERENCE_NAME).read_bytes() == written  # never rewritten


def test_more_episodes_than_the_reference_is_a_protocol_change():
    episodes = {str(e): {"field_id": e % 2, "position_error_m": 0.1 + e / 100} for e in range(6)}
    ref = {"checkpoint_sha256": "a", "episode_seed": 1, "episodes": episodes}
    fewer = {**ref, "episodes": {e: v for e, v in episodes.items() if int(e) < 4}}
    check = reference.compare_entry("m", ref, fewer)
    assert check.status == "protocol changed"
    assert "6 episodes, the reference 4" in check.detail and "equal" in check.detail
    assert reference.compare_entry("m", {**ref, "episode_seed": 2}, ref).status == (
        "protocol changed"
    )


def test_a_folder_inside_another_profiles_folder_ships_its_own_files(
    eval_files, checkpoints, monkeypatch
):
    # checkpoints/smoke lies inside checkpoints: only folders inside it are left out
    folder = checkpoints["full", 0].parents[1]
    monkeypatch.setattr(reference, "_profile_folders", lambda: [folder.parent, folder])
    ship = ["ship-checkpoints", "--write", "--checkpoint-dir", str(folder)]
    assert cli([*ship, "--results", *_learned(eval_files)]) == 0
    listed = (folder / "SHA256SUMS").read_text()
    assert "full/seed0.pt" in listed and "mlp_base/seed0.pt" in listed


def test_add_extends_the_reference_and_never_rewrites_a_committed_entry(
    eval_files, checkpoints, tmp_path, capsys
):
    # a copy of the folder, so the session's shared checkpoints stay as they are
    folder = tmp_path / "ckpts"
    shutil.copytree(checkpoints["full", 0].parents[1], folder)
    for stale in (reference.REFERENCE_NAME, "SHA256SUMS"):
        (folder / stale).unlink(missing_ok=True)
    evals = {
        key: _rewritten(eval_files[key], tmp_path / f"{key[0]}{key[1]}.nc",
                        checkpoint=folder / key[0] / f"seed{key[1]}.pt")
        for key in (("full", 0), ("full", 1), ("mlp_base", 0))
    }  # fmt: skip
    ship = ["ship-checkpoints", "--checkpoint-dir", str(folder), "--results"]
    assert cli([*ship, evals["full", 0], evals["mlp_base", 0], "--add"]) == 1
    assert "nothing to add to" in capsys.readouterr().err
    assert cli([*ship, evals["full", 0], evals["mlp_base", 0], "--write"]) == 0
    first = json.loads((folder / reference.REFERENCE_NAME).read_text())
    sums = (folder / "SHA256SUMS").read_text().splitlines()

    # a fresh evaluation 1 % off for a listed checkpoint leaves its entry as committed
    evals["full", 0] = _rewritten(evals["full", 0], tmp_path / "off.nc", 1.01)
    assert cli([*ship, *evals.values(), "--add"]) == 0
    assert "1 added, 2 kept as committed" in capsys.readouterr().out
    added = json.loads((folder / reference.REFERENCE_NAME).read_text())
    assert set(added) == {"full/seed0.pt", "full/seed1.pt", "mlp_base/seed0.pt"}
    assert {name: added[name] for name in first} == first
    assert added["full/seed1.pt"] == reference.episode_errors(evals["full", 1])
    kept = [line for line in sums if not line.endswith(reference.REFERENCE_NAME)]
    assert set(kept) <= set((folder / "SHA256SUMS").read_text().splitlines())

    # a shipped file changed since SHA256SUMS: --add refuses, naming it, and writes nothing
    written = (folder / reference.REFERENCE_NAME).read_bytes()
    with open(folder / "mlp_base" / "seed0.json", "a") as sidecar:
        sidecar.write("\n")
    assert cli([*ship, *evals.values(), "--add"]) == 1
    err = capsys.readouterr().err
    assert "SHA256SUMS does not hold" in err and "mlp_base/seed0.json" in err
    assert (folder / reference.REFERENCE_NAME).read_bytes() == written
