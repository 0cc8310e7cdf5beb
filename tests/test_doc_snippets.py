"""Every ```python block of the README, the data card and docs/*.md runs as written.

What a snippet may rely on (the fixture below prepares it, with small real data):

- It runs on its own, in a fresh namespace, from a working directory holding
  - ``wind_data/``: real fluidsim wind files ``wind_000.nc`` ... ``wind_003.nc`` (16 x 16
    grid of the 10 m x 10 m domain, 0.1 s frames over 0 .. 13.5 s), with ``index.csv``
    (fields 0 and 2 in the test split, 1 and 3 in train) and ``SHA256SUMS``;
  - ``config/``: a copy of the repository's profiles (``config/default.yaml``, whose
    ``wind_dir`` is ``wind_data``);
  - ``runs/default/results/``: a copy of the committed compact results, when there are any.
- Times stay within 0 .. 13 s; episodes are short (a ``SwarmConfig(episode_steps=...)`` of at
  most 195 steps of 1/15 s).
- A block that cannot run here (60 s episodes, a GPU, the network, names defined in the
  prose) is fenced ```` ```python no-run ```` and is skipped.
"""

from __future__ import annotations

import re
import shutil
import tomllib
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", ROOT / "wind_data" / "README.md", *sorted(ROOT.glob("docs/*.md"))]
BLOCK = re.compile(r"^```python([^\n]*)\n(.*?)^```", re.M | re.S)


def _blocks() -> list:
    params = []
    for page in PAGES:
        if not page.is_file():
            continue
        for i, match in enumerate(BLOCK.finditer(page.read_text())):
            info, code = match.group(1).split(), match.group(2)
            line = page.read_text()[: match.start()].count("\n") + 2
            marks = [pytest.mark.skip(reason="fenced python no-run")] if "no-run" in info else []
            name = f"{page.relative_to(ROOT)}:{line}"
            params.append(pytest.param(name, code, id=f"{name}#{i}", marks=marks))
    return params


@pytest.fixture(scope="session")
def snippet_dir(tmp_path_factory) -> Path:
    """The working directory of the snippets (see the module docstring)."""
    from windswarm.wind.config import WindConfig
    from windswarm.wind.dataset import field_path, write_field, write_index
    from windswarm.wind.generate import simulate_field

    root = tmp_path_factory.mktemp("snippets")
    cfg = WindConfig(seed=11, n_fields=4, n_test=2, sim_grid=16, store_grid=16, spinup=1.0,
                     window=13.0, margin=0.5, steps_per_frame=4)  # fmt: skip
    data = root / "wind_data"
    paths = [write_field(simulate_field(cfg, i), cfg, field_path(i, data)) for i in range(4)]
    write_index(paths, data)
    shutil.copytree(ROOT / "config", root / "config")
    if (ROOT / "runs" / "default" / "results").is_dir():
        shutil.copytree(ROOT / "runs" / "default" / "results", root / "runs/default/results")
    return root


@pytest.mark.parametrize(("where", "code"), _blocks())
def test_snippet_runs_as_written(where, code, snippet_dir, monkeypatch):
    monkeypatch.chdir(snippet_dir)
    exec(compile(code, where, "exec"), {"__name__": "__main__"})


def test_the_snippet_data_is_what_the_conventions_say(snippet_dir):
    from windswarm.wind import split_ids

    data = snippet_dir / "wind_data"
    assert sorted(p.name for p in data.glob("wind_*.nc")) == [f"wind_00{i}.nc" for i in range(4)]
    assert sorted(split_ids(data, "test")) == [0, 2] and sorted(split_ids(data, "train")) == [1, 3]


def test_licences_agree_across_license_pyproject_citation_and_data_card():
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    citation = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    license_text = (ROOT / "LICENSE").read_text()
    assert pyproject["license"]["text"] == "MIT" == citation["license"]
    assert license_text.startswith("MIT License") and "CC-BY-4.0" in license_text
    assert citation["version"] == pyproject["version"]
    data = next(r for r in citation["references"] if r["type"] == "data")
    from windswarm.wind.release import DATASET_VERSION

    assert data["license"] == "CC-BY-4.0" and data["version"] == DATASET_VERSION
    card = (ROOT / "wind_data" / "README.md").read_text()
    assert re.search(r"licen[cs]e\s*\|\s*CC-BY-4\.0", card, re.I), "data card licence row"


def test_the_data_card_leads_with_three_commands_that_exist():
    import subprocess
    import sys

    card = (ROOT / "wind_data" / "README.md").read_text()
    first = card.split("\n## ", 2)[1]
    assert first.startswith("Get the winds in 3 commands")
    block = re.search(r"```bash\n(.*?)```", first, re.S).group(1)
    commands = [line.split("#")[0].split() for line in block.strip().splitlines()]
    assert [c[0] for c in commands] == ["pip", "windswarm", "python"]
    # every option of the fetch line is one that `windswarm fetch --help` offers
    help_text = subprocess.run([sys.executable, "-m", "windswarm", "fetch", "--help"],
                               capture_output=True, text=True, check=True).stdout  # fmt: skip
    assert all(opt in help_text for opt in commands[1] if opt.startswith("--"))
    smk = (ROOT / "rules" / "wind.smk").read_text()
    assert "snakemake --cores 2 winds" in block and "\nrule winds:" in smk
