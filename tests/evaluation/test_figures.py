"""Every evaluation figure renders (PDF and PNG) from the evaluation files alone."""

import pytest

from windswarm.evaluation.commands import evaluate
from windswarm.plots import (
    ablation,
    control_signal,
    position_velocity_error,
    sensitivity_formation,
    sensitivity_k,
)


def _rendered(path):
    assert path.stat().st_size > 1000 and path.with_suffix(".png").stat().st_size > 1000


@pytest.mark.parametrize("script", [position_velocity_error, control_signal, ablation])
def test_experiment_figures(script, eval_files, tmp_path):
    out = tmp_path / f"{script.__name__.rsplit('.', 1)[1]}.pdf"
    assert script.main(["--results", *map(str, eval_files.values()), "--out", str(out)]) == 0
    _rendered(out)


def test_sensitivity_figures(eval_profile, checkpoints, tmp_path):
    base = ["--config", eval_profile, "--method", "full"]
    k_files, n_files = [], []
    for k in (2, 4):  # the same checkpoint stands for models trained with each k
        out = tmp_path / f"k{k}.nc"
        ck = ["--checkpoint", str(checkpoints["full", 0]), "--k", str(k), "--name", f"k{k}"]
        assert evaluate([*base, *ck, "--out", str(out)]) == 0
        k_files.append(str(out))
    for n in (4, 9):  # a column per test size; seeds of one cell share its name
        for seed in (0, 1):
            out = tmp_path / f"n{n}_seed{seed}.nc"
            ck = ["--checkpoint", str(checkpoints["full", seed]), "--n", str(n)]
            assert evaluate([*base, *ck, "--name", f"n9_test{n}", "--out", str(out)]) == 0
            n_files.append(str(out))
    out = tmp_path / "sensitivity_k.pdf"
    assert sensitivity_k.main(["--results", *k_files, "--out", str(out)]) == 0
    _rendered(out)
    out = tmp_path / "sensitivity_formation.pdf"
    # both checkpoints were trained with n = 9: one row of two cells, two seeds each
    assert sensitivity_formation.main(["--results", *n_files, "--out", str(out)]) == 0
    _rendered(out)
