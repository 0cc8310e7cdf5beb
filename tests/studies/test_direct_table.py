"""The direct-optimisation study: the default cell's grid runs the optimiser's own CLI
unchanged, and its verdict follows the issue's rule from the measured ratios."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from windswarm.studies.direct import CELLS, GRID, Row, _verdict, methods
from windswarm.training.direct import DirectConfig, _parser


def _row(name: str, optimiser: str, objective: str, ratio: float, reward: float) -> Row:
    vs_sac = reward + 0.46  # SAC full's reward in these tests: -0.46
    return Row(
        name, name, "full", objective, optimiser, 0.2, 0.18, 0.22,
        ratio, ratio - 0.01, ratio + 0.01, reward, reward - 0.01, reward + 0.01,
        vs_sac, vs_sac - 0.02, vs_sac + 0.02,
    )  # fmt: skip


def test_every_run_of_every_cell_is_a_valid_command_of_the_optimiser():
    fields = [f.name for f in dataclasses.fields(DirectConfig)]
    for cell in CELLS:
        names = [run.name for run in cell.runs]
        assert len(set(names)) == len(names) == (8 if cell.name == "default" else 4)
        for run in cell.runs:
            cmd = run.command("train")
            assert cmd[1:4] == ["-m", "windswarm.training.direct", "train"]
            args = _parser().parse_args(cmd[3:])
            cfg = DirectConfig(
                **{k: getattr(args, k) for k in fields if getattr(args, k) is not None}
            )
            assert (cfg.policy, cfg.objective, cfg.method) == (
                run.policy,
                run.objective,
                run.method,
            )
            assert args.config == cell.config and args.out == run.checkpoint
            # every cell starts from the default cell's initial weights
            assert cfg.init == DirectConfig(policy=run.policy, method=run.method).init


def test_the_default_cell_keeps_its_runs_paths_and_rows():
    default = CELLS[0]
    assert default.name == "default" and default.changes == {} and default.runs == GRID
    assert [run.name for run in GRID] == [
        "linear_apg__reward", "full__reward", "mlp_base__reward", "linear_cmaes__reward",
        "linear_apg__position", "full__position", "mlp_base__position", "linear_cmaes__position",
    ]  # fmt: skip
    for run in GRID:
        assert run.checkpoint == Path("checkpoints/direct") / f"{run.name}.pt"
        assert run.command()[4:6] == ["--config", "config/default.yaml"]
    # the 6 APG checkpoints committed before the cells are still the default cell's
    shipped = sorted(p.name for p in Path("checkpoints/direct").glob("*.pt"))
    assert set(shipped) <= {run.checkpoint.name for run in GRID}
    assert default.records == Path("results/direct/eval")
    # the table's rows: tracking only, SAC's two shipped models, then every run
    assert [m.name for m in methods()][:3] == ["tracking", "sac_full", "sac_mlp_base"]
    assert [m.checkpoint for m in methods()][1:3] == [
        "checkpoints/full/seed0.pt",
        "checkpoints/mlp_base/seed0.pt",
    ]
    assert len(methods()) == 3 + len(GRID)


def test_the_verdict_reads_the_ratios_as_the_issue_says():
    sac = _row("sac_full", "SAC (shipped)", "reward", 0.50, -0.46)
    optimiser_capped = [
        sac,
        _row("a", "APG (BPTT)", "reward", 0.30, -0.30),
        _row("b", "APG (BPTT)", "position", 0.22, -3.0),
    ]
    text = _verdict(optimiser_capped)
    assert "well below SAC's 0.50, so the optimiser" in text
    assert "above SAC's (SAC is below" in text and "not above" not in text
    reward_capped = [
        sac,
        _row("a", "APG (BPTT)", "reward", 0.51, -0.40),
        _row("b", "APG (BPTT)", "position", 0.21, -4.0),
    ]
    assert "the reward design caps the method" in _verdict(reward_capped)
    neither = [
        sac,
        _row("a", "CMA-ES", "reward", 0.5, -0.47),
        _row("b", "CMA-ES", "position", 0.45, -1),
    ]
    text = _verdict(neither)
    assert "neither case holds" in text and "not above SAC's." in text
    assert "what a memoryless policy can read from this state" in text
    assert "Caveat" in text and "Caveat" not in _verdict(optimiser_capped)
    assert "incomplete" in _verdict([sac])
    # the rule reads against the cell's own SAC model: in stronger winds SAC's 0.41 is near
    # the reward optimum (0.39), far above the position optimum (0.19): the reward caps
    strong = [
        _row("sac_full", "SAC (shipped)", "reward", 0.41, -0.97),
        _row("a", "APG (BPTT)", "reward", 0.39, -0.91),
        _row("b", "APG (BPTT)", "position", 0.19, -2.3),
    ]
    assert "the reward design caps the method" in _verdict(strong)
    # without a SAC model in the cell, the default cell's 0.5 is the reference
    alone = [_row("a", "APG (BPTT)", "reward", 0.23, -0.17), _row("b", "APG", "position", 0.17, -1)]
    assert "well below 0.5, so the reward does not cap" in _verdict(alone)
