"""The Snakemake HTML report: captions render for every profile, every figure rule reports its
figure, and the smoke report holds every figure and table with its caption."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from check_report import GROUPS, check

from windswarm.config import PROJECT_ROOT, load_config

RULES = sorted((PROJECT_ROOT / "rules").glob("*.smk"))
CAPTIONS = sorted((PROJECT_ROOT / "report").glob("*.rst"))
PROFILES = ("smoke", "default", "paper")
REPORT_CALL = re.compile(r"report\(\s*\"(figures/[^\"]+)\",(.*?)\n\s*\)", re.S)


def reported() -> dict[str, dict[str, str]]:
    """figures/... path -> the report() arguments (caption, category) of the rules."""
    found = {}
    for rules in RULES:
        for path, args in REPORT_CALL.findall(rules.read_text()):
            found[path] = dict(re.findall(r"(\w+)=\"([^\"]*)\"", args))
    return found


def render(caption: Path, config: dict) -> str:
    """The caption as Snakemake renders it: Jinja2 with ``snakemake.config``, then docutils."""
    from docutils.core import publish_parts
    from jinja2 import Environment, StrictUndefined

    class Snakemake:
        pass

    snakemake = Snakemake()
    snakemake.config = config
    env = Environment(trim_blocks=True, lstrip_blocks=True, undefined=StrictUndefined)
    text = env.from_string(caption.read_text()).render(snakemake=snakemake)
    # halt_level 2: a docutils warning (broken markup) fails instead of printing
    return publish_parts(text, writer="html", settings_overrides={"halt_level": 2})["body"]


@pytest.mark.parametrize("profile", PROFILES)
def test_every_caption_renders_from_the_profile(profile):
    config = load_config(PROJECT_ROOT / "config" / f"{profile}.yaml")
    for caption in CAPTIONS:
        html = render(caption, config)
        assert "{{" not in html and "{%" not in html, caption.name
        if caption.name != "workflow.rst":
            assert "How it was made" in html, caption.name
    # the protocol's numbers come from the profile, not from the caption's text
    ablation = render(PROJECT_ROOT / "report" / "ablation.rst", config)
    episodes = config["evaluation"]["episodes"]
    assert f"{episodes} episodes per method" in ablation


def test_every_figure_and_table_of_the_rules_is_reported_with_a_caption():
    calls = reported()
    outputs = set()
    for rules in RULES:
        outputs |= set(re.findall(r"\"(figures/[^\"{}]+\.\w+)\"", rules.read_text()))
    stems = {Path(p).stem for p in outputs}
    missing = stems - {Path(p).stem for p in calls}
    assert not missing, f"figures without report(...): {sorted(missing)}"
    for path, args in calls.items():
        caption = (PROJECT_ROOT / "rules" / args["caption"]).resolve()
        assert caption.is_file(), f"{path}: caption {args['caption']} missing"
        assert args["category"] in GROUPS, f"{path}: category {args['category']!r}"
    assert {args["category"] for args in calls.values()} == set(GROUPS)


SMOKE_DIR = os.environ.get("WINDSWARM_SMOKE_DIR")


@pytest.mark.skipif(
    not SMOKE_DIR,
    reason="needs a finished smoke run: WINDSWARM_SMOKE_DIR=<its working directory> "
    "(.ci/run sets it after `snakemake --profile config/smoke all studies`)",
)
def test_smoke_report_has_every_figure_and_table(tmp_path):
    workdir = Path(SMOKE_DIR).resolve()
    report = tmp_path / "report.html"
    snakemake = shutil.which("snakemake") or f"{sys.executable} -m snakemake"
    cmd = [*snakemake.split(), "--snakefile", str(PROJECT_ROOT / "Snakefile"),
           "--directory", str(workdir), f"--configfile={PROJECT_ROOT / 'config' / 'smoke.yaml'}",
           "--report", str(report), "all", "studies"]  # fmt: skip
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    description = "report:" in (PROJECT_ROOT / "Snakefile").read_text()
    assert check(report, workdir / "figures", description=description) == []
    # and the check fails on a figure the report lacks
    figures = tmp_path / "figures"
    shutil.copytree(workdir / "figures", figures)
    (figures / "unreported_figure.png").write_bytes(b"")
    assert check(report, figures) == [
        "unreported_figure: none of ['unreported_figure.png'] is in the report"
    ]
